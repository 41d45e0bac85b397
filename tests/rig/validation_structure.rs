//! Validation of the file's structure: its shape and JSON syntax, names and the references
//! between items, the segment hierarchy, and the files it refers to; each error names the
//! file, the item and the field.

use serde_json::{json, Value};
use sinew::rig::load_rig;
use sinew::Error;

use crate::support::{example_value, load_err, load_err_at, rejects, temp_dir};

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
