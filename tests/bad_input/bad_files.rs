//! Bad files per format (OBJ skins, rig JSON, glTF skins) through the `sinew` binary: exit 2
//! and a message naming the rig item, the file and where in it (line, item, field) it is wrong.

use serde_json::{json, Value};
use sinew::io::obj::load_obj;
use sinew::Error;

use crate::support::{assert_fails, data_dir, example_rig, horse_gltf, p, sinew, stderr, temp_dir};

// ---- OBJ ----

/// A path that exists but cannot be read as a file: an I/O error naming it from the loader, and
/// through a rig bad input (exit 2) naming the rig item and the file.
#[test]
fn obj_unreadable_file_names_it() {
    let dir = temp_dir("unreadable");
    let not_a_file = dir.join("skin.obj");
    std::fs::create_dir_all(&not_a_file).unwrap();
    match load_obj(&not_a_file) {
        Err(e @ Error::Read { .. }) => {
            assert!(e.to_string().starts_with(p(&not_a_file)), "{e}");
            assert_eq!(e.exit_code(), 2);
        }
        other => panic!("{other:?}"),
    }
    let rig = example_rig("unreadable-rig", |v| v["skin"]["obj"] = json!("skin_dir"));
    std::fs::create_dir_all(rig.with_file_name("skin_dir")).unwrap();
    let o = sinew(&["anchor", p(&rig)], &[]);
    assert_fails(
        &o,
        2,
        &format!(
            "{}: skin.obj: {}",
            rig.display(),
            rig.with_file_name("skin_dir").display()
        ),
    );
    // The same for a file that is not there at all.
    let rig = example_rig("missing-rig", |v| v["skin"]["obj"] = json!("nowhere.obj"));
    let o = sinew(&["anchor", p(&rig)], &[]);
    assert_fails(
        &o,
        2,
        &format!(
            "{}: skin.obj: {}",
            rig.display(),
            rig.with_file_name("nowhere.obj").display()
        ),
    );
    assert!(stderr(&o).contains("No such file"), "{}", stderr(&o));
}

/// Broken skin files through `sinew deform`: exit 2, and the message names the rig item, the
/// OBJ file, its line and what is wrong; nothing is written.
#[test]
fn obj_faults_through_the_command_line_name_rig_file_and_line() {
    let good = std::fs::read_to_string(data_dir().join("skin.obj")).unwrap();
    let lines: Vec<&str> = good.lines().collect();
    let first_v = lines.iter().position(|l| l.starts_with("v ")).unwrap();
    let first_f = lines.iter().position(|l| l.starts_with("f ")).unwrap();
    let with_line = |k: usize, text: &str| {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        l[k] = text.to_string();
        l.join("\n")
    };
    let no_faces: String = lines
        .iter()
        .filter(|l| !l.starts_with("f "))
        .map(|l| format!("{l}\n"))
        .collect();
    let cases: Vec<(&str, String, String)> = vec![
        (
            "malformed",
            with_line(first_v, "v 0.1 zero 0.3"),
            format!(":{}: v: \"zero\" (number 2) is not a number", first_v + 1),
        ),
        (
            "nan",
            with_line(first_v, "v 0.1 NaN 0.3"),
            format!(
                ":{}: v: number 2 is NaN; coordinates must be finite",
                first_v + 1
            ),
        ),
        (
            "inf",
            with_line(first_v, "v 0.1 0.2 -inf"),
            format!(":{}: v: number 3 is -inf", first_v + 1),
        ),
        (
            "missing-vertex",
            with_line(first_f, "f 1 2 99999"),
            format!(":{}: face corner 3 refers to vertex 99999", first_f + 1),
        ),
        (
            "short-face",
            with_line(first_f, "f 1 2"),
            format!(":{}: a face needs at least 3 corners", first_f + 1),
        ),
        ("no-faces", no_faces, ": no faces (f lines)".to_string()),
    ];
    for (name, text, expected) in cases {
        let rig = example_rig(&format!("obj-{name}"), |_| {});
        std::fs::write(rig.with_file_name("skin.obj"), text).unwrap();
        let out = rig.with_file_name("out");
        let o = sinew(
            &["deform", p(&rig), "--out", p(&out), "--backend", "cpu"],
            &[],
        );
        let skin = rig.with_file_name("skin.obj");
        assert_fails(
            &o,
            2,
            &format!("{}: skin.obj: {}{expected}", rig.display(), skin.display()),
        );
        assert!(!out.exists(), "{name}: outputs were written");
    }
}

// ---- rig files ----

