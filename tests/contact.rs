//! Skin–skin contact (`cpu::contact`, `shaders/contact.wgsl`) against independent truth: the
//! push of one vertex into one triangle worked out by hand (which pairs act, how far, along
//! what), the rest pose as a fixed point on the fitted dev skins, and the GPU twin against
//! the CPU on a posed fox that LBS folds through itself. The bar on the dev clips (crossings
//! no more than LBS's) is in `tests/dev_models.rs`.

use glam::Vec3;
use sinew::compare::fit_model;
use sinew::cpu::contact::{contact_vertex, resolve_contact};
use sinew::layout::ContactParams;

/// One triangle in the plane z = 0 (normal +z) and a vertex (index 3) near it.
fn one_pair(p: [f32; 3], normal: [f32; 3], gap: f32, max_push: f32, stiffness: f32) -> [f32; 4] {
    let positions = [
        [0.0, 0.0, 0.0, 1.0],
        [1.0, 0.0, 0.0, 1.0],
        [0.0, 1.0, 0.0, 1.0],
        [p[0], p[1], p[2], 1.0],
    ];
    let normals = [
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [normal[0], normal[1], normal[2], 0.0],
    ];
    let params = ContactParams {
        vertex_count: 4,
        depth: 0.2,
        stiffness,
        _pad: 0.0,
    };
    let offsets = [0, 0, 0, 0, 1];
    let entries = [[0u32, gap.to_bits()]];
    let max_push = [0.0, 0.0, 0.0, max_push];
    contact_vertex(
        &params,
        &positions,
        &normals,
        &[[0, 1, 2]],
        &offsets,
        &entries,
        &max_push,
        3,
    )
}

#[test]
fn a_vertex_that_entered_a_facing_triangle_is_pushed_out_to_its_gap() {
    let down = [0.0, 0.0, -1.0];
    // 0.01 behind the triangle, allowed 0.05 in front: pushed 0.06 along +z.
    let p = one_pair([0.2, 0.2, -0.01], down, 0.05, 1.0, 1.0);
    assert!(
        p[0] == 0.0 && p[1] == 0.0 && (p[2] - 0.06).abs() < 1e-7,
        "{p:?}"
    );
    assert_eq!(p[3], 1.0, "the weight volume_apply reads");
    // In front but closer than the gap: pushed to the gap.
    let p = one_pair([0.2, 0.2, 0.02], down, 0.05, 1.0, 1.0);
    assert!((p[2] - 0.03).abs() < 1e-7, "{p:?}");
    // Half the penetration at stiffness 0.5; no more than max_push.
    let p = one_pair([0.2, 0.2, -0.01], down, 0.05, 1.0, 0.5);
    assert!((p[2] - 0.03).abs() < 1e-7, "{p:?}");
    let p = one_pair([0.2, 0.2, -0.01], down, 0.05, 0.02, 1.0);
    assert!((p[2] - 0.02).abs() < 1e-7, "{p:?}");
}

#[test]
fn pairs_that_do_not_face_are_beside_or_are_deep_behind_do_not_act() {
    let none = [0.0, 0.0, 0.0, 1.0];
    // The vertex's sheet faces the same way as the triangle's (smooth skin, a neighbour).
    assert_eq!(
        one_pair([0.2, 0.2, -0.01], [0.0, 0.0, 1.0], 0.05, 1.0, 1.0),
        none
    );
    // Beside the triangle, not over it.
    assert_eq!(
        one_pair([0.9, 0.9, -0.01], [0.0, 0.0, -1.0], 0.05, 1.0, 1.0),
        none
    );
    // Deeper behind than depth (0.2): there by right.
    assert_eq!(
        one_pair([0.2, 0.2, -0.25], [0.0, 0.0, -1.0], 0.05, 1.0, 1.0),
        none
    );
    // Farther in front than the gap.
    assert_eq!(
        one_pair([0.2, 0.2, 0.07], [0.0, 0.0, -1.0], 0.05, 1.0, 1.0),
        none
    );
}

fn as4(p: &[Vec3]) -> Vec<[f32; 4]> {
    p.iter().map(|v| [v.x, v.y, v.z, 1.0]).collect()
}

