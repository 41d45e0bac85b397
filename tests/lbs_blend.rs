//! The fitted rig's two extensions of the frame (`skin_params.lbs_blend` in forward_map, and
//! `skin_params.volume_clearance` in volume_gradient) against independent truth: a full blend
//! is the glTF's own linear blend skinning, no blend is the anatomy's anchor bit for bit, and
//! on the GPU both passes stay within the conformance bounds of their CPU twins.
//!
//! GPU tests FAIL, never skip, when no adapter is found; the tests that read the real
//! characters skip with one line when they are absent (`sinew::assets`).

use glam::Vec3;
use sinew::compare::pose_for;
use sinew::layout::SliceFrame;

/// The horse fitted for its Gallop, as `sinew fit` writes it, with its rig (for the weights).
fn fitted_horse() -> (
    sinew::import::GltfAsset,
    sinew::rig::Rig,
    sinew::model::Model,
) {
    let gltf = sinew::assets::path("horse/Horse.gltf");
    // One directory per call: the tests run in parallel.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!("sinew-lbs-blend-{}-{call}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig_path = dir.join("rig.json");
    sinew::fit::fit_gltf(&gltf, Some("Gallop"), &rig_path).unwrap();
    let rig = sinew::rig::load_rig(&rig_path).unwrap();
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let (model, _) =
        sinew::anchor::build_model(rig.body.clone(), rig_skin, rig.params.clone(), rig_options)
            .unwrap();
    let asset = sinew::import::gltf::load_gltf(&gltf).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    (asset, rig, model)
}

fn anchors_of(model: &sinew::model::Model, input: &sinew::model::FrameInput) -> Vec<[f32; 4]> {
    let mut frames = vec![SliceFrame::default(); model.packed.slices.len()];
    let mut anchors = vec![[0.0f32; 4]; model.vertex_count()];
    sinew::cpu::virtual_anchors(model, input, &mut frames, &mut anchors);
    anchors
}

#[test]
fn a_full_blend_is_the_gltf_lbs_and_no_blend_is_the_anatomy() {
    sinew::require_assets!();
    let (asset, rig, fitted) = fitted_horse();
    assert!(
        !fitted.lbs_influences.is_empty(),
        "the fit turns the blend on"
    );
    let weights = rig.skin_weights.as_ref().expect("a glTF skin has weights");
    // The weights' rule alone (the rest-gap rule is tested below).
    let rebuilt = |lbs_blend: f32, lbs_blend_gap: f32| {
        let skin = rig.skin();
        let options = rig.build_options(&skin);
        let params = sinew::model::SkinParams {
            lbs_blend,
            lbs_blend_gap,
            ..rig.params.clone()
        };
        sinew::anchor::build_model(rig.body.clone(), skin, params, options)
            .unwrap()
            .0
    };
    let full = rebuilt(1e6, 0.0);
    let none = rebuilt(0.0, rig.params.lbs_blend_gap);
    assert!(none.lbs_influences.is_empty());

    // Per welded vertex, whether one segment owns all of its weight.
    let mut owned = vec![false; fitted.vertex_count()];
    for (f, list) in weights.iter().enumerate() {
        let total: f32 = list.iter().map(|e| e.1).sum();
        let max = list.iter().map(|e| e.1).fold(0.0f32, f32::max);
        owned[fitted.skin.source_to_vertex[f] as usize] = max >= total * (1.0 - 1e-6);
    }
    let shared = owned.iter().filter(|o| !**o).count();
    assert!(shared > 100, "{shared} vertices share their weights");

    let extent = fitted.skin.extent();
    let duration = asset.clip_duration("Gallop").unwrap();
    for k in [1, 2, 5] {
        let t = k as f32 / 8.0 * duration;
        let input = fitted.frame_input(&pose_for(&asset, &fitted, "Gallop", t).unwrap());
        let lbs = sinew::import::lbs::skin_clip(&asset, "Gallop", t).unwrap();
        let a_full = anchors_of(&full, &input);
        let a_none = anchors_of(&none, &input);
        let a_fit = anchors_of(&fitted, &input);
        let mut worst = 0.0f32;
        for v in 0..fitted.vertex_count() {
            let p = Vec3::new(a_full[v][0], a_full[v][1], a_full[v][2]);
            if owned[v] {
                assert_eq!(
                    a_full[v], a_none[v],
                    "frame {k} vertex {v}: owned skin keeps its anchor"
                );
            } else {
                worst = worst.max((p - lbs[v]).length());
            }
        }
        assert!(
            worst <= 1e-4 * extent,
            "frame {k}: the full blend is {worst} from the glTF's LBS (extent {extent})"
        );
        // The fitted blend (both rules) lies between the anatomy and the glTF's LBS, vertex by
        // vertex.
        for v in 0..fitted.vertex_count() {
            let (a, b, c) = (
                Vec3::from_slice(&a_none[v][..3]),
                lbs[v],
                Vec3::from_slice(&a_fit[v][..3]),
            );
            assert!(
                (c - a).length() <= (b - a).length() * (1.0 + 1e-4) + 1e-6 * extent,
                "frame {k} vertex {v}: the blend goes past LBS"
            );
        }
    }
}

