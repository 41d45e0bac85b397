//! Parsing and saving: the SPEC §6 example parses against the schema, load -> save -> load
//! gives an equal rig, f32 values survive exactly, and a minimal rig takes the defaults and
//! writes them out.

use std::path::Path;

use glam::{Quat, Vec3};
use sinew::rig::{load_rig, save_rig};

use crate::support::{data_dir, example_path, example_value, temp_dir};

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
