//! The GPU engine against the CPU reference (SPEC §8), on this machine's adapter.
//!
//! Run with `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe` on a machine without a GPU (Mesa
//! lavapipe). These tests FAIL, never skip, when no adapter is found.
//!
//! Each pass is compared alone from identical inputs (`conformance::run_case`), on seeded random
//! bodies from a handful of vertices to ~100k, on hand-made edge cases (no muscles, no
//! triangles, mesh bones, far-extrapolated muscle anchors), and on the real horse mesh. Then
//! the engine's own machinery: early stop on both ping-pong parities against the CPU's
//! iteration count, zero iterations, no history between frames, bit-identical reruns, the 2D
//! dispatch grid, refusals (limits, bad input, no adapter) and per-pass timestamps.

use std::sync::OnceLock;

use glam::{Quat, Vec3};
use sinew::anchor::build_model;
use sinew::body::{
    Body, Ellipsoid, MeshBone, Muscle, Pose, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};
use sinew::conformance::{self, max_point_error, run_case, CaseReport};
use sinew::gpu::{AdapterRequest, BufferLimits, Engine, EngineOptions, GpuContext, RelaxRun};
use sinew::layout::{Affine34, VertexAnchor};
use sinew::math::SplitMix64;
use sinew::model::{FrameInput, Model, PackedMuscles, SkinParams};
use sinew::skin::Skin;
use sinew::testgen::{random_body, random_pose, RandomBodyOptions};
use sinew::{cpu, Error};

/// One device for the whole test binary; a missing adapter fails every test that needs one.
fn ctx() -> &'static GpuContext {
    static CTX: OnceLock<GpuContext> = OnceLock::new();
    CTX.get_or_init(|| {
        let ctx = GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
        eprintln!(
            "adapter: {} ; timestamps: {}",
            ctx.summary(),
            ctx.has_timestamps()
        );
        ctx
    })
}

fn random_model(seed: u64, target_vertices: usize, params: SkinParams) -> Model {
    let (body, skin) = random_body(&RandomBodyOptions {
        seed,
        target_vertices,
        ..RandomBodyOptions::default()
    });
    build_model(body, skin, params, Default::default())
        .unwrap()
        .0
}

/// The model of `skin` over `body` with the default skin params, anchored as the paper does.
fn default_model(body: Body, skin: Skin) -> Model {
    build_model(body, skin, SkinParams::default(), Default::default())
        .unwrap()
        .0
}

/// A few poses: one within the limits, one asking for angles past them (clamped by FK).
fn poses(model: &Model, seed: u64, count: usize) -> Vec<FrameInput> {
    (0..count)
        .map(|k| {
            model.frame_input(&random_pose(
                &model.body,
                seed * 31 + k as u64,
                if k % 2 == 0 { 0.6 } else { 1.3 },
            ))
        })
        .collect()
}

/// Every pass of the case within its bound, and bit-identical reruns.
fn assert_case(name: &str, report: CaseReport) -> CaseReport {
    assert_passes(
        name,
        report,
        &[
            "slice_frames",
            "forward_map",
            "relax",
            "normals",
            "volume",
            "whole_frame",
        ],
    )
}

/// The named passes within their bounds (the others are printed), bit-identical reruns, and
/// early stops after the CPU's iteration counts.
fn assert_passes(name: &str, mut report: CaseReport, asserted: &[&str]) -> CaseReport {
    report.name = name.to_string();
    for p in &report.passes {
        let checked = asserted.contains(&p.name.as_str());
        eprintln!(
            "{name:>16} {:>7} v amp {:>8.1e}  {:<13} {:>10.3e} / {:>9.3e}  ({} compared){}",
            report.vertices,
            report.amplification,
            p.name,
            p.max_abs_error,
            p.bound,
            p.compared,
            match (p.ok, checked) {
                (true, _) => "",
                (false, true) => "  FAIL",
                (false, false) => "  (over the bound; not asserted, see the test's docs)",
            }
        );
        if checked {
            assert!(p.compared > 0, "{name}: {} compared nothing", p.name);
            assert!(
                p.ok,
                "{name}: {} off by {} (bound {}): {report:#?}",
                p.name, p.max_abs_error, p.bound
            );
        }
    }
    assert!(
        report.deterministic,
        "{name}: the same frame twice on the GPU gave different bits"
    );
    for s in &report.schedule {
        assert_eq!(
            s.cpu_iterations, s.gpu_iterations,
            "{name}: early stop after different iteration counts: {s:?}"
        );
    }
    report
}

/// Every pass alone from identical inputs, and whole frames, on seeded random bodies from a
/// handful of vertices up; with and without muscles.
#[test]
fn random_bodies_every_pass_within_bounds() {
    let mut cases = Vec::new();
    for (seed, vertices, frames) in [
        (11u64, 40usize, 3usize),
        (12, 400, 3),
        (13, 2000, 2),
        (14, 8000, 2),
        (15, 25_000, 1),
    ] {
        let model = random_model(seed, vertices, SkinParams::default());
        let report = run_case(ctx(), &model, &poses(&model, seed, frames)).unwrap();
        // The anchoring's promise, which the whole-frame bound relies on (see `conformance`).
        assert!(
            report.amplification <= sinew::anchor::MAX_AMPLIFICATION as f64,
            "seed {seed}: amplification {}",
            report.amplification
        );
        cases.push(assert_case(&format!("seed {seed}"), report));
    }
    for (seed, vertices) in [(16u64, 40usize), (17, 500), (18, 5000)] {
        let (body, skin) = random_body(&RandomBodyOptions {
            seed,
            target_vertices: vertices,
            muscles: false,
            ..RandomBodyOptions::default()
        });
        let model = default_model(body, skin);
        assert_eq!(model.packed.slices.len(), 0);
        let report = run_case(ctx(), &model, &poses(&model, seed, 2)).unwrap();
        assert_eq!(report.passes[0].compared, 0, "no slices to compare");
        cases.push(assert_passes(
            &format!("bones {seed}"),
            report,
            &["forward_map", "relax", "normals", "volume", "whole_frame"],
        ));
    }
    // The run-level report is the worst case per pass and stays serializable.
    let report = conformance::ConformanceReport::new(ctx().summary(), cases);
    assert!(report.ok);
    assert_eq!(report.passes.len(), 5);
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["passes"][0]["name"], "slice_frames");
    assert!(json["adapter"]["name"].is_string());
    assert_eq!(json["cases"].as_array().unwrap().len(), 8);
}

#[test]
fn hundred_thousand_vertices() {
    let model = random_model(21, 100_000, SkinParams::default());
    assert!(
        model.vertex_count() > 50_000,
        "{} vertices",
        model.vertex_count()
    );
    let report = run_case(ctx(), &model, &poses(&model, 21, 1)).unwrap();
    assert_case("100k", report);
}