fn max_move(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(p, q)| (Vec3::from_slice(&p[..3]) - Vec3::from_slice(&q[..3])).length())
        .fold(0.0, f32::max)
}

#[test]
fn the_rest_pose_is_a_fixed_point_on_the_fitted_skins() {
    sinew::require_assets!();
    for (model, clip) in [("fox/Fox.glb", "Run"), ("wolf/Wolf.gltf", "Walk")] {
        let f = fit_model(&sinew::assets::path(model), clip).unwrap();
        let m = &f.model;
        assert!(
            m.contact_steps() > 0 && !m.contact_entries.is_empty(),
            "{model}"
        );
        let rest = as4(&m.skin.positions);
        let mut x = rest.clone();
        resolve_contact(m, &mut x);
        let moved = max_move(&rest, &x);
        assert!(
            moved <= 1e-6 * m.skin.extent(),
            "{model}: the rest pose moved by {moved}"
        );
    }
}

#[test]
fn the_gpu_contact_is_its_cpu_twin_on_a_folded_fox() {
    sinew::require_assets!();
    let f = fit_model(&sinew::assets::path("fox/Fox.glb"), "Run").unwrap();
    let m = &f.model;
    let extent = m.skin.extent();
    let ctx =
        sinew::gpu::GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    let mut engine = sinew::gpu::Engine::new(&ctx, m).unwrap();
    let duration = f.asset.clip_duration("Run").unwrap();
    let mut moved_most = 0.0f32;
    for k in [2, 5] {
        let t = k as f32 / 8.0 * duration;
        // LBS folds the fox through itself: the contact has work to do.
        let start = as4(&sinew::import::lbs::skin_clip(&f.asset, "Run", t).unwrap());
        let mut cpu = start.clone();
        resolve_contact(m, &mut cpu);
        engine.run_contact(&start).unwrap();
        let gpu = engine.read_back().unwrap().positions;
        let err = max_move(&cpu, &gpu);
        assert!(
            f64::from(err) <= sinew::conformance::CONTACT_BOUND * f64::from(extent),
            "frame {k}: GPU and CPU differ by {err} (extent {extent})"
        );
        moved_most = moved_most.max(max_move(&start, &cpu));
    }
    assert!(
        moved_most > 1e-3 * extent,
        "the contact moved the LBS fox by only {moved_most}"
    );
}

/// Two unit squares 0.1 apart, facing each other (the lower one's normal +z, the upper one's
/// −z): each vertex's rest gap is the other sheet's 0.1; a sheet alone, or a reach below
/// the gap, has none. Its pairs are the other sheet's two triangles with that gap remembered
/// (min(thickness, 0.1)), never its own sheet's (they face its way).
#[test]
fn facing_sheets_are_each_others_gap_and_pairs() {
    let square = |z: f32| {
        [
            Vec3::new(0.0, 0.0, z),
            Vec3::new(1.0, 0.0, z),
            Vec3::new(1.0, 1.0, z),
            Vec3::new(0.0, 1.0, z),
        ]
    };
    let mut positions = square(0.0).to_vec();
    positions.extend(square(0.1));
    let triangles = vec![[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]];
    let skin = sinew::skin::Skin::new(&positions, &triangles);
    let gaps = sinew::skin::contact::rest_gaps(&skin, 1.0);
    for (v, g) in gaps.iter().enumerate() {
        assert!((g - 0.1).abs() < 1e-6, "vertex {v}: gap {g}");
    }
    assert!(sinew::skin::contact::rest_gaps(&skin, 0.05)
        .iter()
        .all(|g| g.is_infinite()));
    let alone = sinew::skin::Skin::new(&square(0.0), &[[0, 1, 2], [0, 2, 3]]);
    assert!(sinew::skin::contact::rest_gaps(&alone, 1.0)
        .iter()
        .all(|g| g.is_infinite()));

    let thickness = 0.05; // reach 1.0, memory 0.5: the sheets are near, each in front of the other
    let (offsets, entries) = sinew::skin::contact::candidates(&skin, thickness);
    for v in 0..8 {
        let mine = &entries[offsets[v] as usize..offsets[v + 1] as usize];
        let other: [u32; 2] = if v < 4 { [2, 3] } else { [0, 1] };
        let tris: Vec<u32> = mine.iter().map(|e| e[0]).collect();
        assert_eq!(tris, other, "vertex {v}");
        for e in mine {
            assert_eq!(f32::from_bits(e[1]), thickness.min(0.1), "vertex {v}");
        }
    }
}