/// Rig faults through `sinew anchor`: exit 2 and a message naming the file and the item/field
/// (or the line and column for bad JSON).
#[test]
fn rig_faults_through_the_command_line() {
    type Change = fn(&mut Value);
    let cases: Vec<(&str, Change, &str)> = vec![
        ("unknown-key", |v| v["muscles"][0]["belly"] = json!(1), "rig.json: muscles[0].belly: unknown field `belly`"),
        ("missing-field", |v| { v["muscles"][1].as_object_mut().unwrap().remove("belly_width"); }, "rig.json: muscles[1]: missing field `belly_width`"),
        ("wrong-type", |v| v["segments"] = json!({"name": "root"}), "rig.json: segments: invalid type: map, expected a sequence"),
        ("unknown-segment", |v| v["bones"][0]["segment"] = json!("neck"), "rig.json: bones[0].segment: no segment named \"neck\""),
        ("unknown-bone", |v| v["muscles"][0]["insertions"][0]["bone"] = json!("tibia"), "rig.json: muscles[0].insertions[0].bone: no bone named \"tibia\""),
        ("cycle", |v| v["segments"][1]["parent"] = json!("leg"), "the hierarchy has a cycle"),
        ("min-above-max", |v| v["segments"][0]["limits_deg"]["max"] = json!([-50, 45, 10]), "rig.json: segments[0].limits_deg: min -45 > max -50 for the X angle"),
        ("negative-radius", |v| v["bones"][0]["ellipsoid"]["radii"][1] = json!(-0.08), "rig.json: bones[0].ellipsoid.radii: radius 1 is -0.08; radii must be positive"),
        ("zero-width", |v| v["muscles"][1]["belly_width"] = json!(0), "rig.json: muscles[1].belly_width: 0; the belly width must be positive"),
        ("thickness", |v| v["muscles"][0]["thickness_ratio"] = json!(-0.5), "rig.json: muscles[0].thickness_ratio: -0.5; it must be in (0, 1]"),
        ("one-slice", |v| v["muscles"][1]["slices"] = json!(1), "rig.json: muscles[1].slices: 1; a muscle needs 2 to 1024 slices"),
        ("same-bone", |v| v["muscles"][1]["insertions"][0]["bone"] = json!("spine"), "rig.json: muscles[1].insertions[0].bone: \"spine\" also holds an origin"),
        ("zero-length", |v| {
            // The insertions' midpoint on the origins' (0, 0.944, 0.3): at = (±0.5, 1.776, 0)
            // on the femur (center (0, 0.5, 0.3), radii (0.05, 0.25, 0.05)), as in tests/rig/.
            v["muscles"][0]["insertions"][0]["at"] = json!([0.5, 1.776, 0]);
            v["muscles"][0]["insertions"][1]["at"] = json!([-0.5, 1.776, 0]);
        }, "rig.json: muscles[0]: rest length"),
        ("huge", |v| v["segments"][1]["rest"]["translation"] = json!([0, 3e30, 0]), "rig.json: segments[1].rest.translation: component 1 is 3e30, beyond ±1e15"),
        ("tiny-radius", |v| v["stuffing"][0]["ellipsoid"]["radii"][0] = json!(1e-20), "rig.json: stuffing[0].ellipsoid.radii: radius 0 is 1e-20; radii must be at least 1e-15"),
    ];
    for (name, change, expected) in cases {
        let rig = example_rig(&format!("rig-{name}"), change);
        let o = sinew(&["anchor", p(&rig)], &[]);
        assert_fails(&o, 2, expected);
        assert!(
            stderr(&o).contains(p(&rig)),
            "{name}: the path is not named: {}",
            stderr(&o)
        );
    }
    // Bad JSON: the line and the column.
    let rig = example_rig("rig-syntax", |_| {});
    let text = std::fs::read_to_string(&rig).unwrap();
    let line = text.lines().position(|l| l.contains("\"bones\"")).unwrap();
    let broken: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(k, l)| {
            if k == line {
                l.replacen("\"bones\"", "bones", 1)
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&rig, broken.join("\n")).unwrap();
    let col = broken[line].find("bones").unwrap() + 1;
    let o = sinew(&["anchor", p(&rig)], &[]);
    assert_fails(
        &o,
        2,
        &format!("{}:{}:{col}: key must be a string", rig.display(), line + 1),
    );
}

// ---- glTF ----

/// The horse's glTF, changed by `change`, as the skin of the example rig; the `sinew anchor`
/// error must name the rig item, the glTF file and what is wrong.
fn gltf_skin_error(test: &str, change: impl FnOnce(&mut Value), expected: &[&str]) {
    let rig = example_rig(test, |v| v["skin"] = json!({ "gltf": "skin.gltf" }));
    let mut g: Value = serde_json::from_slice(&std::fs::read(horse_gltf()).unwrap()).unwrap();
    change(&mut g);
    let gltf = rig.with_file_name("skin.gltf");
    std::fs::write(&gltf, serde_json::to_vec(&g).unwrap()).unwrap();
    let o = sinew(&["anchor", p(&rig)], &[]);
    assert_fails(&o, 2, &format!("{}: skin.gltf: ", rig.display()));
    let err = stderr(&o);
    assert!(err.contains(p(&gltf)), "the glTF file is not named: {err}");
    for needle in expected {
        assert!(err.contains(needle), "stderr lacks {needle:?}:\n{err}");
    }
}

#[test]
fn gltf_missing_buffer() {
    sinew::require_assets!();
    gltf_skin_error(
        "gltf-buffer",
        |g| g["buffers"][0]["uri"] = json!("Horse.bin"),
        &["buffers[0]", "Horse.bin"],
    );
}

#[test]
fn gltf_without_a_skin() {
    sinew::require_assets!();
    gltf_skin_error(
        "gltf-noskin",
        |g| {
            for n in g["nodes"].as_array_mut().unwrap() {
                n.as_object_mut().unwrap().remove("skin");
            }
        },
        &["no skin"],
    );
}

#[test]
fn gltf_unsupported_feature_is_named() {
    sinew::require_assets!();
    gltf_skin_error(
        "gltf-draco",
        |g| {
            g["extensionsUsed"] = json!(["KHR_draco_mesh_compression"]);
            g["extensionsRequired"] = json!(["KHR_draco_mesh_compression"]);
        },
        &["extensionsRequired[0]", "KHR_draco_mesh_compression"],
    );
}
