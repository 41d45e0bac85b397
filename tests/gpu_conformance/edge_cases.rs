//! Every pass against the CPU on hand-made edge cases: a tetrahedron, a sphere with
//! far-extrapolated muscle anchors and without muscles, mesh bones, and isolated vertices with
//! no triangles.

use glam::{Quat, Vec3};
use sinew::body::{
    Body, Ellipsoid, MeshBone, Muscle, Pose, Rigid, RigidShape, Segment, Skeleton, TissueKind,
};
use sinew::conformance::run_case;
use sinew::cpu;
use sinew::gpu::Engine;
use sinew::layout::VertexAnchor;
use sinew::math::SplitMix64;
use sinew::model::{FrameInput, Model, PackedMuscles, SkinParams};
use sinew::skin::Skin;

use crate::{assert_case, ctx};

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
