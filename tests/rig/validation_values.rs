//! Validation of the values: sizes, per-slice arrays, muscle geometry, skin parameters and
//! the animation; each error names the file, the item and the field.

use serde_json::{json, Value};

use crate::support::{load_err, rejects};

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