#[test]
fn softened_seams_conform() {
    // Per-vertex anchor stiffness (seams.rs) travels in A.w from forward_map to relax.
    let params = SkinParams {
        seam_band: 0.3,
        seam_stiffness: 0.05,
        ..SkinParams::default()
    };
    let model = random_model(32, 3000, params);
    let soft = model.anchor_weights.iter().filter(|&&w| w < 0.999).count();
    assert!(
        soft > model.vertex_count() / 20,
        "the band must soften some vertices: {soft}"
    );
    assert!(model
        .anchor_weights
        .iter()
        .all(|&w| (0.05..=1.0).contains(&w)));
    assert_case(
        "seams",
        run_case(ctx(), &model, &poses(&model, 32, 2)).unwrap(),
    );
}

#[test]
fn blended_anchors_conform() {
    // Anchors blended across seams (`anchor`): two maps per vertex in forward_map, on muscles
    // and rigid components alike.
    let params = SkinParams {
        blend_band: 0.2,
        ..SkinParams::default()
    };
    let model = random_model(33, 3000, params);
    let blended: Vec<usize> = (0..model.vertex_count())
        .filter(|&i| model.blend_weights[i] > 0.0)
        .collect();
    assert!(
        blended.len() > model.vertex_count() / 20,
        "the band must blend some vertices: {}",
        blended.len()
    );
    assert!(model
        .blend_weights
        .iter()
        .all(|&w| (0.0..=0.5).contains(&w)));
    assert!(
        blended.iter().any(|&i| model.blend_anchors[i].is_muscle())
            && blended.iter().any(|&i| !model.blend_anchors[i].is_muscle()),
        "blend partners of both kinds"
    );
    assert_case(
        "blends",
        run_case(ctx(), &model, &poses(&model, 33, 2)).unwrap(),
    );
}

#[test]
fn blended_anchors_survive_the_locality_reordering() {
    // Past REORDER_MIN_VERTICES the model renumbers its vertices; the blend anchors and
    // weights must move with them: at rest every vertex's blended anchor is its rest position.
    let params = SkinParams {
        blend_band: 0.2,
        ..SkinParams::default()
    };
    let model = random_model(34, 40_000, params);
    assert!(model.vertex_count() >= sinew::model::REORDER_MIN_VERTICES);
    assert!(model.blend_weights.iter().filter(|&&w| w > 0.0).count() > 1000);
    let rest = model.frame_input(&sinew::body::Pose::rest(model.body.skeleton.len()));
    let out = sinew::cpu::frame(&model, &rest, Some(0)).expect("CPU frame");
    let extent = model.skin.extent();
    let worst = out
        .anchors
        .iter()
        .zip(&model.rest_positions)
        .map(|(a, r)| Vec3::new(a[0] - r[0], a[1] - r[1], a[2] - r[2]).length())
        .fold(0.0f32, f32::max);
    assert!(worst < 1e-5 * extent, "rest anchors off by {worst}");
    assert_case(
        "blends 40k",
        run_case(ctx(), &model, &poses(&model, 34, 1)).unwrap(),
    );
}

#[test]
fn area_weights_compression_and_prestretch() {
    // The other branches of the spring law: area weights, prestretch, stiff anchors.
    let params = SkinParams {
        edge_weights: sinew::skin::EdgeWeights::Area,
        prestretch: 0.1,
        compress_ratio: 0.2,
        anchor_stiffness: 3.0,
        edge_stiffness: 2.0,
        ..SkinParams::default()
    };
    let model = random_model(31, 3000, params);
    assert_case(
        "area/prestretch",
        run_case(ctx(), &model, &poses(&model, 31, 2)).unwrap(),
    );
}

