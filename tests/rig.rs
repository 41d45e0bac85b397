//! The rig file (SPEC §6): the example rig loads into the expected body (values checked by
//! hand from the file), load -> save -> load gives an equal rig, and every validation error
//! names the item and the field.

use std::path::{Path, PathBuf};

use glam::{Quat, Vec3};
use serde_json::{json, Value};
use sinew::animation::Interpolation;
use sinew::body::RigidShape;
use sinew::rig::{load_rig, save_rig, Rig};
use sinew::skin::EdgeWeights;
use sinew::Error;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig")
}

fn example_path() -> PathBuf {
    data_dir().join("example.json")
}

/// A fresh, empty directory under the system temp dir, unique to this test and process.
fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-rig-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The example rig as JSON, its OBJ paths made absolute so it can be written anywhere.
fn example_value() -> Value {
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(example_path()).unwrap()).unwrap();
    let abs = |name: &str| json!(data_dir().join(name).display().to_string());
    v["skin"]["obj"] = abs("skin.obj");
    v["bones"][2]["mesh"]["obj"] = abs("foot.obj");
    v
}

fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
    (a - b).abs().max_element() <= tol
}

const DEG: f32 = std::f32::consts::PI / 180.0;

/// The example rig, loaded (a few hundred vertices: cheap enough to load in every test).
fn example_rig() -> Rig {
    load_rig(&example_path()).unwrap()
}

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

#[test]
fn load_save_load_gives_an_equal_rig() {
    let dir = temp_dir("roundtrip");
    for f in ["skin.obj", "foot.obj"] {
        std::fs::copy(data_dir().join(f), dir.join(f)).unwrap();
    }
    let first = load_rig(&example_path()).unwrap();
    let saved = dir.join("saved.json");
    save_rig(&saved, &first.source).unwrap();
    let second = load_rig(&saved).unwrap();
    assert_eq!(second.source, first.source);
    assert_eq!(second.body, first.body);
    assert_eq!(second.params, first.params);
    assert_eq!(second.animation, first.animation);
    assert_eq!(second.skin_mesh, first.skin_mesh);
    // Saving is stable: the saved file saves to the same text.
    let again = dir.join("again.json");
    save_rig(&again, &second.source).unwrap();
    let text = std::fs::read_to_string(&saved).unwrap();
    assert_eq!(std::fs::read_to_string(&again).unwrap(), text);
    // Defaults are written out, short arrays and objects stay on one line.
    assert!(text.contains("\"check_every\": 8"), "{text}");
    assert!(text.contains("\"thickness_ratio\": 0.6"), "{text}");
    assert!(
        text.contains("{ \"bone\": \"spine\", \"at\": [0.7, -0.7, 0.6] }"),
        "{text}"
    );
    // Nothing but the two files (and the copied meshes) is left: temporaries were renamed.
    assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 4);
}

#[test]
fn f32_values_survive_save_and_load_exactly() {
    let dir = temp_dir("f32");
    let path = dir.join("f.json");
    let mut rig_file: sinew::rig::RigFile = serde_json::from_value(example_value()).unwrap();
    let mut rng = sinew::math::SplitMix64(11);
    for round in 0..40 {
        // Values that need all of f32's digits, from 1e-6 to 1e6, both signs; and the extremes.
        let mut values: Vec<f32> = (0..3 * rig_file.segments.len() + 3)
            .map(|_| rng.range(-1.0, 1.0) * 10f32.powi(rng.below(13) as i32 - 6))
            .collect();
        if round == 0 {
            values[..6].copy_from_slice(&[
                f32::MAX,
                f32::MIN_POSITIVE,
                1e-45,
                0.1,
                1.0 / 3.0,
                -0.0,
            ]);
        }
        for (i, seg) in rig_file.segments.iter_mut().enumerate() {
            seg.rest.translation = [values[3 * i], values[3 * i + 1], values[3 * i + 2]];
        }
        let n = values.len();
        let keys = rig_file.animation.as_mut().unwrap().keys.as_mut().unwrap();
        keys[1]
            .translations
            .insert("body".into(), [values[n - 3], values[n - 2], values[n - 1]]);
        save_rig(&path, &rig_file).unwrap();
        let back =
            sinew::rig::parse_rig(&std::fs::read_to_string(&path).unwrap(), "f.json").unwrap();
        assert_eq!(back, rig_file, "round {round}");
    }
}

