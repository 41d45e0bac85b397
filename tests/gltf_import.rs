//! glTF import of the rigged Quaternius horse, checked against the files derived from it
//! independently (`../shared/data/horse/`: `horse.obj`, `horse_skeleton.json`, and the LBS
//! frames in `poses/`), plus the errors a broken file must give.
//!
//! Bounds. The OBJs print coordinates with 6 decimals, so a coordinate read back is within
//! 5e-7 of the value written. The mesh as stored is compared at that bound (plus f32 spacing).
//! A skinned frame is compared at 1e-5 absolute, about 1.3e-6 of the horse's extent (7.6): the
//! 5e-7 of printing, plus the f32 rounding of the writer's transform chains (up to 11 nodes deep,
//! coordinates up to ~5, each product rounding at ~3e-7 relative); our side runs in f64.

mod common;

use std::path::{Path, PathBuf};
use std::time::Instant;

use glam::{Affine3A, Vec3};
use sinew::import::{self, lbs, GltfAsset};
use sinew::Error;

fn horse_dir() -> PathBuf {
    sinew::assets::path("horse")
}

fn horse() -> GltfAsset {
    import::load_gltf(&horse_dir().join("Horse.gltf")).expect("Horse.gltf loads")
}

/// Vertices (f64, as printed) and 0-based faces of an OBJ.
fn read_obj(path: &Path) -> (Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut v = Vec::new();
    let mut f = Vec::new();
    for line in text.lines() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.map(|s| s.parse().unwrap()).collect();
                v.push([c[0], c[1], c[2]]);
            }
            Some("f") => {
                let c: Vec<u32> = it
                    .map(|s| s.split('/').next().unwrap().parse::<u32>().unwrap() - 1)
                    .collect();
                assert_eq!(c.len(), 3, "{line}");
                f.push([c[0], c[1], c[2]]);
            }
            _ => {}
        }
    }
    (v, f)
}

fn max_diff(a: &[Vec3], b: &[[f64; 3]]) -> (f64, usize) {
    assert_eq!(a.len(), b.len());
    let mut worst = (0.0f64, 0usize);
    for (i, (p, q)) in a.iter().zip(b).enumerate() {
        let d = (0..3)
            .map(|k| (p[k] as f64 - q[k]).abs())
            .fold(0.0, f64::max);
        if d > worst.0 {
            worst = (d, i);
        }
    }
    worst
}