/// The real horse skin (1093 welded vertices, irregular triangles), with the anatomy of a
/// seeded random body; the horse is scaled uniformly and centred into that body's own skin box
/// so that the anchoring is of the usual kind.
#[test]
fn real_horse_mesh() {
    sinew::require_assets!();
    let path = sinew::assets::path("horse/horse.obj");
    let (models, _) = tobj::load_obj(
        &path,
        &tobj::LoadOptions {
            triangulate: true,
            ..Default::default()
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    for m in &models {
        let base = positions.len() as u32;
        positions.extend(
            m.mesh
                .positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        triangles.extend(
            m.mesh
                .indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    let (body, body_skin) = random_body(&RandomBodyOptions {
        seed: 41,
        target_vertices: 2000,
        ..RandomBodyOptions::default()
    });
    let (lo, hi) = sinew::skin::bounding_box(&body_skin.positions).unwrap();
    let (hlo, hhi) = sinew::skin::bounding_box(&positions).unwrap();
    let scale = (hi - lo).length() / (hhi - hlo).length();
    let placed: Vec<Vec3> = positions
        .iter()
        .map(|p| (*p - (hlo + hhi) * 0.5) * scale + (lo + hi) * 0.5)
        .collect();
    let skin = Skin::new(&placed, &triangles);
    assert_eq!(skin.vertex_count(), 1093);
    let model = default_model(body, skin);
    assert_case(
        "horse",
        run_case(ctx(), &model, &poses(&model, 41, 4)).unwrap(),
    );
}

/// The real horse with the anatomy `sinew fit` places inside its skin (43 bones, 8 stuffing,
/// 20 muscles), through frames of its own Gallop clip.
#[test]
fn fitted_horse_gallop() {
    sinew::require_assets!();
    let gltf = sinew::assets::path("horse/Horse.gltf");
    let dir = std::env::temp_dir().join(format!("sinew-conformance-horse-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rig_path = dir.join("horse.rig.json");
    sinew::fit::fit_gltf(&gltf, Some("Gallop"), &rig_path).unwrap();
    let rig = sinew::rig::load_rig(&rig_path).unwrap();
    let _ = std::fs::remove_dir_all(&dir);
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let model =
        sinew::anchor::build_model(rig.body.clone(), rig_skin, rig.params.clone(), rig_options)
            .unwrap()
            .0;
    assert!(model.body.muscles.len() >= 10 && model.vertex_count() == 1093);
    let segments = model.body.skeleton.len();
    let inputs: Vec<FrameInput> = (0..rig.animation.frame_count())
        .step_by(4)
        .map(|k| model.frame_input(&rig.animation.sample_frame(segments, k)))
        .collect();
    assert!(inputs.len() >= 4);
    assert_case("fitted horse", run_case(ctx(), &model, &inputs).unwrap());
}

/// A hand-made body: two segments, two ellipsoid bones, a mesh bone, and (optionally) one
/// muscle between the bones. Vertex i anchors on component i % 4 (the fourth being the
/// muscle when there is one); rigid anchors are the rest positions' own parameters, muscle
/// anchors random (s, t, u), far outside the muscle and past its ends too.
fn hand_model(positions: &[Vec3], triangles: &[[u32; 3]], with_muscle: bool, seed: u64) -> Model {
    let seg = |name: &str, parent, t: Vec3, r: Quat| Segment {
        name: name.into(),
        parent,
        rest_translation: t,
        rest_rotation: r,
        limits_min: Vec3::splat(-1.5),
        limits_max: Vec3::splat(1.5),
    };
    let skeleton = Skeleton {
        segments: vec![
            seg(
                "root",
                None,
                Vec3::new(0.1, 0.2, -0.1),
                Quat::from_rotation_y(0.3),
            ),
            seg(
                "limb",
                Some(0),
                Vec3::new(0.0, 0.5, 0.0),
                Quat::from_rotation_z(0.4),
            ),
        ],
    };
    let ellipsoid = |center: Vec3, radii: Vec3, r: Quat| {
        RigidShape::Ellipsoid(Ellipsoid {
            center,
            rotation: r,
            radii,
        })
    };
    let cube: Vec<Vec3> = (0..8)
        .map(|k| {
            Vec3::new((k & 1) as f32, ((k >> 1) & 1) as f32, (k >> 2) as f32)
                * Vec3::new(0.1, 0.2, 0.05)
                + Vec3::new(0.0, 0.1, 0.0)
        })
        .collect();
    let rigid = |name: &str, segment, shape| Rigid {
        name: name.into(),
        kind: TissueKind::Bone,
        segment,
        shape,
    };
    let mut body = Body {
        skeleton,
        rigids: vec![
            rigid(
                "upper",
                0,
                ellipsoid(
                    Vec3::new(0.0, 0.25, 0.0),
                    Vec3::new(0.06, 0.25, 0.05),
                    Quat::from_rotation_x(0.2),
                ),
            ),
            rigid(
                "lower",
                1,
                ellipsoid(
                    Vec3::new(0.0, 0.2, 0.0),
                    Vec3::new(0.05, 0.2, 0.04),
                    Quat::IDENTITY,
                ),
            ),
            rigid(
                "block",
                1,
                RigidShape::Mesh(MeshBone::new(cube, vec![[0, 1, 2], [1, 3, 2]])),
            ),
        ],
        bone_count: 3,
        muscles: Vec::new(),
    };
    if with_muscle {
        let o = [
            body.attachment(0, Vec3::new(0.8, 0.3, 0.5)),
            body.attachment(0, Vec3::new(-0.8, 0.3, 0.5)),
        ];
        let i = [
            body.attachment(1, Vec3::new(0.9, -0.5, 0.3)),
            body.attachment(1, Vec3::new(-0.9, -0.5, 0.3)),
        ];
        let mut m = Muscle::new("flexor", o, i, 0.12);
        m.slices = 5;
        m.twist = vec![0.0, 0.1, 0.3, 0.2, 0.0];
        m.offset = vec![
            Vec3::ZERO,
            Vec3::new(0.01, 0.0, 0.0),
            Vec3::new(0.02, 0.01, 0.0),
            Vec3::new(0.0, 0.01, 0.0),
            Vec3::ZERO,
        ];
        m.volume_exponent = 0.7;
        body.muscles.push(m);
    }
    let skin = Skin::new(positions, triangles);
    let packed = PackedMuscles::new(&body);
    let rest = FrameInput::new(&body, &Pose::rest(body.skeleton.len()));
    let mut rng = SplitMix64(seed);
    let anchors = skin
        .positions
        .iter()
        .enumerate()
        .map(|(i, x)| {
            let c = i % 4;
            if c == 3 && with_muscle {
                let k = rng.below(packed.slices.len() - 1) as u32;
                VertexAnchor::muscle(
                    k,
                    [
                        rng.range(-6.0, 6.0),
                        rng.range(-6.0, 6.0),
                        rng.range(-0.5, 1.5),
                    ],
                )
            } else {
                let c = c.min(2);
                let q = rest.component_world[c]
                    .to_affine()
                    .inverse()
                    .transform_point3(*x);
                VertexAnchor::rigid(c as u32, q.into())
            }
        })
        .collect();
    let options = sinew::anchor::BuildOptions {
        anchors: Some(anchors),
        ..sinew::anchor::BuildOptions::default()
    };
    sinew::anchor::build_model(body, skin, SkinParams::default(), options)
        .unwrap()
        .0
}

fn uv_sphere(rings: usize, sectors: usize, radius: f32) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let mut p = vec![Vec3::new(0.0, radius, 0.0)];
    for r in 1..rings {
        let th = std::f32::consts::PI * r as f32 / rings as f32;
        for s in 0..sectors {
            let ph = std::f32::consts::TAU * s as f32 / sectors as f32;
            p.push(
                Vec3::new(th.sin() * ph.cos(), th.cos(), th.sin() * ph.sin()) * radius
                    + Vec3::new(0.0, 0.4, 0.0),
            );
        }
    }
    p[0] += Vec3::new(0.0, 0.4, 0.0);
    p.push(Vec3::new(0.0, 0.4 - radius, 0.0));
    let south = (p.len() - 1) as u32;
    let at = |r: usize, s: usize| (1 + (r - 1) * sectors + s % sectors) as u32;
    let mut t = Vec::new();
    for s in 0..sectors {
        t.push([0, at(1, s + 1), at(1, s)]);
        t.push([south, at(rings - 1, s), at(rings - 1, s + 1)]);
        for r in 1..rings - 1 {
            t.push([at(r, s), at(r, s + 1), at(r + 1, s)]);
            t.push([at(r, s + 1), at(r + 1, s + 1), at(r + 1, s)]);
        }
    }
    (p, t)
}

fn hand_poses(model: &Model) -> Vec<FrameInput> {
    let mut pose = Pose::rest(2);
    pose.angles[1] = Vec3::new(0.7, -0.2, 0.4);
    pose.translations[0] = Vec3::new(0.05, -0.1, 0.2);
    let mut bent = pose.clone();
    bent.angles[0] = Vec3::new(-0.3, 0.5, 0.1);
    bent.angles[1] = Vec3::new(1.4, 0.3, -0.6);
    vec![model.frame_input(&pose), model.frame_input(&bent)]
}

#[test]
fn handful_of_vertices_and_edge_cases() {
    // A tetrahedron: four vertices, every kind of anchor.
    let tet = [
        Vec3::new(0.3, 0.1, 0.0),
        Vec3::new(-0.2, 0.1, 0.25),
        Vec3::new(-0.2, 0.1, -0.25),
        Vec3::new(0.0, 0.7, 0.0),
    ];
    let tris = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]];
    let model = hand_model(&tet, &tris, true, 1);
    assert_case(
        "tetrahedron",
        run_case(ctx(), &model, &hand_poses(&model)).unwrap(),
    );

    // A sphere with far-extrapolated muscle anchors, and the same without any muscle (the
    // slice pass is skipped and its buffers hold a dummy element).
    let (p, t) = uv_sphere(12, 16, 0.5);
    let model = hand_model(&p, &t, true, 2);
    assert_case(
        "sphere+muscle",
        run_case(ctx(), &model, &hand_poses(&model)).unwrap(),
    );
    let model = hand_model(&p, &t, false, 3);
    assert!(model.packed.slices.is_empty());
    let report = run_case(ctx(), &model, &hand_poses(&model)).unwrap();
    assert_eq!(report.passes[0].compared, 0, "no slices to compare");
    assert!(report.ok && report.deterministic, "{report:#?}");

    // Isolated vertices: no triangles, so no springs (relax keeps x = A) and zero normals.
    let dots = [
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(-0.3, 0.4, 0.1),
        Vec3::new(0.2, 0.9, -0.2),
    ];
    let model = hand_model(&dots, &[], false, 4);
    assert!(model.springs.is_empty() && model.skin.triangles.is_empty());
    let mut engine = Engine::new(ctx(), &model).unwrap();
    let input = &hand_poses(&model)[1];
    engine.frame(input).unwrap();
    let out = engine.read_back().unwrap();
    let cpu_out = cpu::frame(&model, input, None).expect("CPU frame");
    assert_eq!(
        out.positions, cpu_out.anchors,
        "without springs relax returns the anchors exactly"
    );
    assert!(out.normals.iter().all(|n| *n == [0.0; 4]));
}

/// The tri-affine evaluation (rewritten around the slice's mean for precision) is the same map
/// as blending the eight corners with trilinear weights, evaluated here in f64.
#[test]
fn forward_map_is_the_trilinear_blend_of_the_corners() {
    let model = random_model(51, 1500, SkinParams::default());
    let input = &poses(&model, 51, 1)[0];
    let p = &model.packed;
    let mut frames = vec![Default::default(); p.slices.len()];
    cpu::slice_frames(&input.segment_world, &p.muscles, &p.slices, &mut frames);
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.run_forward_map(input, Some(&frames)).unwrap();
    let gpu = engine.read_anchors().unwrap();
    let mut muscle_anchors = 0;
    for (i, a) in model
        .anchors
        .iter()
        .enumerate()
        .filter(|(_, a)| a.is_muscle())
    {
        let k = a.index() as usize;
        let [s, t, u] = a.q.map(|x| x as f64);
        let w = [
            (1.0 - s) * (1.0 - t),
            (1.0 + s) * (1.0 - t),
            (1.0 - s) * (1.0 + t),
            (1.0 + s) * (1.0 + t),
        ]
        .map(|x| x / 4.0);
        let corner = |f: usize, c: usize, d: usize| frames[f].corners[c][d] as f64;
        let truth: Vec<f64> = (0..3)
            .map(|d| {
                (0..4)
                    .map(|c| w[c] * ((1.0 - u) * corner(k, c, d) + u * corner(k + 1, c, d)))
                    .sum()
            })
            .collect();
        // f32 evaluation of a map whose weights reach |s t| / 4: the error scales with them.
        let tol = 1e-6 * (1.0 + s.abs() * t.abs() + s.abs() + t.abs()) * (1.0 + u.abs());
        for d in 0..3 {
            assert!(
                (gpu[i][d] as f64 - truth[d]).abs() <= tol,
                "vertex {i} axis {d}: {} vs {} (q {:?})",
                gpu[i][d],
                truth[d],
                a.q
            );
        }
        muscle_anchors += 1;
    }
    assert!(muscle_anchors > 50, "{muscle_anchors} muscle anchors");
}

#[test]
fn relax_really_moves_the_skin() {
    // The relax comparison is only meaningful if relaxation does work: from posed anchors the
    // springs move vertices by far more than the conformance bound.
    let model = random_model(61, 3000, SkinParams::default());
    let input = &poses(&model, 61, 1)[0];
    let out = cpu::frame(&model, input, Some(64)).expect("CPU frame");
    let moved = max_point_error(&out.anchors, &out.positions);
    let bound = conformance::RELAX_BOUND * model.skin.extent() as f64;
    assert!(
        moved > 100.0 * bound,
        "relaxation moved at most {moved}, bound {bound}"
    );
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame_with(input, RelaxRun::exactly(64)).unwrap();
    let gpu = engine.read_back().unwrap();
    assert_eq!(gpu.relax.iterations, 64);
    assert!(!gpu.relax.converged);
    assert!(max_point_error(&gpu.positions, &out.positions) <= bound);
}

/// The convergence check on the GPU stops where the CPU stops, on both ping-pong parities (an
/// early stop on the odd one leaves the result in the scratch buffer until finalize copies it).
/// Both sides relax from the same anchors; a whole frame then stops with a consistent result.
#[test]
fn early_stop_matches_the_cpu_on_both_parities() {
    let mut seen_odd = false;
    let mut seen_even = false;
    for (seed, tolerance, check_every, iterations) in [
        (71u64, 1e-3f32, 3u32, 63u32),
        (72, 1e-3, 8, 64),
        (73, 3e-3, 5, 61),
        (74, 1e-2, 1, 40),
        (75, 1e-4, 7, 64),
    ] {
        let params = SkinParams {
            tolerance,
            check_every,
            iterations,
            ..SkinParams::default()
        };
        let model = random_model(seed, 2500, params);
        let input = &poses(&model, seed, 1)[0];
        let extent = model.skin.extent() as f64;
        let want = cpu::frame(&model, input, None).expect("CPU frame");
        let mut engine = Engine::new(ctx(), &model).unwrap();
        engine.run_relax(&want.anchors, engine.schedule()).unwrap();
        let got = engine.read_back().unwrap();
        assert_eq!(
            (got.relax.iterations, got.relax.converged),
            (want.relax.iterations, want.relax.converged),
            "seed {seed}"
        );
        // A step is the difference of two iterates, each within the relax bound of the CPU's.
        let step_bound = 2.0 * conformance::RELAX_BOUND * extent;
        assert!(
            ((got.relax.residual - want.relax.residual) as f64).abs() <= step_bound,
            "seed {seed}: residual {} vs {}",
            got.relax.residual,
            want.relax.residual
        );
        let err = max_point_error(&got.positions, &want.positions);
        assert!(
            err <= conformance::RELAX_BOUND * extent,
            "seed {seed}: {err}"
        );
        if got.relax.converged && got.relax.iterations < iterations {
            if (iterations - got.relax.iterations) % 2 == 1 {
                seen_odd = true;
            } else {
                seen_even = true;
            }
        }
        eprintln!(
            "seed {seed}: stopped after {} of {iterations} (converged {})",
            got.relax.iterations, got.relax.converged
        );

        // A whole frame under the same schedule: its normals are those of its final positions
        // (not of a buffer another iteration left behind), and its positions are the relaxation
        // of its own anchors for the iterations it reports.
        engine.frame(input).unwrap();
        let frame = engine.read_back().unwrap();
        assert!(frame.relax.iterations <= iterations && frame.relax.iterations > 0);
        let mut nn = vec![[0.0f32; 4]; model.vertex_count()];
        let s = &model.skin;
        cpu::normals(
            &frame.positions,
            &s.triangles,
            &s.triangle_offsets,
            &s.vertex_triangles,
            &mut nn,
        );
        let (angle, compared) =
            conformance::normal_error(&model, &frame.positions, &nn, &frame.normals);
        assert!(
            angle <= conformance::NORMALS_BOUND_RAD && compared > model.vertex_count() / 2,
            "seed {seed}: normals off by {angle} rad"
        );
        let anchors = engine.read_anchors().unwrap();
        let again = conformance::relax_exactly(&model, &anchors, frame.relax.iterations);
        assert!(
            max_point_error(&again, &frame.positions) <= conformance::RELAX_BOUND * extent,
            "seed {seed}"
        );
    }
    assert!(
        seen_odd && seen_even,
        "both parities of an early stop were exercised (odd {seen_odd}, even {seen_even})"
    );
}

/// SPEC §5.4: at the rest pose (prestretch 0) the rest skin is a fixed point.
#[test]
fn rest_pose_is_a_fixed_point() {
    // Bones and stuffing: the output equals the input skin to float precision.
    let (body, skin) = random_body(&RandomBodyOptions {
        seed: 81,
        target_vertices: 4000,
        muscles: false,
        ..RandomBodyOptions::default()
    });
    let model = default_model(body, skin);
    let input = model.frame_input(&Pose::rest(model.body.skeleton.len()));
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame(&input).unwrap();
    let got = engine.read_back().unwrap();
    let extent = model.skin.extent() as f64;
    let moved = max_point_error(&got.positions, &model.rest_positions);
    assert!(
        moved <= 1e-6 * extent,
        "the rest pose moved the skin by {moved} (extent {extent})"
    );
    let want = cpu::frame(&model, &input, None).expect("CPU frame");
    eprintln!(
        "rest pose: GPU {} iterations (residual {:e}), CPU {} ({:e}), threshold {:e}",
        got.relax.iterations,
        got.relax.residual,
        want.relax.iterations,
        want.relax.residual,
        model.relax_params.step_threshold
    );
    assert_eq!(
        (got.relax.iterations, got.relax.converged),
        (want.relax.iterations, want.relax.converged)
    );

    // With muscles: relaxation adds nothing beyond where the anchors themselves land.
    let model = random_model(82, 4000, SkinParams::default());
    let extent = model.skin.extent() as f64;
    let input = model.frame_input(&Pose::rest(model.body.skeleton.len()));
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame(&input).unwrap();
    let got = engine.read_back().unwrap();
    let anchors_off = max_point_error(&engine.read_anchors().unwrap(), &model.rest_positions);
    let moved = max_point_error(&got.positions, &model.rest_positions);
    assert!(
        moved <= anchors_off + 1e-6 * extent,
        "moved {moved}; the anchors are {anchors_off} off the rest skin"
    );
}

#[test]
fn zero_iterations_return_the_anchors() {
    let model = random_model(91, 1000, SkinParams::default());
    let input = &poses(&model, 91, 1)[0];
    let mut engine = Engine::new(ctx(), &model).unwrap();
    engine.frame_with(input, RelaxRun::exactly(0)).unwrap();
    let got = engine.read_back().unwrap();
    let anchors = engine.read_anchors().unwrap();
    assert_eq!(got.positions, anchors);
    assert_eq!((got.relax.iterations, got.relax.residual), (0, 0.0));
    // ... and those are the forward map of the GPU's own slice frames.
    let frames = engine.read_slice_frames().unwrap();
    let mut want = vec![[0.0f32; 4]; model.vertex_count()];
    cpu::forward_map(
        &input.component_world,
        &frames,
        &model.anchors,
        &model.anchor_weights,
        &model.blend_anchors,
        &model.blend_weights,
        &input.segment_world,
        &model.lbs_influences,
        &model.lbs_local,
        &mut want,
    );
    assert!(
        max_point_error(&anchors, &want)
            <= conformance::FORWARD_MAP_BOUND * model.skin.extent() as f64
    );
}

/// No history between frames: A, B, A gives the first A's bits again; and so does a new engine.
#[test]
fn frames_are_independent_and_bit_identical() {
    let model = random_model(101, 3000, SkinParams::default());
    let inputs = poses(&model, 101, 2);
    let mut engine = Engine::new(ctx(), &model).unwrap();
    let run = |engine: &mut Engine, input: &FrameInput| {
        engine.frame(input).unwrap();
        engine.read_back().unwrap()
    };
    let a = run(&mut engine, &inputs[0]);
    let b = run(&mut engine, &inputs[1]);
    let a2 = run(&mut engine, &inputs[0]);
    let a3 = run(&mut Engine::new(ctx(), &model).unwrap(), &inputs[0]);
    assert_ne!(a.positions, b.positions);
    for other in [&a2, &a3] {
        assert_eq!(
            bytemuck::cast_slice::<_, u32>(&a.positions),
            bytemuck::cast_slice::<_, u32>(&other.positions)
        );
        assert_eq!(
            bytemuck::cast_slice::<_, u32>(&a.normals),
            bytemuck::cast_slice::<_, u32>(&other.normals)
        );
        assert_eq!(
            (a.relax.iterations, a.relax.residual.to_bits()),
            (other.relax.iterations, other.relax.residual.to_bits())
        );
    }
}

/// With at most 8 workgroups per dimension the per-vertex passes run on a 2D grid.
#[test]
fn two_dimensional_dispatch_grid() {
    let model = random_model(111, 1500, SkinParams::default());
    let options = EngineOptions {
        max_workgroups_per_dimension: Some(8),
        ..EngineOptions::default()
    };
    let inputs = poses(&model, 111, 1);
    let mut engine = Engine::with_options(ctx(), &model, &options).unwrap();
    let (x, y) = engine.vertex_grid();
    assert!(
        x == 8 && y > 1 && (x * y * sinew::layout::WORKGROUP_SIZE) as usize >= model.vertex_count(),
        "grid {x} x {y}"
    );
    engine
        .frame_with(&inputs[0], RelaxRun::exactly(conformance::RELAX_ITERATIONS))
        .unwrap();
    let got = engine.read_back().unwrap();
    let mut plain = Engine::new(ctx(), &model).unwrap();
    plain
        .frame_with(&inputs[0], RelaxRun::exactly(conformance::RELAX_ITERATIONS))
        .unwrap();
    let want = plain.read_back().unwrap();
    assert_eq!(
        (&got.positions, &got.normals, got.relax.iterations),
        (&want.positions, &want.normals, want.relax.iterations),
        "the same bits on either grid"
    );
    // And early stop (whose finalize grid the control pass writes) on the 2D grid.
    let params = SkinParams {
        tolerance: 1e-3,
        check_every: 3,
        ..SkinParams::default()
    };
    let model = random_model(111, 1500, params);
    let mut engine = Engine::with_options(ctx(), &model, &options).unwrap();
    let want = cpu::frame(&model, &inputs[0], None).expect("CPU frame");
    engine.run_relax(&want.anchors, engine.schedule()).unwrap();
    let got = engine.read_back().unwrap();
    assert!(
        got.relax.converged && got.relax.iterations < model.params.iterations,
        "{}",
        got.relax.iterations
    );
    assert_eq!(got.relax.iterations, want.relax.iterations);
    assert!(
        max_point_error(&got.positions, &want.positions)
            <= conformance::RELAX_BOUND * model.skin.extent() as f64
    );
}

#[test]
fn buffers_past_the_limits_are_refused() {
    let model = random_model(121, 2000, SkinParams::default());
    // A binding limit too small for the skin: refused before anything is created.
    let small = BufferLimits {
        max_storage_buffer_binding_size: 16 * 1000,
        max_buffer_size: 1 << 30,
    };
    match Engine::with_options(
        ctx(),
        &model,
        &EngineOptions {
            limits: Some(small),
            ..EngineOptions::default()
        },
    ) {
        Err(Error::Limit {
            what,
            needed,
            limit,
            available,
            advice,
        }) => {
            assert_eq!(limit, "max_storage_buffer_binding_size");
            assert_eq!(available, 16 * 1000);
            assert!(needed > available, "{what}: {needed}");
            assert!(!advice.is_empty());
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(_) => panic!("a 2000-vertex skin fit a 16000-byte binding"),
    }
    // A buffer limit below the binding limit names the buffer limit.
    let small = BufferLimits {
        max_storage_buffer_binding_size: 1 << 30,
        max_buffer_size: 20_000,
    };
    let err = Engine::with_options(
        ctx(),
        &model,
        &EngineOptions {
            limits: Some(small),
            ..EngineOptions::default()
        },
    )
    .err()
    .expect("refused");
    assert!(
        matches!(
            err,
            Error::Limit {
                limit: "max_buffer_size",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("max_buffer_size"), "{err}");
    // A limit that fits works, and the engine reports what it checked against.
    let fits = BufferLimits {
        max_storage_buffer_binding_size: 1 << 27,
        max_buffer_size: 1 << 28,
    };
    let engine = Engine::with_options(
        ctx(),
        &model,
        &EngineOptions {
            limits: Some(fits),
            ..EngineOptions::default()
        },
    )
    .unwrap();
    assert!(engine.limits().max_storage_buffer_binding_size <= 1 << 27);
}

/// Springs past one storage binding (issue 14 point 3): with a binding limit that holds every
/// other buffer but not the springs, they are split into several buffers, each iteration
/// dispatches once per chunk, and every frame is the unchunked engine's bit for bit (also with
/// an early stop, and with the 2D dispatch grid).
#[test]
fn springs_past_one_binding_are_split_and_change_nothing() {
    let model = random_model(122, 3000, SkinParams::default());
    let v = model.vertex_count() as u64;
    let others = [
        16 * v,
        12 * model.skin.triangles.len() as u64,
        4 * model.skin.vertex_triangles.len() as u64,
        48 * model.body.rigids.len() as u64,
    ];
    let limit = others.into_iter().max().unwrap().next_multiple_of(256);
    let spring_bytes = 12 * sinew::cpu::relax::SpringBlocks::entries(model.spring_offsets()) as u64;
    assert!(
        spring_bytes > 2 * limit,
        "{spring_bytes} bytes of springs, limit {limit}"
    );
    let inputs = poses(&model, 122, 2);
    for max_workgroups in [None, Some(8)] {
        let options = |limits| EngineOptions {
            limits,
            max_workgroups_per_dimension: max_workgroups,
            ..EngineOptions::default()
        };
        let mut whole = Engine::with_options(ctx(), &model, &options(None)).unwrap();
        let small = BufferLimits {
            max_storage_buffer_binding_size: limit,
            max_buffer_size: 1 << 30,
        };
        let mut split = Engine::with_options(ctx(), &model, &options(Some(small))).unwrap();
        assert_eq!(whole.spring_chunk_count(), 1);
        let chunks = split.spring_chunk_count();
        assert!(
            chunks as u64 >= spring_bytes.div_ceil(limit),
            "{chunks} chunks for {spring_bytes} bytes in bindings of {limit}"
        );
        for input in &inputs {
            for run in [RelaxRun::exactly(9), whole.schedule()] {
                whole.frame_with(input, run).unwrap();
                split.frame_with(input, run).unwrap();
                let (a, b) = (whole.read_back().unwrap(), split.read_back().unwrap());
                assert_eq!(a.positions, b.positions, "{chunks} chunks, {run:?}");
                assert_eq!(
                    (a.relax.iterations, a.relax.residual),
                    (b.relax.iterations, b.relax.residual)
                );
            }
        }
        eprintln!("springs: {spring_bytes} bytes in {chunks} buffers of at most {limit}; frames equal bit for bit");
    }
}

/// Several iterations per dispatch (`relax_patch.wgsl`) give the frames of one iteration per
/// dispatch and of the CPU reference within the relax bound, on skins of one patch (all 64
/// iterations in one dispatch; the paper's size fits one patch on lavapipe's 32 KiB) and on
/// skins of many patches (three per dispatch), with the model's early-stopping schedule and
/// with exactly 64 iterations, and with the per-vertex passes on a 2D dispatch grid.
#[test]
fn several_iterations_per_dispatch_are_the_plain_iterations() {
    for (seed, vertices, max_workgroups) in [
        (141u64, 400usize, None),
        (142, 2000, None),
        (144, 9000, None),
        (143, 16000, Some(16)),
    ] {
        let model = random_model(seed, vertices, SkinParams::default());
        let bound = conformance::RELAX_BOUND * model.skin.extent() as f64;
        let options = |patches| EngineOptions {
            relax_patches: Some(patches),
            max_workgroups_per_dimension: max_workgroups,
            ..EngineOptions::default()
        };
        let mut plain = Engine::with_options(ctx(), &model, &options(false)).unwrap();
        let mut patched = Engine::with_options(ctx(), &model, &options(true)).unwrap();
        let capacity = sinew::gpu::pipelines::Pipelines::patch_capacity(&ctx().device);
        let whole = model.vertex_count() <= capacity;
        for run in [RelaxRun::exactly(64), patched.schedule()] {
            let (patches, dispatches) = patched.relax_patches(&run);
            assert!(patches >= 1, "seed {seed}: a patch plan");
            assert_eq!(whole, patches == 1);
            let (none, plain_dispatches) = plain.relax_patches(&run);
            assert_eq!(none, 0);
            assert_eq!(plain_dispatches.len(), run.iterations as usize);
            let k = dispatches.iter().map(|d| d.count).max().unwrap_or(0);
            if run == RelaxRun::exactly(64) {
                // A one-patch skin: all 64 iterations in one dispatch that measures its step.
                if whole {
                    assert_eq!(dispatches.len(), 1, "seed {seed}");
                    assert!(dispatches[0].step && dispatches[0].count == 64);
                } else {
                    assert_eq!(k, 3, "seed {seed}: iterations per dispatch");
                }
            }
            for input in &poses(&model, seed, 2) {
                plain.frame_with(input, run).unwrap();
                patched.frame_with(input, run).unwrap();
                let (a, b) = (plain.read_back().unwrap(), patched.read_back().unwrap());
                let err = max_point_error(&a.positions, &b.positions);
                assert!(
                    err <= bound,
                    "seed {seed} {run:?}: patched vs plain {err:e}"
                );
                assert_eq!(
                    a.relax.iterations, b.relax.iterations,
                    "seed {seed} {run:?}"
                );
                // The step measured inside the patch is the residual pass's, bit for bit.
                assert_eq!(
                    a.relax.residual.to_bits(),
                    b.relax.residual.to_bits(),
                    "seed {seed} {run:?}"
                );
                assert_eq!(a.relax.converged, b.relax.converged);
                eprintln!("seed {seed}, {patches} patches, {k} iterations per dispatch, {run:?}: patched vs plain {err:.2e} (bound {bound:.2e})");
                if run == RelaxRun::exactly(64) {
                    let cpu = cpu::frame(&model, input, Some(64))
                        .expect("CPU frame")
                        .positions;
                    let err = max_point_error(&cpu, &b.positions);
                    assert!(err <= bound, "seed {seed}: patched vs CPU {err:e}");
                }
            }
        }
    }
}

/// A bad hand-built model is the same clear error on both backends (`Model::validate`), not a
/// panic on the CPU.
#[test]
fn a_bad_model_is_the_same_error_on_the_cpu_and_the_gpu() {
    use sinew::backend::{BackendChoice, Deformer};
    let mut model = random_model(132, 500, SkinParams::default());
    let v = model.vertex_count() as u32;
    model.springs[5].neighbour = v + 3;
    let cpu = Deformer::new(&model, BackendChoice::Cpu)
        .err()
        .expect("refused on the CPU");
    let gpu = Deformer::new(&model, BackendChoice::Gpu)
        .err()
        .expect("refused on the GPU");
    assert_eq!(cpu.to_string(), gpu.to_string());
    assert!(
        cpu.to_string().contains("model.springs[5].neighbour"),
        "{cpu}"
    );
    let mut model = random_model(133, 500, SkinParams::default());
    model.skin.triangles[7][1] = v;
    let cpu = Deformer::new(&model, BackendChoice::Cpu)
        .err()
        .expect("refused on the CPU");
    assert!(cpu.to_string().contains("model.skin.triangles[7]"), "{cpu}");
}

#[test]
fn bad_inputs_are_errors_not_panics() {
    let model = random_model(131, 500, SkinParams::default());
    let mut engine = Engine::new(ctx(), &model).unwrap();
    let mut input = poses(&model, 131, 1).remove(0);
    input.segment_world.pop();
    assert!(matches!(engine.frame(&input), Err(Error::Input { .. })));
    let mut input = poses(&model, 131, 1).remove(0);
    input.component_world.push(Affine34::IDENTITY);
    let err = engine.frame(&input).unwrap_err();
    assert!(err.to_string().contains("component_world"), "{err}");
    assert!(matches!(
        engine.run_relax(&[[0.0; 4]; 3], RelaxRun::exactly(4)),
        Err(Error::Input { .. })
    ));
    assert!(
        matches!(
            engine.run_forward_map(&poses(&model, 131, 1)[0], Some(&[])),
            Err(Error::Input { .. })
        ) || model.packed.slices.is_empty()
    );

    // A model whose anchor names a component that does not exist.
    let mut broken = model.clone();
    broken.anchors[7] = VertexAnchor::rigid(999, [0.0; 3]);
    let err = Engine::new(ctx(), &broken).err().expect("refused");
    assert!(err.to_string().contains("anchors[7]"), "{err}");
    let mut broken = model.clone();
    broken.springs[3].neighbour = 1 << 30;
    let err = Engine::new(ctx(), &broken).err().expect("refused");
    assert!(err.to_string().contains("springs[3]"), "{err}");
    // The engine still works after refusing.
    engine.frame(&poses(&model, 131, 1)[0]).unwrap();
}

#[test]
fn no_such_adapter_says_how_to_get_one() {
    let request = AdapterRequest {
        backends: None,
        name: Some("no-such-adapter".into()),
    };
    match GpuContext::with_request(&request) {
        Err(Error::Gpu(message)) => {
            for needle in [
                "no-such-adapter",
                "mesa-vulkan-drivers",
                "libvulkan1",
                "WGPU_BACKEND=vulkan",
                "WGPU_ADAPTER_NAME=llvmpipe",
            ] {
                assert!(
                    message.contains(needle),
                    "{needle:?} missing from: {message}"
                );
            }
        }
        Err(e) => panic!("wrong error: {e}"),
        Ok(c) => panic!("found {:?}", c.info),
    }
}

#[test]
fn outputs_are_vertex_buffers_and_timestamps_are_reported() {
    let model = random_model(141, 1000, SkinParams::default());
    let mut engine = Engine::new(ctx(), &model).unwrap();
    for buffer in [engine.positions_buffer(), engine.normals_buffer()] {
        let u = buffer.usage();
        assert!(
            u.contains(
                wgpu::BufferUsages::VERTEX
                    | wgpu::BufferUsages::STORAGE
                    | wgpu::BufferUsages::COPY_SRC
            ),
            "{u:?}"
        );
        assert_eq!(buffer.size(), 16 * model.vertex_count() as u64);
    }
    engine.frame(&poses(&model, 141, 1)[0]).unwrap();
    let out = engine.read_back().unwrap();
    match out.pass_ms {
        Some(ms) => {
            assert!(ctx().has_timestamps());
            eprintln!("pass_ms: {ms:?}");
            for t in [ms.slice_frames, ms.forward_map, ms.relax, ms.normals] {
                assert!(t.is_finite() && t >= 0.0, "{ms:?}");
            }
            assert!(ms.relax > 0.0, "64 relax iterations took no time: {ms:?}");
        }
        None => assert!(!ctx().has_timestamps()),
    }
    // A single pass run is not a frame: no per-pass times for it.
    engine.run_normals(&out.positions).unwrap();
    assert!(engine.read_back().unwrap().pass_ms.is_none());
}

/// A renderer that shares the device draws the engine's output buffers directly, as vertex
/// buffers (positions and normals, `Float32x4`, stride 16), with no read-back: every skin
/// vertex lands on a lit pixel and every lit pixel holds one.
#[test]
fn a_renderer_on_the_same_device_draws_the_outputs() {
    let shared = GpuContext::from_device(
        ctx().device.clone(),
        ctx().queue.clone(),
        ctx().info.clone(),
    );
    let model = random_model(151, 600, SkinParams::default());
    let mut engine = Engine::new(&shared, &model).unwrap();
    engine.frame(&poses(&model, 151, 1)[0]).unwrap();
    let positions = engine.read_back().unwrap().positions;
    let (center, half) = square_around(&positions);
    let pipeline = point_pipeline(&shared.device, center, half);
    let lit = draw_outputs(&shared, &pipeline, &engine, model.vertex_count() as u32);
    assert_vertices_are_the_lit_pixels(&positions, &lit, center, half);
}

/// Side of the square target that the renderer test draws into, in pixels.
const RENDER_SIZE: u32 = 64;

/// The renderer's view: center and half side of a square 10% wider than the skin's xy extent.
fn square_around(positions: &[[f32; 4]]) -> ([f32; 2], f32) {
    let (lo, hi) = positions
        .iter()
        .fold(([f32::MAX; 2], [f32::MIN; 2]), |(lo, hi), p| {
            (
                [lo[0].min(p[0]), lo[1].min(p[1])],
                [hi[0].max(p[0]), hi[1].max(p[1])],
            )
        });
    (
        [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0],
        0.55 * (hi[0] - lo[0]).max(hi[1] - lo[1]),
    )
}

/// A point-list pipeline reading positions and normals as two `Float32x4` buffers, stride 16.
fn point_pipeline(device: &wgpu::Device, center: [f32; 2], half: f32) -> wgpu::RenderPipeline {
    let source = format!(
        "struct Out {{ @builtin(position) clip: vec4<f32>, @location(0) n: vec3<f32> }}
         @vertex fn vs(@location(0) p: vec4<f32>, @location(1) n: vec4<f32>) -> Out {{
             return Out(vec4<f32>((p.xy - vec2<f32>({}, {})) / {}, 0.5, 1.0), n.xyz);
         }}
         @fragment fn fs(v: Out) -> @location(0) vec4<f32> {{ return vec4<f32>(abs(v.n), 1.0); }}",
        center[0], center[1], half
    );
    let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(source.into()),
    });
    let attribute = |location| {
        [wgpu::VertexAttribute {
            format: wgpu::VertexFormat::Float32x4,
            offset: 0,
            shader_location: location,
        }]
    };
    let (a0, a1) = (attribute(0), attribute(1));
    let layout = |attributes| wgpu::VertexBufferLayout {
        array_stride: 16,
        step_mode: wgpu::VertexStepMode::Vertex,
        attributes,
    };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: None,
        layout: None,
        vertex: wgpu::VertexState {
            module: &module,
            entry_point: Some("vs"),
            compilation_options: Default::default(),
            buffers: &[Some(layout(&a0)), Some(layout(&a1))],
        },
        primitive: wgpu::PrimitiveState {
            topology: wgpu::PrimitiveTopology::PointList,
            ..Default::default()
        },
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState {
            module: &module,
            entry_point: Some("fs"),
            compilation_options: Default::default(),
            targets: &[Some(wgpu::TextureFormat::Rgba8Unorm.into())],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Draws the engine's output buffers, bound as they are, and reads back which pixels are lit.
fn draw_outputs(
    shared: &GpuContext,
    pipeline: &wgpu::RenderPipeline,
    engine: &Engine,
    vertices: u32,
) -> Vec<bool> {
    let device = &shared.device;
    let target = device.create_texture(&wgpu::TextureDescriptor {
        label: None,
        size: wgpu::Extent3d {
            width: RENDER_SIZE,
            height: RENDER_SIZE,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8Unorm,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        view_formats: &[],
    });
    let view = target.create_view(&Default::default());
    let mut encoder = device.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: None,
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(wgpu::Color::TRANSPARENT),
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(pipeline);
        pass.set_vertex_buffer(0, engine.positions_buffer().slice(..));
        pass.set_vertex_buffer(1, engine.normals_buffer().slice(..));
        pass.draw(0..vertices, 0..1);
    }
    read_lit(shared, &target, encoder)
}

/// Copies `target` out after `encoder`'s work and maps it: per pixel, whether alpha is 255.
fn read_lit(
    shared: &GpuContext,
    target: &wgpu::Texture,
    mut encoder: wgpu::CommandEncoder,
) -> Vec<bool> {
    let device = &shared.device;
    let readback = device.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: (RENDER_SIZE * RENDER_SIZE * 4) as u64,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            texture: target,
            mip_level: 0,
            origin: wgpu::Origin3d::ZERO,
            aspect: wgpu::TextureAspect::All,
        },
        wgpu::TexelCopyBufferInfo {
            buffer: &readback,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(RENDER_SIZE * 4),
                rows_per_image: None,
            },
        },
        wgpu::Extent3d {
            width: RENDER_SIZE,
            height: RENDER_SIZE,
            depth_or_array_layers: 1,
        },
    );
    shared.queue.submit([encoder.finish()]);
    readback
        .slice(..)
        .map_async(wgpu::MapMode::Read, |r| r.unwrap());
    device.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    readback
        .slice(..)
        .get_mapped_range()
        .unwrap()
        .chunks_exact(4)
        .map(|px| px[3] == 255)
        .collect()
}

/// Every vertex lands on a lit pixel, over 50 are lit, and every lit pixel holds a vertex.
fn assert_vertices_are_the_lit_pixels(
    positions: &[[f32; 4]],
    lit: &[bool],
    center: [f32; 2],
    half: f32,
) {
    // Where each vertex should land (clip y up, texture rows down), with a pixel of slack.
    let pixel = |p: &[f32; 4]| {
        let ndc = [(p[0] - center[0]) / half, (p[1] - center[1]) / half];
        (
            ((ndc[0] * 0.5 + 0.5) * RENDER_SIZE as f32) as i32,
            ((0.5 - ndc[1] * 0.5) * RENDER_SIZE as f32) as i32,
        )
    };
    let near = |x: i32, y: i32, f: &dyn Fn(i32, i32) -> bool| {
        (-1..=1).any(|dy| (-1..=1).any(|dx| f(x + dx, y + dy)))
    };
    let is_lit = |x: i32, y: i32| {
        (0..RENDER_SIZE as i32).contains(&x)
            && (0..RENDER_SIZE as i32).contains(&y)
            && lit[(y * RENDER_SIZE as i32 + x) as usize]
    };
    let expected: Vec<(i32, i32)> = positions.iter().map(pixel).collect();
    assert!(
        expected.iter().all(|&(x, y)| near(x, y, &is_lit)),
        "a vertex drew no pixel"
    );
    let count = lit.iter().filter(|&&l| l).count();
    assert!(count > 50, "{count} pixels lit");
    for y in 0..RENDER_SIZE as i32 {
        for x in 0..RENDER_SIZE as i32 {
            if is_lit(x, y) {
                assert!(
                    near(x, y, &|a, b| expected.contains(&(a, b))),
                    "pixel ({x}, {y}) lit with no vertex there"
                );
            }
        }
    }
}