/// The example of SPEC §6, verbatim: the schema mirrors the spec, so it parses (its names refer
/// to segments it does not list, so it would not validate).
const SPEC_EXAMPLE: &str = r#"{
  "format": "sinew-rig", "version": 1,
  "skin": { "obj": "horse.obj" },
  "segments": [
    { "name": "pelvis", "parent": null,
      "rest": { "translation": [0, 1.2, 0], "rotation_deg": [0, 0, 0] },
      "limits_deg": { "min": [-45, -30, -30], "max": [45, 30, 30] } }
  ],
  "bones": [
    { "name": "femur_l", "segment": "thigh_l",
      "ellipsoid": { "center": [0, -0.2, 0], "radii": [0.04, 0.22, 0.04], "rotation_deg": [0, 0, 0] } },
    { "name": "skull", "segment": "head",
      "mesh": { "obj": "skull.obj", "translation": [0, 0, 0], "rotation_deg": [0, 0, 0], "scale": [1, 1, 1] } }
  ],
  "stuffing": [
    { "name": "belly", "segment": "spine_2",
      "ellipsoid": { "center": [0, 0, 0], "radii": [0.3, 0.25, 0.5], "rotation_deg": [0, 0, 0] } }
  ],
  "muscles": [
    { "name": "quadriceps_l",
      "origins":    [ { "bone": "pelvis_bone", "at": [0.5, -0.8, 0.3] }, { "bone": "pelvis_bone", "at": [0.5, -0.8, -0.3] } ],
      "insertions": [ { "bone": "tibia_l", "at": [0.6, 0.9, 0.2] },      { "bone": "tibia_l", "at": [0.6, 0.9, -0.2] } ],
      "slices": 8, "ring": 12, "belly_width": 0.12, "thickness_ratio": 0.6,
      "scale": [[1, 1], [1, 1], [1.1, 1], [1.2, 1.1], [1.2, 1.1], [1.1, 1], [1, 1], [1, 1]],
      "offset": null, "twist_deg": null, "volume_exponent": 1.0 }
  ],
  "skin_params": { "anchor_stiffness": 1.0, "edge_stiffness": 1.0, "compress_ratio": 0.5,
                   "prestretch": 0.0, "edge_weights": "uniform",
                   "iterations": 64, "tolerance": 1e-5, "check_every": 8 },
  "animation": { "fps": 24, "interpolation": "linear",
                 "keys": [ { "time": 0.0, "angles_deg": { "thigh_l": [10, 0, 0] },
                             "translations": { "pelvis": [0, 0, 0] } } ] }
}
"#;

#[test]
fn the_spec_example_parses() {
    let rig = sinew::rig::parse_rig(SPEC_EXAMPLE, "spec.json").unwrap();
    assert_eq!(rig.skin.obj.as_deref(), Some("horse.obj"));
    assert_eq!(rig.segments[0].rest.translation, [0.0, 1.2, 0.0]);
    assert_eq!(rig.bones[1].mesh.as_ref().unwrap().obj, "skull.obj");
    assert_eq!(rig.muscles[0].scale.as_ref().unwrap().len(), 8);
    assert_eq!(rig.muscles[0].offset, None);
    assert_eq!(rig.skin_params, sinew::model::SkinParams::default());
    let key = &rig.animation.as_ref().unwrap().keys.as_ref().unwrap()[0];
    assert_eq!(key.angles_deg["thigh_l"], [10.0, 0.0, 0.0]);
    // And it fails validation on its first unknown name, with the path.
    let e = sinew::rig::build_rig(rig, Path::new("spec.json"))
        .unwrap_err()
        .to_string();
    assert_eq!(
        e,
        "spec.json: bones[0].segment: no segment named \"thigh_l\""
    );
}