fn extent(p: &[[f64; 3]]) -> f64 {
    let mut lo = [f64::MAX; 3];
    let mut hi = [f64::MIN; 3];
    for q in p {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt()
}

/// Printing with 6 decimals, plus the f32 spacing of coordinates below 8.
const PRINT_BOUND: f64 = 5e-7 + 4.8e-7;
/// Skinned frames: see the module docs.
const LBS_BOUND: f64 = 1e-5;

/// The horse renumbered like `horse.obj`, and `horse.obj`'s vertices and faces.
fn horse_in_obj_order() -> (GltfAsset, Vec<[f64; 3]>, Vec<[u32; 3]>) {
    let a = horse();
    let (obj_v, obj_f) = read_obj(&horse_dir().join("horse.obj"));
    let reference: Vec<Vec3> = obj_v
        .iter()
        .map(|p| Vec3::new(p[0] as f32, p[1] as f32, p[2] as f32))
        .collect();
    let order = a
        .order_matching(&reference, PRINT_BOUND as f32)
        .expect("horse.obj is the same welded mesh");
    (a.reordered(&order).unwrap(), obj_v, obj_f)
}

/// `x` as `%.6f` prints it, as an integer count of 1e-6 (exact, so it sorts like the text).
fn micro(x: f32) -> i64 {
    (x as f64 * 1e6).round() as i64
}

#[test]
fn horse_mesh_is_horse_obj() {
    sinew::require_assets!();
    let t0 = Instant::now();
    let a = horse();
    let load_s = t0.elapsed().as_secs_f64();
    println!(
        "Horse.gltf loaded in {:.3} s; warnings: {:?}",
        load_s, a.warnings
    );
    assert_eq!(a.positions.len(), 1093);
    assert_eq!(a.triangles.len(), 2182);

    // The loader welds in first-occurrence order (like Skin::new). horse.obj lists the same
    // welded vertices sorted by their printed (6-decimal) coordinates; matching by position
    // finds that order, and it is exactly the sort of the rounded positions.
    let (obj_order, obj_v, obj_f) = horse_in_obj_order();
    let mut by_print: Vec<u32> = (0..a.positions.len() as u32).collect();
    by_print.sort_by_key(|&i| a.positions[i as usize].to_array().map(micro));
    let matched: Vec<Vec3> = obj_order.positions.clone();
    let sorted: Vec<Vec3> = by_print.iter().map(|&i| a.positions[i as usize]).collect();
    assert_eq!(
        matched, sorted,
        "horse.obj's order is the rounded lexicographic one"
    );

    // Matching refuses what is not the same mesh.
    let mut moved: Vec<Vec3> = obj_order.positions.clone();
    moved[7].x += 1e-4;
    assert!(a.order_matching(&moved, PRINT_BOUND as f32).is_err());
    assert!(a.order_matching(&moved[1..], PRINT_BOUND as f32).is_err());
    assert!(a.reordered(&[0, 0, 1]).is_err());

    let (d, at) = max_diff(&obj_order.positions, &obj_v);
    println!("welded positions vs horse.obj: max |diff| {d:.3e} at vertex {at}");
    assert!(d <= PRINT_BOUND, "vertex {at} differs by {d}");
    // The faces then agree index for index: same triangles, same order, same winding.
    assert_eq!(obj_order.triangles, obj_f, "faces in horse.obj's numbering");

    // The merged primitives: 8 of them, 4,400 vertices welded into 1,093.
    assert_eq!(a.primitives.len(), 8);
    assert_eq!(a.source_to_vertex.len(), 4400);
    assert_eq!(
        a.source_to_vertex.len(),
        a.primitives.iter().map(|p| p.vertex_count).sum::<usize>()
    );
    for (t, st) in a.triangles.iter().zip(&a.source_triangles) {
        assert_eq!(*t, st.map(|i| a.source_to_vertex[i as usize]));
    }
    for (src, &w) in obj_order.source_to_vertex.iter().enumerate() {
        assert_eq!(
            obj_order.positions[w as usize],
            a.positions[a.source_to_vertex[src] as usize]
        );
    }
    println!("weld disagreements: {}", a.weld_disagreements);

    // Weights: four per vertex, summing to 1 (the file's own normalization, to f32).
    assert_eq!(a.influences.per_vertex, 4);
    for v in 0..a.positions.len() {
        let s: f32 = a.influences.of(v).map(|(_, w)| w).sum();
        assert!((s - 1.0).abs() < 1e-6, "vertex {v}: weights sum to {s}");
    }
    assert!(a.texcoords.is_none(), "the horse has no TEXCOORD_0");

    // The spring network built from it welds nothing further and keeps the order.
    let skin = obj_order.skin();
    assert_eq!(skin.positions, obj_order.positions);
    assert_eq!(skin.warnings.welded_vertices, 0);
    assert_eq!(skin.triangles.len(), 2182);
    assert_eq!(skin.warnings.boundary_edges, 0, "watertight");

    assert!(load_s < 5.0, "loading took {load_s} s");
}

#[test]
fn hierarchy_matches_horse_skeleton_json() {
    sinew::require_assets!();
    let a = horse();
    let text = std::fs::read_to_string(horse_dir().join("horse_skeleton.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let joints = json["joints"].as_array().unwrap();
    assert_eq!(a.skin_joints.len(), 50);
    assert_eq!(joints.len(), 50);
    // One extra node: the armature, the common ancestor of Body and the IK controllers.
    assert_eq!(a.joints.len(), 51);
    assert_eq!(a.joints[0].name, "AnimalArmature");
    assert_eq!(a.joints[0].skin_joint, None);
    for (i, j) in a.joints.iter().enumerate() {
        if let Some(p) = j.parent {
            assert!(p < i, "parents first");
        }
    }

    let rest_globals = a.global_transforms(&a.rest_locals());
    let bind_globals = a.bind_globals();
    let mut worst = 0.0f64;
    for (k, want) in joints.iter().enumerate() {
        let ji = a.skin_joints[k];
        let j = &a.joints[ji];
        assert_eq!(j.skin_joint, Some(k));
        assert_eq!(j.name, want["name"].as_str().unwrap(), "skin joint {k}");
        // The JSON's parent is a skin joint index, or null where the parent is no joint.
        let parent_joint = j.parent.and_then(|p| a.joints[p].skin_joint);
        assert_eq!(
            parent_joint,
            want["parent"].as_u64().map(|p| p as usize),
            "parent of {}",
            j.name
        );
        let point = |key: &str| {
            let c: Vec<f64> = want[key]
                .as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect();
            glam::DVec3::new(c[0], c[1], c[2])
        };
        // Heads: the node rest globals and the inverse bind matrices' (bind) globals.
        let rest_head = rest_globals[ji].translation.as_dvec3();
        let bind_head = bind_globals[ji].translation;
        worst = worst
            .max((rest_head - point("rest_head")).abs().max_element())
            .max((bind_head - point("bind_head")).abs().max_element());
    }
    // The heads are printed with 5 decimals.
    println!("joint heads vs horse_skeleton.json: max |diff| {worst:.2e}");
    assert!(worst <= 5e-6 + 1e-6, "{worst}");

    // The hoof joints hang off root-level IK controllers, not off the legs.
    let by_name = |n: &str| a.joints.iter().position(|j| j.name == n).unwrap();
    let ff = by_name("FF.L");
    assert_eq!(a.joints[ff].parent, Some(by_name("IKFrontLeg.L")));
    assert_eq!(a.joints[by_name("IKFrontLeg.L")].parent, Some(0));
    assert_eq!(a.joints[by_name("Body")].parent, Some(0));

    let names: Vec<&str> = json["animations"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s.as_str().unwrap())
        .collect();
    assert_eq!(a.clip_names(), names);
    assert!((a.clip_duration("Gallop").unwrap() - 0.6).abs() < 1e-6);
    assert!((a.clip_duration("Walk").unwrap() - 1.166_666_7).abs() < 1e-6);
    let err = a.clip_duration("Trot").unwrap_err().to_string();
    assert!(err.contains("Trot") && err.contains("Gallop"), "{err}");
}

fn max_abs_affine(m: &glam::DAffine3) -> f64 {
    let e = (m.matrix3 - glam::DMat3::IDENTITY).to_cols_array();
    e.iter()
        .chain(m.translation.to_array().iter())
        .fold(0.0f64, |x, y| x.max(y.abs()))
}

/// Per hierarchy node, how far a rigid (translation + rotation) rebuild of its bind transform
/// may be from the file's inverse bind matrices: f32 locals chained up to 11 deep (2e-6), plus
/// twice the largest departure from rigidity, max |MᵀM - I|, of the inverse bind matrices on
/// its chain. That departure is ~5e-7 (f32) for most joints, but 1.8e-5 along the tail, whose
/// matrices carry Tail1's non-uniform scale (z 1.000011) as a shear no rigid local can hold.
fn rigid_bounds(a: &GltfAsset) -> Vec<f64> {
    let mut out: Vec<f64> = Vec::with_capacity(a.joints.len());
    for j in &a.joints {
        let own = j
            .skin_joint
            .map(|k| {
                let m = a.inverse_bind[k].matrix3.as_dmat3();
                (m.transpose() * m - glam::DMat3::IDENTITY)
                    .to_cols_array()
                    .iter()
                    .fold(0.0f64, |x, y| x.max(y.abs()))
            })
            .unwrap_or(0.0);
        out.push(own.max(j.parent.map_or(0.0, |p| out[p])));
    }
    out.iter().map(|d| 2e-6 + 2.0 * d).collect()
}

#[test]
fn bind_pose_reproduces_horse_obj() {
    sinew::require_assets!();
    let (a, obj_v, _) = horse_in_obj_order();
    // At the bind locals (rebuilt from the inverse bind matrices through the hierarchy) every
    // joint matrix is the identity, and skinning gives back the mesh.
    let bind = a.bind_locals();
    let bounds = rigid_bounds(&a);
    for (k, m) in lbs::joint_matrices(&a, &bind).iter().enumerate() {
        let (e, b) = (max_abs_affine(m), bounds[a.skin_joints[k]]);
        assert!(
            e <= b,
            "{}: |global * inverse_bind - I| = {e:.2e} > {b:.2e}",
            a.joints[a.skin_joints[k]].name
        );
    }
    let skinned = lbs::skin_positions(&a, &bind);
    let (d, at) = max_diff(&skinned, &obj_v);
    println!("bind pose LBS vs horse.obj: max |diff| {d:.3e} at {at}");
    assert!(d <= LBS_BOUND, "vertex {at}: {d}");

    // The nodes' rest transforms are the bind pose except at the two hind shoulders, which rest
    // slightly rotated and shifted (a finding about the file, documented on bind_locals).
    let rest = a.rest_locals();
    let mut differ = Vec::new();
    for (i, (r, b)) in rest.iter().zip(&bind).enumerate() {
        // The rotation between them, from its matrix (acos of a dot product is too noisy here).
        let m = glam::DMat3::from_quat(r.rotation.as_dquat().inverse() * b.rotation.as_dquat());
        let dr = ((m - glam::DMat3::IDENTITY)
            .to_cols_array()
            .iter()
            .fold(0.0f64, |x, y| x.max(y.abs()))) as f32;
        let dt = (r.translation - b.translation).abs().max_element();
        if dr > 1e-4 || dt > 1e-4 {
            println!(
                "{}: rest is {:.3} deg and {dt:.2e} from bind",
                a.joints[i].name,
                dr.asin().to_degrees()
            );
            differ.push(a.joints[i].name.as_str());
        }
    }
    assert_eq!(differ, ["BackShoulder.L", "BackShoulder.R"]);
    let worst_rest = lbs::joint_matrices(&a, &rest)
        .iter()
        .map(max_abs_affine)
        .fold(0.0, f64::max);
    let (d_rest, _) = max_diff(&lbs::skin_positions(&a, &rest), &obj_v);
    println!("node rest pose: joint matrices off identity by {worst_rest:.2e}, mesh moves by {d_rest:.2e}");
    assert!(d_rest > 1e-3 && d_rest < 2e-2, "{d_rest}");
}

#[test]
fn lbs_reproduces_the_gallop_and_walk_frames() {
    sinew::require_assets!();
    let (a, rest_v, _) = horse_in_obj_order();
    let ext = extent(&rest_v);
    for clip in ["Gallop", "Walk"] {
        let big_t = a.clip_duration(clip).unwrap();
        for nn in 0..8 {
            let t = nn as f32 / 8.0 * big_t;
            let (want, _) = read_obj(&horse_dir().join(format!("poses/horse_{clip}_{nn:02}.obj")));
            let got = lbs::skin_clip(&a, clip, t).unwrap();
            let (d, at) = max_diff(&got, &want);
            // The frame must actually move, or this test would pass on the bind pose.
            let (moved, _) = max_diff(&a.positions, &want);
            println!("{clip} {nn:02} (t = {t:.4}): max |diff| {d:.2e} = {:.2e} x extent; moved up to {moved:.3}", d / ext);
            assert!(
                d <= LBS_BOUND,
                "{clip} frame {nn}: vertex {at} differs by {d}"
            );
            assert!(moved > 0.05, "{clip} frame {nn} hardly moves ({moved})");
        }
    }
}

#[test]
fn fk_of_pose_at_reproduces_the_gltf_globals() {
    sinew::require_assets!();
    let a = horse();
    let skeleton = a.skeleton();
    assert_eq!(skeleton.len(), a.joints.len());
    // The skeleton's rest pose is the bind pose.
    let bind_globals = a.bind_globals();
    let bounds = rigid_bounds(&a);
    let mut worst_rest = 0.0f64;
    for (i, (w, b)) in skeleton.rest_world().iter().zip(&bind_globals).enumerate() {
        let e = max_abs_affine(&(w.as_daffine3() * b.inverse()));
        assert!(
            e <= bounds[i],
            "{}: FK rest vs inverse bind: {e:.2e} > {:.2e}",
            a.joints[i].name,
            bounds[i]
        );
        worst_rest = worst_rest.max(e);
    }
    println!("skeleton rest vs bind globals: {worst_rest:.2e}");
    let cmp = |x: &Affine3A, y: &Affine3A| -> f32 {
        let d = (x.matrix3 - y.matrix3)
            .to_cols_array()
            .iter()
            .fold(0.0f32, |m, v| m.max(v.abs()));
        d.max((x.translation - y.translation).abs().max_element())
    };
    let mut worst = 0.0f32;
    let mut worst_scale = 0.0f32;
    for clip in ["Gallop", "Walk", "Attack_Kick", "Death"] {
        let big_t = a.clip_duration(clip).unwrap();
        for k in 0..6 {
            let t = k as f32 / 5.0 * big_t;
            let locals = a.sample_clip(clip, t).unwrap();
            let pose = a.pose_at(clip, t).unwrap();
            let (fk, clamps) = skeleton.forward_kinematics(&pose);
            assert!(clamps.is_empty(), "±180° limits never clamp: {clamps:?}");
            // sinew's segments are rigid: compare with the glTF globals with their world scale
            // baked out (each joint where the scaled hierarchy puts it, turned as it turns it),
            // then show separately what the file's near-1 scales (|s - 1| <= 1.1e-5) change.
            let with_scale = a.global_transforms(&locals);
            let globals: Vec<_> = with_scale
                .iter()
                .map(|g| {
                    let (_, r, t) = g.to_scale_rotation_translation();
                    glam::Affine3A::from_rotation_translation(r.normalize(), t)
                })
                .collect();
            for i in 0..fk.len() {
                worst = worst.max(cmp(&fk[i], &globals[i]));
                worst_scale = worst_scale.max(cmp(&globals[i], &with_scale[i]));
            }
        }
    }
    println!("FK(pose_at) vs glTF globals: max {worst:.2e}; node scales change globals by up to {worst_scale:.2e}");
    assert!(worst <= 1e-5, "{worst}");

    // A nontrivial pose: the angles are not all zero.
    let pose = a.pose_at("Gallop", 0.3).unwrap();
    let biggest = pose
        .angles
        .iter()
        .map(|v| v.abs().max_element())
        .fold(0.0f32, f32::max);
    assert!(biggest > 0.3, "{biggest}");
}

// ---------------------------------------------------------------------------------------------
// Broken files. Each is the real horse with one thing broken, written to a temporary folder.

fn horse_json() -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(horse_dir().join("Horse.gltf")).unwrap()).unwrap()
}

fn write_variant(name: &str, json: &serde_json::Value) -> PathBuf {
    // One file per test process and variant, removed by the caller after loading.
    let path =
        std::env::temp_dir().join(format!("sinew_gltf_import_{}_{name}", std::process::id()));
    std::fs::write(&path, serde_json::to_vec(json).unwrap()).unwrap();
    path
}

fn input_error(name: &str, json: &serde_json::Value) -> String {
    let path = write_variant(name, json);
    let r = import::load_gltf(&path);
    let _ = std::fs::remove_file(&path);
    match r {
        Err(e @ Error::Input { .. }) => {
            let s = e.to_string();
            println!("{s}");
            assert!(s.contains(name), "error names the file: {s}");
            s
        }
        Err(e) => panic!("{name}: expected an input error, got {e}"),
        Ok(_) => panic!("{name}: loaded"),
    }
}

#[test]
fn missing_file_is_a_read_error_naming_it() {
    let e = import::load_gltf(Path::new("no/such/Horse.gltf")).unwrap_err();
    assert!(matches!(e, Error::Read { .. }), "{e}");
    assert_eq!(e.exit_code(), 2);
    assert!(e.to_string().contains("no/such/Horse.gltf"), "{e}");
}

#[test]
fn broken_files_give_errors_naming_the_item() {
    sinew::require_assets!();
    let base = horse_json();

    let mut j = base.clone();
    j["nodes"][50].as_object_mut().unwrap().remove("skin");
    let e = input_error("noskin.gltf", &j);
    assert!(e.contains("no skin"), "{e}");

    let mut j = base.clone();
    j["nodes"][50].as_object_mut().unwrap().remove("skin");
    j["nodes"][50].as_object_mut().unwrap().remove("mesh");
    j.as_object_mut().unwrap().remove("meshes");
    let e = input_error("nomesh.gltf", &j);
    assert!(e.contains("no mesh"), "{e}");

    let mut j = base.clone();
    j["meshes"][0]["primitives"][3]["attributes"]
        .as_object_mut()
        .unwrap()
        .remove("POSITION");
    let e = input_error("nopos.gltf", &j);
    assert!(
        e.contains("meshes[0].primitives[3]") && e.contains("POSITION"),
        "{e}"
    );

    let mut j = base.clone();
    j["buffers"][0]["uri"] = "missing.bin".into();
    let e = input_error("nobuffer.gltf", &j);
    assert!(e.contains("buffers[0]") && e.contains("missing.bin"), "{e}");

    let mut j = base.clone();
    j["extensionsUsed"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    j["extensionsRequired"] = serde_json::json!(["KHR_draco_mesh_compression"]);
    let e = input_error("draco.gltf", &j);
    assert!(
        e.contains("extensionsRequired[0]") && e.contains("KHR_draco_mesh_compression"),
        "{e}"
    );

    // A materials-only extension does not stop the import.
    let mut j = base.clone();
    j["extensionsUsed"] = serde_json::json!(["KHR_materials_unlit"]);
    j["extensionsRequired"] = serde_json::json!(["KHR_materials_unlit"]);
    let path = write_variant("unlit.gltf", &j);
    let a = import::load_gltf(&path).expect("loads");
    let _ = std::fs::remove_file(&path);
    assert_eq!(a.positions.len(), 1093);
    assert!(
        a.warnings.iter().any(|w| w.contains("KHR_materials_unlit")),
        "{:?}",
        a.warnings
    );

    // Joints stored as floats would make the gltf crate panic; here it is an error.
    let mut j = base.clone();
    let acc = j["meshes"][0]["primitives"][2]["attributes"]["JOINTS_0"]
        .as_u64()
        .unwrap() as usize;
    j["accessors"][acc]["componentType"] = 5126.into();
    let e = input_error("floatjoints.gltf", &j);
    assert!(
        e.contains("meshes[0].primitives[2].attributes.JOINTS_0"),
        "{e}"
    );

    // A joint index past the skin's joints.
    let mut j = base.clone();
    j["skins"][0]["joints"] = serde_json::json!([41, 36]);
    j["skins"][0]
        .as_object_mut()
        .unwrap()
        .remove("inverseBindMatrices");
    let e = input_error("fewjoints.gltf", &j);
    assert!(e.contains("JOINTS_0") && e.contains("out of range"), "{e}");

    // A CUBICSPLINE sampler needs three outputs per key.
    let mut j = base.clone();
    j["animations"][4]["samplers"][0]["interpolation"] = "CUBICSPLINE".into();
    let e = input_error("cubic.gltf", &j);
    assert!(
        e.contains("animations[4].samplers[0]") && e.contains("CubicSpline"),
        "{e}"
    );

    // Points are no surface.
    let mut j = base.clone();
    j["meshes"][0]["primitives"][5]["mode"] = 0.into();
    let e = input_error("points.gltf", &j);
    assert!(
        e.contains("meshes[0].primitives[5]") && e.contains("Points"),
        "{e}"
    );

    // A cycle of parents: Body made a child of its own child Back, and no longer of the root.
    let mut j = base.clone();
    j["nodes"][51]["children"] = serde_json::json!([50, 43, 45, 47, 49]);
    j["nodes"][36]["children"]
        .as_array_mut()
        .unwrap()
        .push(41.into());
    let e = input_error("cycle.gltf", &j);
    assert!(
        e.contains("cycle") && (e.contains("nodes[41]") || e.contains("nodes[36]")),
        "{e}"
    );

    // Two parents.
    let mut j = base.clone();
    j["nodes"][36]["children"]
        .as_array_mut()
        .unwrap()
        .push(43.into());
    let e = input_error("twoparents.gltf", &j);
    assert!(e.contains("nodes[43]") && e.contains("both"), "{e}");

    // Not JSON at all.
    let path = write_variant("garbage.gltf", &serde_json::json!("not a gltf"));
    let e = import::load_gltf(&path).unwrap_err();
    let _ = std::fs::remove_file(&path);
    assert!(
        matches!(e, Error::Input { .. }) && e.to_string().contains("garbage.gltf"),
        "{e}"
    );
}

#[test]
fn texcoords_follow_the_first_occurrence() {
    sinew::require_assets!();
    // The horse has no TEXCOORD_0; give every primitive one that reads (x, y) of its normals
    // through a strided view over the normal data, so the expected values are known.
    let j = common::horse_with_normal_texcoords(horse_json());
    let n_prims = j["meshes"][0]["primitives"].as_array().unwrap().len();
    let path = write_variant("uv.gltf", &j);
    let a = import::load_gltf(&path).unwrap();
    let _ = std::fs::remove_file(&path);

    // Independent truth: the normals, decoded here from the base64 buffer without the gltf crate.
    let uri = j["buffers"][0]["uri"].as_str().unwrap();
    let bytes = base64_decode(uri.split(",").nth(1).unwrap());
    let mut normals: Vec<[f32; 2]> = Vec::new();
    for p in 0..n_prims {
        let acc = &j["accessors"][j["meshes"][0]["primitives"][p]["attributes"]["NORMAL"]
            .as_u64()
            .unwrap() as usize];
        let view = &j["bufferViews"][acc["bufferView"].as_u64().unwrap() as usize];
        let start = view["byteOffset"].as_u64().unwrap_or(0) as usize
            + acc["byteOffset"].as_u64().unwrap_or(0) as usize;
        for k in 0..acc["count"].as_u64().unwrap() as usize {
            let f = |c: usize| {
                let o = start + 12 * k + 4 * c;
                f32::from_le_bytes(bytes[o..o + 4].try_into().unwrap())
            };
            normals.push([f(0), f(1)]);
        }
    }
    let src = a
        .source_texcoords
        .as_ref()
        .expect("TEXCOORD_0 on every primitive");
    assert_eq!(src, &normals);
    let uv = a.texcoords.as_ref().unwrap();
    assert_eq!(uv.len(), a.positions.len());
    // Each welded vertex carries its first occurrence's coordinates.
    let mut first = vec![usize::MAX; a.positions.len()];
    for (s, &w) in a.source_to_vertex.iter().enumerate() {
        if first[w as usize] == usize::MAX {
            first[w as usize] = s;
        }
    }
    for v in 0..uv.len() {
        assert_eq!(uv[v], normals[first[v]], "vertex {v}");
    }
    // Seams: some welded vertices have occurrences with other coordinates (here: other normals).
    let seams = a
        .source_to_vertex
        .iter()
        .enumerate()
        .filter(|&(s, &w)| normals[s] != uv[w as usize])
        .count();
    assert!(seams > 0);
}

fn base64_decode(s: &str) -> Vec<u8> {
    let val = |c: u8| match c {
        b'A'..=b'Z' => c - b'A',
        b'a'..=b'z' => c - b'a' + 26,
        b'0'..=b'9' => c - b'0' + 52,
        b'+' => 62,
        b'/' => 63,
        _ => panic!("not base64: {c}"),
    } as u32;
    let b = s.trim_end_matches('=').as_bytes();
    let mut out = Vec::with_capacity(b.len() * 3 / 4);
    for chunk in b.chunks(4) {
        let mut acc = 0u32;
        for (i, &c) in chunk.iter().enumerate() {
            acc |= val(c) << (18 - 6 * i);
        }
        out.extend_from_slice(&acc.to_be_bytes()[1..chunk.len()]);
    }
    out
}

#[test]
fn step_interpolation_holds_keys_in_a_loaded_clip() {
    sinew::require_assets!();
    // Gallop with every sampler switched to STEP: between two keys, the pose is the earlier key's.
    let mut j = horse_json();
    for s in j["animations"][4]["samplers"].as_array_mut().unwrap() {
        s["interpolation"] = "STEP".into();
    }
    let path = write_variant("step.gltf", &j);
    let stepped = import::load_gltf(&path).unwrap();
    let _ = std::fs::remove_file(&path);
    let linear = horse();
    let times = &linear.clip("Gallop").unwrap().channels[0].times;
    let (k0, k1) = (times[3], times[4]);
    let mid = 0.5 * (k0 + k1);
    let a = stepped.sample_clip("Gallop", mid).unwrap();
    let b = linear.sample_clip("Gallop", k0).unwrap();
    let c = linear.sample_clip("Gallop", mid).unwrap();
    let mut moved = 0.0f32;
    for i in 0..a.len() {
        assert!(
            a[i].rotation.dot(b[i].rotation).abs() > 1.0 - 1e-6,
            "joint {i}"
        );
        assert!(
            (a[i].translation - b[i].translation).length() < 1e-6,
            "joint {i}"
        );
        moved = moved.max(1.0 - c[i].rotation.dot(b[i].rotation).abs());
    }
    assert!(moved > 1e-6, "the linear clip does move between the keys");
}
