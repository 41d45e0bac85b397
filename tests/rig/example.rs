//! The example rig (tests/data/rig/example.json) loads into the expected body: skeleton,
//! components, mesh bone, muscles, skin parameters, animation and skin, values checked by hand.

use glam::{Quat, Vec3};
use sinew::animation::Interpolation;
use sinew::body::RigidShape;
use sinew::skin::EdgeWeights;

use crate::support::{close, example_rig, DEG};

/// Segments: parents first, rest transforms and limits in radians, FK at rest.
#[test]
fn example_loads_the_skeleton() {
    let rig = example_rig();
    let sk = &rig.body.skeleton;
    // Listed tail, body, foot, leg; parents come first, the file's order otherwise.
    let names: Vec<&str> = sk.segments.iter().map(|s| s.name.as_str()).collect();
    assert_eq!(names, ["body", "tail", "leg", "foot"]);
    let parents: Vec<Option<usize>> = sk.segments.iter().map(|s| s.parent).collect();
    assert_eq!(parents, [None, Some(0), Some(0), Some(2)]);
    // Rest transforms: degrees to radians, intrinsic XYZ.
    let tail = &sk.segments[1];
    assert!(
        tail.rest_rotation
            .angle_between(Quat::from_rotation_x(10.0 * DEG))
            < 1e-6
    );
    assert_eq!(sk.segments[3].rest_translation, Vec3::new(0.0, -0.5, 0.0));
    // Limits in radians; a segment without limits is free.
    assert!(close(
        sk.segments[2].limits_min,
        Vec3::new(-60.0, -10.0, -10.0) * DEG,
        1e-7
    ));
    assert!(close(
        sk.segments[3].limits_max,
        Vec3::new(30.0, 0.0, 0.0) * DEG,
        1e-7
    ));
    assert_eq!(sk.segments[0].limits_min, Vec3::NEG_INFINITY);
    assert_eq!(sk.segments[0].limits_max, Vec3::INFINITY);
    // FK at rest: the foot's origin is body + leg + foot translations.
    let world = sk.rest_world();
    assert!(close(
        world[3].transform_point3(Vec3::ZERO),
        Vec3::new(0.0, 0.25, 0.3),
        1e-6
    ));
}

/// Components: bones in file order, then stuffing, on their segments, ellipsoids as given.
#[test]
fn example_loads_the_components_in_order() {
    let rig = example_rig();
    let body = &rig.body;
    assert_eq!(body.bone_count, 4);
    let comp: Vec<&str> = (0..body.component_count())
        .map(|c| body.component_name(c))
        .collect();
    assert_eq!(
        comp,
        [
            "spine",
            "femur",
            "foot_bone",
            "tail_bone",
            "belly",
            "thigh",
            "tail_lift"
        ]
    );
    assert_eq!(
        body.rigids.iter().map(|r| r.segment).collect::<Vec<_>>(),
        [0, 2, 3, 1, 0]
    );
    match &body.rigids[4].shape {
        RigidShape::Ellipsoid(e) => {
            assert_eq!(e.radii, Vec3::new(0.25, 0.2, 0.4));
            assert!(e.rotation.angle_between(Quat::from_rotation_z(15.0 * DEG)) < 1e-6);
        }
        other => panic!("{other:?}"),
    }
}

/// The mesh bone: its OBJ cube scaled, turned and moved as the file says.
#[test]
fn example_loads_the_mesh_bone_transformed() {
    let rig = example_rig();
    // The mesh bone: the cube [-1, 1]^3 scaled by (0.1, 0.05, 0.2), turned 90 degrees about Y
    // ((x, y, z) -> (z, y, -x)) and moved by (0, -0.05, 0.05).
    match &rig.body.rigids[2].shape {
        RigidShape::Mesh(m) => {
            assert_eq!(m.vertices.len(), 8);
            assert_eq!(m.triangles.len(), 12);
            assert!(
                close(m.bbox_center, Vec3::new(0.0, -0.05, 0.05), 1e-6),
                "{}",
                m.bbox_center
            );
            assert!(
                close(m.bbox_half, Vec3::new(0.2, 0.05, 0.1), 1e-6),
                "{}",
                m.bbox_half
            );
            // File vertex 2 is (1, -1, -1): scaled (0.1, -0.05, -0.2), turned (-0.2, -0.05, -0.1).
            assert!(
                close(m.vertices[1], Vec3::new(-0.2, -0.1, -0.05), 1e-6),
                "{}",
                m.vertices[1]
            );
        }
        other => panic!("{other:?}"),
    }
}