/// Skin that nearly touches other skin at rest goes toward LBS by at least `1 − gap /
/// lbs_blend_gap`: each vertex's blend (the sum of its scaled LBS weights) is the larger of the
/// weights' rule and that, recomputed here by brute force over every triangle.
#[test]
fn skin_near_other_skin_at_rest_follows_lbs_by_its_gap() {
    sinew::require_assets!();
    let (_, rig, fitted) = fitted_horse();
    let weights = rig.skin_weights.as_ref().unwrap();
    let gap = fitted.params.lbs_blend_gap;
    assert!(gap > 0.0, "the fit turns the gap rule on");
    let skin = &fitted.skin;
    let normals = {
        let mut n = vec![Vec3::ZERO; skin.vertex_count()];
        for t in &skin.triangles {
            let [a, b, c] = t.map(|k| skin.positions[k as usize]);
            for &k in t {
                n[k as usize] += (b - a).cross(c - a);
            }
        }
        n.into_iter()
            .map(|n| n.normalize_or_zero())
            .collect::<Vec<_>>()
    };
    let mut tight_vertices = 0;
    for (f, list) in weights.iter().enumerate() {
        let v = skin.source_to_vertex[f] as usize;
        let mut own = vec![v as u32];
        own.extend(skin.ring(v).map(|e| skin.neighbours[e]));
        let mut nearest = f32::INFINITY;
        for t in &skin.triangles {
            if t.iter().any(|k| own.contains(k)) {
                continue;
            }
            let [a, b, c] = t.map(|k| skin.positions[k as usize]);
            let n = (b - a).cross(c - a).normalize_or_zero();
            if normals[v].dot(n) > sinew::skin::contact::SAME_FACING_COS {
                continue;
            }
            let x = skin.positions[v];
            nearest = nearest.min(sinew::math::point_triangle_distance(
                x.to_array(),
                a.to_array(),
                b.to_array(),
                c.to_array(),
            ));
        }
        let by_gap = (1.0 - nearest / gap).clamp(0.0, 1.0);
        let total: f32 = list.iter().map(|e| e.1).sum();
        let w_max = list.iter().map(|e| e.1).fold(0.0f32, f32::max) / total;
        let by_weights = (fitted.params.lbs_blend * (1.0 - w_max)).clamp(0.0, 1.0);
        let blend: f32 = fitted.lbs_influences[v].weights.iter().sum();
        assert!(
            (blend - by_weights.max(by_gap)).abs() < 1e-5,
            "vertex {v}: blend {blend}, weights' rule {by_weights}, gap rule {by_gap}"
        );
        tight_vertices += usize::from(by_gap > by_weights);
    }
    assert!(
        tight_vertices > 0,
        "some of the horse's skin nearly touches itself"
    );
}

#[test]
fn the_fitted_horse_passes_conformance_with_its_blend_and_clearance() {
    sinew::require_assets!();
    let (asset, _, model) = fitted_horse();
    assert!(!model.lbs_influences.is_empty() && !model.clearance_triangles.is_empty());
    assert!(model.volume_params.clearance > 0.0);
    let ctx =
        sinew::gpu::GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    let duration = asset.clip_duration("Gallop").unwrap();
    let inputs: Vec<_> = [2, 5]
        .iter()
        .map(|&k| {
            let t = k as f32 / 8.0 * duration;
            model.frame_input(&pose_for(&asset, &model, "Gallop", t).unwrap())
        })
        .collect();
    let report = sinew::conformance::run_case(&ctx, &model, &inputs).unwrap();
    for p in &report.passes {
        eprintln!(
            "{:<13} {:>10.3e} / {:>9.3e} ({} compared)",
            p.name, p.max_abs_error, p.bound, p.compared
        );
        assert!(p.compared > 0 && p.ok, "{}: {p:?}", p.name);
    }
    assert!(report.deterministic, "reruns on the GPU are bit-identical");
}

#[test]
fn clearance_weight_is_zero_against_touching_skin_and_one_in_the_open() {
    // Two unit squares 0.01 apart, and a third 1.0 away: with h = 0.1 the close pair takes no
    // correction (d = 0.01 < h/2) and the far one the full one (its candidates are beyond reach).
    let sheet = |z: f32, x0: f32| {
        [
            [x0, 0.0, z, 1.0],
            [x0 + 1.0, 0.0, z, 1.0],
            [x0 + 1.0, 1.0, z, 1.0],
            [x0, 1.0, z, 1.0],
        ]
    };
    let mut positions: Vec<[f32; 4]> = sheet(0.0, 0.0).to_vec();
    positions.extend(sheet(0.01, 0.0));
    positions.extend(sheet(0.0, 3.0));
    let triangles: Vec<[u32; 3]> = vec![
        [0, 1, 2],
        [0, 2, 3],
        [4, 6, 5],
        [4, 7, 6],
        [8, 9, 10],
        [8, 10, 11],
    ];
    let p3: Vec<Vec3> = positions
        .iter()
        .map(|p| Vec3::new(p[0], p[1], p[2]))
        .collect();
    let skin = sinew::skin::Skin::new(&p3, &triangles);
    let (offsets, list) = sinew::skin::clearance::candidates(&skin, 0.1);
    let w = |x: &[[f32; 4]], i| {
        sinew::cpu::volume::clearance_weight(0.1, x, &skin.triangles, &offsets, &list, i)
    };
    for i in 0..8 {
        assert_eq!(w(&positions, i), 0.0, "vertex {i} touches the other sheet");
    }
    for i in 8..12 {
        assert_eq!(w(&positions, i), 1.0, "vertex {i} is in the open");
    }
    // Pulled apart to 0.1 (between h/2 and 3h/2), the weight is (0.1 - 0.05) / 0.1.
    let mut apart = positions.clone();
    for p in &mut apart[4..8] {
        p[2] = 0.1;
    }
    assert!((w(&apart, 0) - 0.5).abs() < 1e-5, "{}", w(&apart, 0));
}