/// The candidate pairs and rest gaps (found through the skin's BVH, whose nodes are skipped
/// by their normal cones) are those of the plain definition read over every triangle: not
/// containing the vertex (gaps: nor its neighbours), not facing its way at rest, within the
/// reach; near at rest only in front; the 64 nearest, equal distances by triangle. On the
/// creature's 1,000-vertex skin, with a thickness a thirtieth of its height.
#[test]
fn the_pairs_and_gaps_are_the_brute_force_definition() {
    use sinew::skin::contact::{
        candidates, rest_gaps, MAX_CANDIDATES, MEMORY_THICKNESSES, REACH_THICKNESSES,
        SAME_FACING_COS,
    };
    let skin = sinew::creature::Creature::new(1_000).skin;
    let (lo, hi) = skin.positions.iter().fold(
        (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN)),
        |(lo, hi), &p| (lo.min(p), hi.max(p)),
    );
    let thickness = (hi - lo).y / 30.0;
    let (reach, memory) = (
        REACH_THICKNESSES * thickness,
        MEMORY_THICKNESSES * thickness,
    );
    let mut vertex_normals = vec![Vec3::ZERO; skin.vertex_count()];
    let tri_normal = |t: &[u32; 3]| {
        let [a, b, c] = t.map(|k| skin.positions[k as usize]);
        (b - a).cross(c - a)
    };
    for t in &skin.triangles {
        for &k in t {
            vertex_normals[k as usize] += tri_normal(t);
        }
    }
    let (offsets, entries) = candidates(&skin, thickness);
    let gap_reach = 2.0 * thickness;
    let gaps = rest_gaps(&skin, gap_reach);
    let mut full_lists = 0;
    for v in 0..skin.vertex_count() {
        let x = skin.positions[v];
        let normal = vertex_normals[v].normalize_or_zero();
        let ring: Vec<u32> = skin
            .ring(v)
            .map(|e| skin.neighbours[e])
            .chain([v as u32])
            .collect();
        let other = |t: &[u32; 3], own: &[u32]| {
            !t.iter().any(|k| own.contains(k))
                && normal.dot(tri_normal(t).normalize_or_zero()) <= SAME_FACING_COS
        };
        let distance = |t: &[u32; 3]| {
            let [a, b, c] = t.map(|k| skin.positions[k as usize].to_array());
            sinew::math::point_triangle_distance(x.to_array(), a, b, c)
        };
        let mut want: Vec<(f32, u32)> = skin
            .triangles
            .iter()
            .enumerate()
            .filter(|(_, t)| other(t, &[v as u32]))
            .map(|(i, t)| (distance(t), i as u32))
            .filter(|&(d, i)| {
                let t = skin.triangles[i as usize];
                let a = skin.positions[t[0] as usize];
                let in_front = tri_normal(&t).normalize_or_zero().dot(x - a) >= 0.0;
                d < reach && (d >= memory || in_front)
            })
            .collect();
        want.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        want.truncate(MAX_CANDIDATES);
        full_lists += usize::from(want.len() == MAX_CANDIDATES);
        let mut want: Vec<[u32; 2]> = want
            .into_iter()
            .map(|(d, t)| {
                let gap = if d >= memory {
                    thickness
                } else {
                    thickness.min(d)
                };
                [t, gap.to_bits()]
            })
            .collect();
        want.sort_unstable_by_key(|e| e[0]);
        let got = &entries[offsets[v] as usize..offsets[v + 1] as usize];
        assert_eq!(got, &want[..], "vertex {v}");

        let gap = skin
            .triangles
            .iter()
            .filter(|t| other(t, &ring))
            .map(distance)
            .filter(|&d| d < gap_reach)
            .fold(f32::INFINITY, f32::min);
        assert_eq!(gaps[v], gap, "vertex {v}");
    }
    // The lists are cut at 64 for some vertices and some vertices are near other skin, so
    // both the truncation and the gaps were exercised.
    assert!(full_lists > 0, "no list was full");
    assert!(gaps.iter().any(|g| g.is_finite()), "no vertex had a gap");
}