/// Muscles: attachments resolved on their bones, the file's shape fields, defaults elsewhere.
#[test]
fn example_loads_the_muscles() {
    let rig = example_rig();
    let body = &rig.body;
    // Muscles: attachments resolved on their bones (center + rotation * (radii ⊙ at)).
    let thigh = &body.muscles[0];
    assert_eq!((thigh.origins[0].bone, thigh.insertions[1].bone), (0, 1));
    assert!(
        close(thigh.origins[0].local, Vec3::new(0.056, -0.056, 0.3), 1e-6),
        "{}",
        thigh.origins[0].local
    );
    assert!(close(
        thigh.insertions[1].local,
        Vec3::new(-0.035, -0.125, 0.025),
        1e-6
    ));
    assert_eq!(thigh.insertions[1].segment, 2);
    assert_eq!(
        (
            thigh.slices,
            thigh.ring,
            thigh.thickness_ratio,
            thigh.volume_exponent
        ),
        (8, 12, 0.6, 1.0)
    );
    assert_eq!(thigh.scale[3], [1.2, 1.1]);
    assert!(thigh.offset.is_empty() && thigh.twist.is_empty());
    let lift = &body.muscles[1];
    assert_eq!(
        (
            lift.slices,
            lift.ring,
            lift.thickness_ratio,
            lift.volume_exponent
        ),
        (4, 8, 0.6, 0.5)
    );
    assert!(lift.scale.is_empty());
    assert_eq!(lift.offset[1], Vec3::new(0.0, 0.01, 0.0));
    assert!((lift.twist[3] - 15.0 * DEG).abs() < 1e-7);
}

/// The second muscle's rest length, from the segments' rest places (computed by hand).
#[test]
fn example_loads_the_muscle_rest_length() {
    let rig = example_rig();
    // Its rest length, from the segments' rest places: origins' midpoint on the spine at
    // (0, 1 + 0.04, -0.35); insertions' midpoint on the tail bone, in the tail's frame
    // (0, 0.018, -0.075), turned 10 degrees about X and moved to (0, 1.1, -0.6).
    let packed = sinew::model::PackedMuscles::new(&rig.body);
    let (s, c) = (10.0 * DEG).sin_cos();
    let ins = Vec3::new(
        0.0,
        1.1 + 0.018 * c + 0.075 * s,
        -0.6 + 0.018 * s - 0.075 * c,
    );
    let expected = (ins - Vec3::new(0.0, 1.04, -0.35)).length();
    assert!(
        (packed.rest[1].rest_length - expected).abs() < 1e-6,
        "{} vs {expected}",
        packed.rest[1].rest_length
    );
}

/// Parameters: the given values, the rest from `SkinParams::default()`.
#[test]
fn example_loads_the_skin_params() {
    let rig = example_rig();
    let p = &rig.params;
    assert_eq!(
        (
            p.edge_stiffness,
            p.compress_ratio,
            p.edge_weights,
            p.iterations
        ),
        (2.0, 0.4, EdgeWeights::Area, 32)
    );
    assert_eq!((p.prestretch, p.check_every), (0.0, 8));
}

/// Animation: keys by body segment index, in radians; absent segments at rest.
#[test]
fn example_loads_the_animation() {
    let rig = example_rig();
    let a = &rig.animation;
    assert_eq!(
        (a.fps, a.interpolation, a.looping, a.keys.len()),
        (24.0, Interpolation::Smooth, false, 3)
    );
    assert_eq!(a.frame_count(), 25);
    assert!(a.keys[0]
        .angles
        .iter()
        .chain(&a.keys[0].translations)
        .all(|v| *v == Vec3::ZERO));
    assert!(close(
        a.keys[1].angles[2],
        Vec3::new(30.0, 0.0, 0.0) * DEG,
        1e-7
    ));
    assert!(close(
        a.keys[1].angles[1],
        Vec3::new(0.0, 20.0, 0.0) * DEG,
        1e-7
    ));
    assert_eq!(a.keys[1].translations[0], Vec3::new(0.0, 0.05, 0.0));
    assert_eq!(a.keys[2].angles[3], Vec3::new(10.0 * DEG, 0.0, 0.0));
    let pose = a.sample(4, 0.5);
    assert!(close(pose.angles[2], Vec3::new(30.0, 0.0, 0.0) * DEG, 1e-6));
}

/// The skin: the file's 162 vertices and their texture coordinates, a closed mesh once built.
#[test]
fn example_loads_the_closed_skin() {
    let rig = example_rig();
    assert_eq!(rig.skin_mesh.positions.len(), 162);
    assert_eq!(rig.skin_mesh.triangles.len(), 320);
    assert!(rig.skin_mesh.has_texcoords());
    let skin = rig.skin();
    assert_eq!(skin.vertex_count(), 162);
    assert_eq!(skin.warnings.boundary_edges, 0);
}