// ---- validation: every error names the file, the item and the field ----

/// Loads the example changed by `change` from a temp dir and returns the error text.
fn load_err(test: &str, change: impl FnOnce(&mut Value)) -> String {
    let mut v = example_value();
    change(&mut v);
    let path = temp_dir(test).join("rig.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    load_err_at(&path)
}

fn load_err_at(path: &Path) -> String {
    match load_rig(path) {
        Err(e @ Error::Input { .. }) => e.to_string(),
        Err(e) => panic!("expected an Input error, got {e}"),
        Ok(_) => panic!("expected an error"),
    }
}

/// One test per validation error: the error text must start with `rig.json: ` (the file) and
/// contain `expected` (the item path, the field and the reason).
macro_rules! rejects {
    ($name:ident, |$v:ident| $change:expr, $expected:expr) => {
        #[test]
        fn $name() {
            let e = load_err(stringify!($name), |$v: &mut Value| {
                $change;
            });
            assert!(
                e.contains("rig.json: "),
                "error does not name the file: {e}"
            );
            assert!(
                e.contains($expected),
                "\n  got      {e}\n  expected {}",
                $expected
            );
        }
    };
}

// File shape.
rejects!(
    wrong_format,
    |v| v["format"] = json!("sinew-rigs"),
    "rig.json: format: expected \"sinew-rig\", found \"sinew-rigs\""
);
rejects!(
    missing_format,
    |v| v.as_object_mut().unwrap().remove("format"),
    "rig.json: format: missing"
);
rejects!(
    wrong_version,
    |v| v["version"] = json!(2),
    "rig.json: version: version 2 is not supported"
);
rejects!(
    unknown_top_level_key,
    |v| v["colour"] = json!("red"),
    "rig.json: colour: unknown field `colour`"
);
rejects!(
    unknown_nested_key,
    |v| v["segments"][1]["rest"]["scale"] = json!(2),
    "rig.json: segments[1].rest.scale: unknown field `scale`"
);
rejects!(
    wrong_type,
    |v| v["muscles"][0]["slices"] = json!("eight"),
    "rig.json: muscles[0].slices: invalid type: string \"eight\", expected u32"
);
rejects!(
    negative_count,
    |v| v["muscles"][1]["ring"] = json!(-3),
    "rig.json: muscles[1].ring: invalid value: integer `-3`"
);
rejects!(
    three_origins,
    |v| v["muscles"][0]["origins"]
        .as_array_mut()
        .unwrap()
        .push(json!({"bone": "spine", "at": [0, 0, 0]})),
    "rig.json: muscles[0].origins: 3 points given; a muscle has exactly 2 origins and 2 insertions"
);
rejects!(
    missing_field,
    |v| v["bones"][0]["ellipsoid"]
        .as_object_mut()
        .unwrap()
        .remove("radii"),
    "rig.json: bones[0].ellipsoid: missing field `radii`"
);
rejects!(
    bad_edge_weights,
    |v| v["skin_params"]["edge_weights"] = json!("cotan"),
    "rig.json: skin_params.edge_weights: unknown variant `cotan`"
);
rejects!(
    skin_both_sources,
    |v| v["skin"]["gltf"] = json!("Horse.gltf"),
    "rig.json: skin: give exactly one of \"obj\" and \"gltf\""
);
rejects!(
    bone_both_shapes,
    |v| v["bones"][0]["mesh"] = json!({"obj": "foot.obj"}),
    "rig.json: bones[0]: give exactly one of \"ellipsoid\" and \"mesh\""
);
rejects!(
    bone_no_shape,
    |v| v["bones"][1].as_object_mut().unwrap().remove("ellipsoid"),
    "rig.json: bones[1]: give exactly one of \"ellipsoid\" and \"mesh\""
);

// Names.
rejects!(
    unknown_parent,
    |v| v["segments"][0]["parent"] = json!("torso"),
    "rig.json: segments[0].parent: no segment named \"torso\""
);
rejects!(
    unknown_bone_segment,
    |v| v["bones"][1]["segment"] = json!("thigh"),
    "rig.json: bones[1].segment: no segment named \"thigh\""
);
rejects!(
    unknown_stuffing_segment,
    |v| v["stuffing"][0]["segment"] = json!("chest"),
    "rig.json: stuffing[0].segment: no segment named \"chest\""
);
rejects!(
    unknown_muscle_bone,
    |v| v["muscles"][0]["origins"][1]["bone"] = json!("femur_l"),
    "rig.json: muscles[0].origins[1].bone: no bone named \"femur_l\""
);
rejects!(
    muscle_on_stuffing,
    |v| v["muscles"][1]["insertions"][0]["bone"] = json!("belly"),
    "rig.json: muscles[1].insertions[0].bone: \"belly\" is stuffing; muscles attach to bones"
);
rejects!(
    unknown_key_segment,
    |v| v["animation"]["keys"][1]["angles_deg"]["arm"] = json!([1, 2, 3]),
    "rig.json: animation.keys[1].angles_deg.arm: no segment named \"arm\""
);
rejects!(
    unknown_translation_segment,
    |v| v["animation"]["keys"][2]["translations"] = json!({"hip": [0, 0, 0]}),
    "rig.json: animation.keys[2].translations.hip: no segment named \"hip\""
);
rejects!(
    duplicate_segment,
    |v| v["segments"][3]["name"] = json!("tail"),
    "rig.json: segments[3].name: \"tail\" is already the name of segments[0]"
);
rejects!(
    duplicate_component,
    |v| v["stuffing"][0]["name"] = json!("spine"),
    "rig.json: stuffing[0].name: \"spine\" is already the name of bones[0]"
);
rejects!(
    duplicate_muscle,
    |v| v["muscles"][1]["name"] = json!("thigh"),
    "rig.json: muscles[1].name: \"thigh\" is already the name of muscles[0]"
);
rejects!(
    empty_name,
    |v| v["bones"][3]["name"] = json!(" "),
    "rig.json: bones[3].name: the name is empty"
);

// Hierarchy.
rejects!(
    cycle,
    |v| v["segments"][1]["parent"] = json!("foot"),
    "rig.json: segments[1].parent: the hierarchy has a cycle: body -> foot -> leg -> body"
);
rejects!(
    self_parent,
    |v| v["segments"][0]["parent"] = json!("tail"),
    "rig.json: segments[0].parent: the hierarchy has a cycle: tail -> tail"
);
rejects!(
    no_segments,
    |v| v["segments"] = json!([]),
    "rig.json: segments: a rig needs at least one segment"
);
rejects!(
    limits_min_above_max,
    |v| v["segments"][3]["limits_deg"]["min"] = json!([61, -10, -10]),
    "rig.json: segments[3].limits_deg: min 61 > max 60 for the X angle"
);
rejects!(
    limits_exclude_rest,
    |v| v["segments"][2]["limits_deg"]["min"] = json!([5, 0, 0]),
    "rig.json: segments[2].limits_deg: the X range [5, 30] does not contain 0"
);
rejects!(
    non_finite_translation,
    |v| v["segments"][1]["rest"]["translation"] = json!([0, 1e39, 0]),
    "rig.json: segments[1].rest.translation: component 1 is not a finite number (inf)"
);

// Sizes.
rejects!(
    zero_radius,
    |v| v["bones"][1]["ellipsoid"]["radii"] = json!([0.05, 0, 0.05]),
    "rig.json: bones[1].ellipsoid.radii: radius 1 is 0; radii must be positive"
);
rejects!(
    negative_stuffing_radius,
    |v| v["stuffing"][0]["ellipsoid"]["radii"][2] = json!(-0.4),
    "rig.json: stuffing[0].ellipsoid.radii: radius 2 is -0.4"
);
rejects!(
    infinite_radius,
    |v| v["bones"][0]["ellipsoid"]["radii"][0] = json!(1e40),
    "rig.json: bones[0].ellipsoid.radii: component 0 is not a finite number (inf)"
);
rejects!(
    zero_mesh_scale,
    |v| v["bones"][2]["mesh"]["scale"] = json!([0.1, 0, 0.2]),
    "rig.json: bones[2].mesh.scale: scale 1 is 0"
);
rejects!(
    zero_belly_width,
    |v| v["muscles"][0]["belly_width"] = json!(0),
    "rig.json: muscles[0].belly_width: 0; the belly width must be positive"
);
rejects!(
    negative_belly_width,
    |v| v["muscles"][1]["belly_width"] = json!(-0.1),
    "rig.json: muscles[1].belly_width: -0.1"
);
rejects!(
    zero_thickness_ratio,
    |v| v["muscles"][0]["thickness_ratio"] = json!(0),
    "rig.json: muscles[0].thickness_ratio: 0; it must be in (0, 1]"
);
rejects!(
    thickness_ratio_above_one,
    |v| v["muscles"][1]["thickness_ratio"] = json!(1.5),
    "rig.json: muscles[1].thickness_ratio: 1.5; it must be in (0, 1]"
);
rejects!(
    one_slice,
    |v| v["muscles"][0]["slices"] = json!(1),
    "rig.json: muscles[0].slices: 1; a muscle needs 2 to 1024 slices"
);
rejects!(
    huge_slices,
    |v| v["muscles"][1]["slices"] = json!(100000),
    "rig.json: muscles[1].slices: 100000; a muscle needs 2 to 1024 slices"
);
rejects!(
    ring_of_two,
    |v| v["muscles"][1]["ring"] = json!(2),
    "rig.json: muscles[1].ring: 2; a ring needs 3 to 1024 vertices"
);
rejects!(
    negative_volume_exponent,
    |v| v["muscles"][0]["volume_exponent"] = json!(-1),
    "rig.json: muscles[0].volume_exponent: -1"
);

// Per-slice arrays.
rejects!(
    scale_length,
    |v| v["muscles"][0]["scale"].as_array_mut().unwrap().pop(),
    "rig.json: muscles[0].scale: 7 entries for 8 slices"
);
rejects!(
    offset_length,
    |v| v["muscles"][1]["offset"].as_array_mut().unwrap().pop(),
    "rig.json: muscles[1].offset: 3 entries for 4 slices"
);
rejects!(
    twist_length,
    |v| v["muscles"][1]["twist_deg"] = json!([0, 1, 2, 3, 4]),
    "rig.json: muscles[1].twist_deg: 5 entries for 4 slices"
);
rejects!(
    slices_change_without_arrays,
    |v| v["muscles"][1]["slices"] = json!(5),
    "rig.json: muscles[1].offset: 4 entries for 5 slices"
);
rejects!(
    non_positive_slice_scale,
    |v| v["muscles"][0]["scale"][2] = json!([1, 0]),
    "rig.json: muscles[0].scale[2]: [1.0, 0.0]; scales must be positive"
);

// Muscle geometry.
rejects!(
    muscle_ends_on_one_bone,
    |v| v["muscles"][0]["insertions"][1]["bone"] = json!("spine"),
    "rig.json: muscles[0].insertions[1].bone: \"spine\" also holds an origin"
);
// The origins' midpoint is (0, 0.944, 0.3) in the world; on the femur (center (0, 0.5, 0.3),
// radii (0.05, 0.25, 0.05)) at = (±0.5, 1.776, 0) has the same midpoint.
rejects!(
    zero_rest_length,
    |v| {
        v["muscles"][0]["insertions"][0]["at"] = json!([0.5, 1.776, 0]);
        v["muscles"][0]["insertions"][1]["at"] = json!([-0.5, 1.776, 0]);
    },
    "rig.json: muscles[0]: rest length"
);
rejects!(
    non_finite_attachment,
    |v| v["muscles"][1]["origins"][0]["at"][2] = json!(-1e40),
    "rig.json: muscles[1].origins[0].at: component 2 is not a finite number (-inf)"
);

// Skin parameters.
rejects!(
    zero_anchor_stiffness,
    |v| v["skin_params"]["anchor_stiffness"] = json!(0),
    "rig.json: skin_params.anchor_stiffness: 0; it must be positive"
);
rejects!(
    negative_edge_stiffness,
    |v| v["skin_params"]["edge_stiffness"] = json!(-1),
    "rig.json: skin_params.edge_stiffness: -1"
);
rejects!(
    compress_ratio_above_one,
    |v| v["skin_params"]["compress_ratio"] = json!(1.5),
    "rig.json: skin_params.compress_ratio: 1.5; it must be in [0, 1]"
);
rejects!(
    negative_compress_ratio,
    |v| v["skin_params"]["compress_ratio"] = json!(-0.1),
    "rig.json: skin_params.compress_ratio: -0.1"
);
rejects!(
    prestretch_one,
    |v| v["skin_params"]["prestretch"] = json!(1.0),
    "rig.json: skin_params.prestretch: 1; it must be in [0, 1)"
);
rejects!(
    negative_prestretch,
    |v| v["skin_params"]["prestretch"] = json!(-0.01),
    "rig.json: skin_params.prestretch: -0.01"
);
rejects!(
    zero_iterations,
    |v| v["skin_params"]["iterations"] = json!(0),
    "rig.json: skin_params.iterations: 0; relaxation needs at least 1 iteration"
);
rejects!(
    zero_check_every,
    |v| v["skin_params"]["check_every"] = json!(0),
    "rig.json: skin_params.check_every: 0"
);
rejects!(
    negative_tolerance,
    |v| v["skin_params"]["tolerance"] = json!(-1e-5),
    "rig.json: skin_params.tolerance: -0.00001"
);
rejects!(
    negative_seam_band,
    |v| v["skin_params"]["seam_band"] = json!(-0.1),
    "rig.json: skin_params.seam_band: -0.1; it must be 0 (off) or a positive length in skin units"
);
rejects!(
    negative_blend_band,
    |v| v["skin_params"]["blend_band"] = json!(-0.2),
    "rig.json: skin_params.blend_band: -0.2; it must be 0 (off) or a positive length in skin units"
);
rejects!(
    huge_blend_band,
    |v| v["skin_params"]["blend_band"] = json!(1e39),
    "rig.json: skin_params.blend_band: "
);

// Animation.
rejects!(
    zero_fps,
    |v| v["animation"]["fps"] = json!(0),
    "rig.json: animation.fps: 0; frames per second must be positive"
);
rejects!(
    keys_out_of_order,
    |v| v["animation"]["keys"][2]["time"] = json!(0.25),
    "rig.json: animation.keys[2].time: 0.25 is not after the previous key's 0.5"
);
rejects!(
    negative_key_time,
    |v| v["animation"]["keys"][0]["time"] = json!(-1),
    "rig.json: animation.keys[0].time: -1"
);
rejects!(
    keys_and_gltf,
    |v| v["animation"]["gltf"] = json!("Horse.gltf"),
    "rig.json: animation: give either \"keys\" or \"gltf\""
);
rejects!(
    clip_without_gltf,
    |v| v["animation"]["clip"] = json!("Gallop"),
    "rig.json: animation.clip: a clip is read from a glTF file"
);
rejects!(
    non_finite_key_angle,
    |v| v["animation"]["keys"][1]["angles_deg"]["leg"] = json!([1e39, 0, 0]),
    "rig.json: animation.keys[1].angles_deg.leg: component 0 is not a finite number (inf)"
);

// Referenced files.
rejects!(
    missing_skin_file,
    |v| v["skin"]["obj"] = json!("nowhere.obj"),
    "rig.json: skin.obj: "
);
rejects!(
    missing_mesh_bone_file,
    |v| v["bones"][2]["mesh"]["obj"] = json!("nowhere.obj"),
    "nowhere.obj: cannot read it (No such file"
);
rejects!(
    empty_mesh_path,
    |v| v["bones"][2]["mesh"]["obj"] = json!(""),
    "rig.json: bones[2].mesh.obj: the file name is empty"
);
// glTF skins and clips load (tests/fit.rs); a missing file is bad input at the item naming it.
rejects!(
    missing_gltf_skin_file,
    |v| v["skin"] = json!({"gltf": "Horse.gltf"}),
    "rig.json: skin.gltf: "
);
// The bones-by-weights extension needs a glTF's skin weights and a fraction.
rejects!(
    bones_by_weights_without_gltf,
    |v| v["skin"]["bones_by_weights"] = json!(0.1),
    "rig.json: skin.bones_by_weights: needs a \"gltf\" skin: the weights are its skinning weights"
);
rejects!(
    bones_by_weights_out_of_range,
    |v| v["skin"] = json!({"gltf": "Horse.gltf", "bones_by_weights": 1.0}),
    "rig.json: skin.bones_by_weights: 1 is not in [0, 1): a fraction of each vertex's skin weight"
);
rejects!(
    bones_by_weights_negative,
    |v| v["skin"] = json!({"gltf": "Horse.gltf", "bones_by_weights": -0.5}),
    "rig.json: skin.bones_by_weights: -0.5 is not in [0, 1)"
);
rejects!(
    missing_gltf_animation_file,
    |v| v["animation"] = json!({"gltf": "Horse.gltf", "clip": "Gallop"}),
    "rig.json: animation.gltf: "
);

#[test]
fn broken_mesh_bone_obj_names_item_file_and_line() {
    let dir = temp_dir("badmesh");
    std::fs::write(
        dir.join("bad.obj"),
        "v 0 0 0\nv 1 0 0\nv 0 nan 1\nf 1 2 3\n",
    )
    .unwrap();
    let mut v = example_value();
    v["bones"][2]["mesh"]["obj"] = json!("bad.obj");
    let path = dir.join("rig.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let e = load_err_at(&path);
    let expected = format!(
        "rig.json: bones[2].mesh.obj: {}:3: v: number 2 is nan",
        dir.join("bad.obj").display()
    );
    assert!(
        e.contains(&expected),
        "\n  got      {e}\n  expected {expected}"
    );
}

#[test]
fn bad_json_gives_line_and_column() {
    let dir = temp_dir("syntax");
    let path = dir.join("rig.json");
    std::fs::write(
        &path,
        "{\n  \"format\": \"sinew-rig\",\n  \"version\": 1,,\n}\n",
    )
    .unwrap();
    let e = load_err_at(&path);
    assert!(e.contains("rig.json:3:16: key must be a string"), "{e}");
    // A type error deep in the file gives the path and the position.
    let mut text = serde_json::to_string_pretty(&example_value()).unwrap();
    text = text.replacen("\"belly_width\": 0.1", "\"belly_width\": \"wide\"", 1);
    std::fs::write(&path, &text).unwrap();
    let line = text.lines().position(|l| l.contains("\"wide\"")).unwrap() + 1;
    let e = load_err_at(&path);
    assert!(
        e.contains("rig.json: muscles[0].belly_width: invalid type: string \"wide\""),
        "{e}"
    );
    assert!(e.contains(&format!("(line {line}, column")), "{e}");
    // Text after the rig's object.
    std::fs::write(
        &path,
        serde_json::to_string(&example_value()).unwrap() + "\n{}",
    )
    .unwrap();
    let e = load_err_at(&path);
    assert!(e.contains("rig.json:2:1: trailing characters"), "{e}");
}

#[test]
fn duplicate_segment_in_a_key_is_refused() {
    let dir = temp_dir("dupkey");
    let path = dir.join("rig.json");
    let text = serde_json::to_string_pretty(&example_value()).unwrap();
    // serde_json's Value cannot hold a repeated key, so edit the text.
    let text = text.replacen("\"leg\": [\n", "\"leg\": [1, 1, 1], \"leg\": [\n", 1);
    std::fs::write(&path, &text).unwrap();
    let e = load_err_at(&path);
    assert!(e.contains("rig.json: animation.keys[1].angles_deg"), "{e}");
    assert!(e.contains("segment \"leg\" is given twice"), "{e}");
}

#[test]
fn not_a_rig_file_says_so() {
    let dir = temp_dir("notrig");
    let path = dir.join("rig.json");
    std::fs::write(
        &path,
        "{ \"asset\": { \"version\": \"2.0\" }, \"meshes\": [] }",
    )
    .unwrap();
    let e = load_err_at(&path);
    assert!(e.contains("rig.json: format: missing"), "{e}");
}

#[test]
fn missing_rig_file_is_a_read_error() {
    let p = std::env::temp_dir().join("sinew-rig-definitely-missing.json");
    match load_rig(&p) {
        Err(e @ Error::Read { .. }) => {
            assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn minimal_rig_uses_the_defaults() {
    let dir = temp_dir("minimal");
    std::fs::copy(data_dir().join("skin.obj"), dir.join("skin.obj")).unwrap();
    let text = r#"{
        "format": "sinew-rig", "version": 1,
        "skin": { "obj": "skin.obj" },
        "segments": [ { "name": "root" }, { "name": "arm", "parent": "root" } ],
        "bones": [
            { "name": "a", "segment": "root", "ellipsoid": { "radii": [0.1, 0.1, 0.5] } },
            { "name": "b", "segment": "arm", "ellipsoid": { "center": [0, 0, 1], "radii": [0.1, 0.1, 0.3] } }
        ],
        "muscles": [ { "name": "m",
            "origins": [ { "bone": "a", "at": [1, 0, 0.5] }, { "bone": "a", "at": [-1, 0, 0.5] } ],
            "insertions": [ { "bone": "b", "at": [1, 0, -0.5] }, { "bone": "b", "at": [-1, 0, -0.5] } ],
            "belly_width": 0.2 } ]
    }"#;
    let path = dir.join("rig.json");
    std::fs::write(&path, text).unwrap();
    let rig = load_rig(&path).unwrap();
    assert_eq!(rig.params, sinew::model::SkinParams::default());
    let m = &rig.body.muscles[0];
    assert_eq!(
        (m.slices, m.ring, m.thickness_ratio, m.volume_exponent),
        (8, 12, 0.6, 1.0)
    );
    assert!(m.scale.is_empty() && m.offset.is_empty() && m.twist.is_empty());
    assert_eq!(rig.animation, sinew::animation::Animation::default());
    assert_eq!(rig.animation.frame_count(), 1);
    assert!(rig
        .body
        .skeleton
        .segments
        .iter()
        .all(|s| s.limits_max == Vec3::INFINITY && s.rest_rotation == Quat::IDENTITY));
    // Saved, the defaults are written out and read back the same.
    save_rig(&path, &rig.source).unwrap();
    let again = load_rig(&path).unwrap();
    assert_eq!(again.source, rig.source);
    assert_eq!(again.body, rig.body);
}
