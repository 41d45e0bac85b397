//! Unskinned meshes under the joints (issue 11, point 3): the horse with a cube "antler" hung
//! under its `Head` joint (through an intermediate, scaled node) and a cube "crate" at the scene
//! root. The antler is read in world space at the bind pose, moves rigidly with the head in
//! every output, and the crate is ignored with a warning.
//!
//! Truth is computed independently of sinew's import: the bind pose from the file's inverse
//! bind matrices as the `gltf` crate reads them and the node transforms written here; the
//! motion from the glTF's own animated node globals (not the rig's FK).

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DAffine3, DQuat, DVec3, Vec3};
use serde_json::json;
use sinew::import::{load_gltf, GltfAsset};

const HEAD_NODE: usize = 8;
const HALF: f32 = 0.05;
/// The intermediate node between `Head` and the antler, and the antler node's own transform.
const MOUNT_T: [f64; 3] = [0.02, 0.25, -0.03];
const MOUNT_S: f64 = 1.5;
const ANTLER_T: [f64; 3] = [0.0, 0.1, 0.04];

fn mount_r() -> DQuat {
    DQuat::from_axis_angle(DVec3::new(1.0, 2.0, 0.5).normalize(), 0.7)
}

fn antler_r() -> DQuat {
    DQuat::from_rotation_z(-0.4)
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-attachments-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The cube's 8 corners and 12 triangles, wound outward.
fn cube() -> (Vec<Vec3>, Vec<[u16; 3]>) {
    let corners = (0..8)
        .map(|i| {
            let s = |b: usize| if i & b != 0 { HALF } else { -HALF };
            Vec3::new(s(1), s(2), s(4))
        })
        .collect();
    let tris = vec![
        [0, 2, 3],
        [0, 3, 1],
        [4, 5, 7],
        [4, 7, 6], // z = -h, z = +h
        [0, 1, 5],
        [0, 5, 4],
        [2, 6, 7],
        [2, 7, 3], // y = -h, y = +h
        [0, 4, 6],
        [0, 6, 2],
        [1, 3, 7],
        [1, 7, 5], // x = -h, x = +h
    ];
    (corners, tris)
}

/// Writes the edited horse into `dir` (its cube in `cube.bin` beside it) and returns its path.
fn horse_with_antler(dir: &Path) -> PathBuf {
    let src = sinew::assets::path("horse/Horse.gltf");
    let mut j: serde_json::Value = serde_json::from_slice(&std::fs::read(src).unwrap()).unwrap();
    let (corners, tris) = cube();
    let flat: Vec<[f32; 3]> = corners.iter().map(|c| c.to_array()).collect();
    let mut bin: Vec<u8> = bytemuck::cast_slice(&flat).to_vec();
    bin.extend_from_slice(bytemuck::cast_slice(&tris));
    std::fs::write(dir.join("cube.bin"), &bin).unwrap();

    let push = |j: &mut serde_json::Value, key: &str, v: serde_json::Value| {
        let a = j[key].as_array_mut().unwrap();
        a.push(v);
        a.len() - 1
    };
    let buffer = push(
        &mut j,
        "buffers",
        json!({ "uri": "cube.bin", "byteLength": bin.len() }),
    );
    let pv = push(
        &mut j,
        "bufferViews",
        json!({ "buffer": buffer, "byteOffset": 0, "byteLength": 96 }),
    );
    let iv = push(
        &mut j,
        "bufferViews",
        json!({ "buffer": buffer, "byteOffset": 96, "byteLength": 72 }),
    );
    let pa = push(
        &mut j,
        "accessors",
        json!({ "bufferView": pv, "componentType": 5126, "count": 8,
        "type": "VEC3", "min": [-HALF, -HALF, -HALF], "max": [HALF, HALF, HALF] }),
    );
    let ia = push(
        &mut j,
        "accessors",
        json!({ "bufferView": iv, "componentType": 5123, "count": 36, "type": "SCALAR" }),
    );
    let mesh = push(
        &mut j,
        "meshes",
        json!({ "name": "cube",
        "primitives": [{ "attributes": { "POSITION": pa }, "indices": ia }] }),
    );
    let q = |q: DQuat| [q.x, q.y, q.z, q.w];
    let antler = push(
        &mut j,
        "nodes",
        json!({ "name": "Antler", "mesh": mesh,
        "translation": ANTLER_T, "rotation": q(antler_r()) }),
    );
    let mount = push(
        &mut j,
        "nodes",
        json!({ "name": "AntlerMount", "children": [antler],
        "translation": MOUNT_T, "rotation": q(mount_r()), "scale": [MOUNT_S, MOUNT_S, MOUNT_S] }),
    );
    j["nodes"][HEAD_NODE]["children"]
        .as_array_mut()
        .unwrap()
        .push(mount.into());
    let crate_node = push(
        &mut j,
        "nodes",
        json!({ "name": "Crate", "mesh": mesh, "translation": [3.0, 0.0, 0.0] }),
    );
    j["scenes"][0]["nodes"]
        .as_array_mut()
        .unwrap()
        .push(crate_node.into());

    let path = dir.join("Horse.gltf");
    std::fs::write(&path, serde_json::to_vec(&j).unwrap()).unwrap();
    path
}

/// The antler's bind-pose world positions from the file itself: `Head`'s bind global (its
/// inverse bind matrix, read by the `gltf` crate, inverted) times the two nodes' transforms.
fn expected_bind_positions(path: &Path) -> Vec<DVec3> {
    let (doc, buffers, _) = gltf::import(path).unwrap();
    let skin = doc.skins().next().unwrap();
    let k = skin.joints().position(|n| n.index() == HEAD_NODE).unwrap();
    let ibm = skin
        .reader(|b| Some(&buffers[b.index()]))
        .read_inverse_bind_matrices()
        .unwrap()
        .nth(k)
        .unwrap();
    let head_bind = glam::DMat4::from_cols_array_2d(&ibm.map(|c| c.map(f64::from))).inverse();
    let mount = glam::DMat4::from_scale_rotation_translation(
        DVec3::splat(MOUNT_S),
        mount_r(),
        DVec3::from(MOUNT_T),
    );
    let antler = glam::DMat4::from_rotation_translation(antler_r(), DVec3::from(ANTLER_T));
    let m = head_bind * mount * antler;
    cube()
        .0
        .iter()
        .map(|p| m.transform_point3(p.as_dvec3()))
        .collect()
}

#[test]
fn the_antler_is_read_at_the_bind_pose_and_the_crate_ignored() {
    sinew::require_assets!();
    let dir = temp("import");
    let path = horse_with_antler(&dir);
    let asset = load_gltf(&path).unwrap();
    assert_eq!(asset.attachments.len(), 1, "{:?}", asset.warnings);
    let a = &asset.attachments[0];
    assert_eq!(a.name, "Antler");
    assert_eq!(asset.joints[a.joint].name, "Head");
    assert_eq!(a.joint_path[0], "Head");
    assert_eq!(a.triangles.len(), 12);
    assert_eq!(a.texcoords, None);
    let expected = expected_bind_positions(&path);
    assert_eq!(a.positions.len(), 8);
    let worst = a
        .positions
        .iter()
        .zip(&expected)
        .map(|(p, e)| p.as_dvec3().distance(*e))
        .fold(0.0, f64::max);
    eprintln!("antler bind positions: largest error {worst:.3e}");
    assert!(worst < 1e-6, "bind positions off by {worst}");
    // The edge of the cube, scaled by the mount: the transforms were applied, scale included.
    let edge = a.positions[0].distance(a.positions[1]) as f64;
    assert!((edge - 2.0 * HALF as f64 * MOUNT_S).abs() < 1e-6, "{edge}");

    let ignored: Vec<&String> = asset
        .warnings
        .iter()
        .filter(|w| w.contains("a mesh without a skin"))
        .collect();
    assert_eq!(
        ignored,
        vec!["node \"Crate\" (a mesh without a skin, under no joint) is not part of the character; ignored"]
    );
    // The skin itself is untouched by the extra nodes.
    let plain = load_gltf(&sinew::assets::path("horse/Horse.gltf")).unwrap();
    assert_eq!(plain.attachments.len(), 0);
    assert_eq!(asset.positions, plain.positions);
    let _ = std::fs::remove_dir_all(&dir);
}

fn sinew(args: &[&str]) {
    let out = Command::new(env!("CARGO_BIN_EXE_sinew"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "sinew {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The `v` lines of an OBJ frame before the object `o name`, and those of that object.
fn obj_objects(text: &str, name: &str) -> (Vec<Vec3>, Vec<Vec3>) {
    let (mut skin, mut ours) = (Vec::new(), Vec::new());
    let mut inside = false;
    for line in text.lines() {
        if let Some(o) = line.strip_prefix("o ") {
            inside = o == name;
        }
        if let Some(v) = line.strip_prefix("v ") {
            let c: Vec<f32> = v.split_whitespace().map(|x| x.parse().unwrap()).collect();
            let p = Vec3::new(c[0], c[1], c[2]);
            if inside {
                ours.push(p);
            } else {
                skin.push(p);
            }
        }
    }
    (skin, ours)
}

/// `W_head(t) · W_head(bind)⁻¹ · x_bind` from the glTF's own node globals.
fn head_motion(asset: &GltfAsset, t: f32) -> DAffine3 {
    let head = asset.joints.iter().position(|j| j.name == "Head").unwrap();
    let now = asset.global_transforms(&asset.sample_clip("Gallop", t).unwrap())[head];
    now.as_daffine3() * asset.bind_globals()[head].inverse()
}

#[test]
fn the_antler_moves_rigidly_with_the_head_in_the_obj_and_glb_frames() {
    sinew::require_assets!();
    let dir = temp("deform");
    let path = horse_with_antler(&dir);
    let asset = load_gltf(&path).unwrap();
    let rig = dir.join("horse.rig.json");
    sinew::fit::fit_gltf(&path, Some("Gallop"), &rig).unwrap();
    let (obj_out, glb_out) = (dir.join("obj"), dir.join("glb"));
    let (r, o, g) = (
        rig.to_str().unwrap(),
        obj_out.to_str().unwrap(),
        glb_out.to_str().unwrap(),
    );
    sinew(&[
        "deform",
        r,
        "--frames",
        "2..5",
        "--out",
        o,
        "--backend",
        "cpu",
        "--render",
    ]);
    sinew(&[
        "deform",
        r,
        "--frames",
        "2..5",
        "--out",
        g,
        "--format",
        "gltf",
        "--backend",
        "cpu",
    ]);

    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(obj_out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["attachments"], 1);
    assert!(obj_out.join("pictures/skin_0002.png").exists());
    let warnings = report["warnings"].as_array().unwrap();
    assert!(
        warnings
            .iter()
            .any(|w| w.as_str().unwrap().contains("node \"Crate\"")),
        "{warnings:?}"
    );
    let (lo, hi) = sinew::skin::bounding_box(&asset.positions).unwrap();
    let extent = (hi - lo).length() as f64;
    let bind = &asset.attachments[0].positions;
    let (doc, buffers, _) = gltf::import(glb_out.join("animation.glb")).unwrap();
    assert_eq!(doc.meshes().count(), 2, "the skin and the antler");
    let names: Vec<_> = doc.nodes().map(|n| n.name().unwrap().to_string()).collect();
    assert_eq!(names, ["skin", "Antler"]);
    assert_eq!(doc.animations().next().unwrap().channels().count(), 2);
    let glb = glb_frames(&doc, &buffers, 1);

    let mut worst = 0.0f64;
    let mut moved = 0.0f64;
    for (i, f) in report["frames"].as_array().unwrap().iter().enumerate() {
        let k = f["frame"].as_u64().unwrap();
        let t = f["time"].as_f64().unwrap() as f32;
        let text = std::fs::read_to_string(obj_out.join(format!("frames/{k:04}.obj"))).unwrap();
        let (skin, antler) = obj_objects(&text, "Antler");
        assert_eq!(
            skin.len(),
            asset.positions.len(),
            "the skin's vertices first"
        );
        assert_eq!(antler.len(), 8);
        let m = head_motion(&asset, t);
        for (p, x) in antler.iter().zip(bind) {
            let e = m.transform_point3(x.as_dvec3());
            worst = worst.max(p.as_dvec3().distance(e));
            moved = moved.max(p.distance(*x) as f64);
        }
        assert_rigid(bind, &antler);
        // The .glb's antler is the OBJ's, frame for frame.
        for (p, q) in antler.iter().zip(&glb[i]) {
            assert!(p.distance(*q) < 1e-5, "glb {q} against obj {p}");
        }
    }
    eprintln!(
        "antler: largest distance to the head's motion {worst:.3e} ({:.2e} of the extent {extent:.3}); moved up to {moved:.3}",
        worst / extent
    );
    assert!(
        worst < 1e-4 * extent,
        "antler off its head's motion by {worst} ({:.2e} of the extent)",
        worst / extent
    );
    assert!(
        moved > 1e-2 * extent,
        "the head moves in these frames ({moved})"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Per morph target, mesh `m`'s base plus that target.
fn glb_frames(doc: &gltf::Document, buffers: &[gltf::buffer::Data], m: usize) -> Vec<Vec<Vec3>> {
    let prim = doc.meshes().nth(m).unwrap().primitives().next().unwrap();
    let reader = prim.reader(|b| Some(&buffers[b.index()]));
    let base: Vec<Vec3> = reader.read_positions().unwrap().map(Vec3::from).collect();
    reader
        .read_morph_targets()
        .map(|(p, _, _)| {
            p.unwrap()
                .zip(&base)
                .map(|(d, b)| *b + Vec3::from(d))
                .collect()
        })
        .collect()
}

/// Every pairwise distance kept to 1e-5 of itself.
fn assert_rigid(bind: &[Vec3], now: &[Vec3]) {
    for i in 0..bind.len() {
        for j in i + 1..bind.len() {
            let (d0, d1) = (bind[i].distance(bind[j]), now[i].distance(now[j]));
            assert!(
                ((d1 - d0) / d0).abs() < 1e-5,
                "distance {i}-{j}: {d0} at bind, {d1} now"
            );
        }
    }
}

#[test]
fn a_broken_attachment_mesh_is_an_error_naming_it() {
    sinew::require_assets!();
    let dir = temp("broken");
    let path = horse_with_antler(&dir);
    let cube_mesh = 1; // the horse has one mesh; the cube is the next
                       // An index past the cube's 8 vertices.
    let mut bin = std::fs::read(dir.join("cube.bin")).unwrap();
    bin[96..98].copy_from_slice(&20u16.to_le_bytes());
    std::fs::write(dir.join("cube.bin"), &bin).unwrap();
    let e = load_gltf(&path).unwrap_err().to_string();
    let at = format!("Horse.gltf: meshes[{cube_mesh}].primitives[0].indices");
    assert!(
        e.contains(&at) && e.contains("index 0 is 20, past the 8 vertices"),
        "{e}"
    );

    // Texture coordinates given as 3-vectors (the positions): refused before the reader
    // would misread them.
    std::fs::write(dir.join("cube.bin"), {
        bin[96..98].copy_from_slice(&0u16.to_le_bytes());
        &bin
    })
    .unwrap();
    let mut j: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let attributes = &mut j["meshes"][cube_mesh]["primitives"][0]["attributes"];
    attributes["TEXCOORD_0"] = attributes["POSITION"].clone();
    std::fs::write(&path, serde_json::to_vec(&j).unwrap()).unwrap();
    let e = load_gltf(&path).unwrap_err().to_string();
    let at = format!("meshes[{cube_mesh}].primitives[0].attributes.TEXCOORD_0");
    assert!(
        e.contains(&at) && e.contains("is Vec3, expected [Vec2]"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The skin picture draws an attachment opaque in the skin's colour, covering the projection
/// of its front face (a cube seen head on along its axis shows only that face).
#[test]
fn an_attachment_is_drawn_in_the_skin_picture() {
    use sinew::render::{AnatomyMeshes, Camera, PartKind, Renderer, SkinMesh};
    let ctx = sinew::gpu::GpuContext::new()
        .unwrap_or_else(|e| panic!("render tests need a GPU adapter: {e}"));
    let (w, h) = (160, 120);
    let mut r = Renderer::with_samples(&ctx, w, h, 1).unwrap();
    r.camera = Camera::look_at(
        Vec3::new(0.0, 0.0, 6.0),
        Vec3::ZERO,
        Vec3::Y,
        35f32.to_radians(),
        0.5,
        20.0,
    );
    r.shading.ambient = 1.0; // flat: every covered pixel is the skin's colour
    let (corners, tris) = cube();
    let points: Vec<[f32; 3]> = corners.iter().map(|c| (*c * 10.0).to_array()).collect();
    let tris: Vec<[u32; 3]> = tris.iter().map(|t| t.map(u32::from)).collect();
    let attached = AnatomyMeshes {
        parts: vec![(points, tris, PartKind::Attachment)],
    };
    let no_skin = SkinMesh::cpu(&[], &[], &[]);
    let (bg, skin) = (r.palette.background, r.palette.skin);
    let covered = |img: &image::RgbaImage| {
        img.pixels()
            .filter(|p| p.0[..3] != bg)
            .inspect(|p| {
                let off = (0..3).map(|k| p.0[k].abs_diff(skin[k])).max().unwrap();
                assert!(off <= 1, "pixel {p:?} is not the skin's colour {skin:?}");
            })
            .count() as f64
    };
    assert_eq!(covered(&r.render_skin(&no_skin).unwrap()), 0.0);
    let img = r.render_skin_with(&no_skin, &attached).unwrap();
    let n = covered(&img);
    // The front face z = +0.5 projected: a square of side `s` pixels.
    let vp = r.camera.view_projection(w as f32 / h as f32);
    let ndc = |p: Vec3| vp.project_point3(p);
    let (a, b) = (
        ndc(Vec3::new(-0.5, -0.5, 0.5)),
        ndc(Vec3::new(0.5, 0.5, 0.5)),
    );
    let (sx, sy) = (
        ((b.x - a.x) * w as f32 / 2.0) as f64,
        ((b.y - a.y) * h as f32 / 2.0) as f64,
    );
    let exact = sx * sy;
    eprintln!("attachment picture: {n} pixels covered, projection {exact:.1}");
    assert!((n - exact).abs() < sx + sy, "{n} pixels against {exact:.1}");
}

/// An attachment with texture coordinates after a skin with its own: `tobj` (an independent
/// reader) finds both objects, each with its own positions, texture coordinates and faces.
#[test]
fn obj_objects_after_the_skin_keep_their_texture_coordinates() {
    use sinew::import::Attachment;
    use sinew::output::attachments::{carriers, placed, write_obj_frame};
    let dir = temp("obj");
    let skin_text = "o skin\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n";
    let skin = sinew::io::obj::parse_obj(skin_text.as_bytes(), "skin.obj").unwrap();
    let hat = Attachment {
        name: "a hat".into(),
        node: 0,
        joint: 0,
        joint_path: vec!["head".into()],
        positions: vec![Vec3::Z, Vec3::new(1.0, 0.0, 1.0), Vec3::new(0.0, 1.0, 1.0)],
        triangles: vec![[0, 1, 2]],
        texcoords: Some(vec![[0.5, 0.5], [0.75, 0.5], [0.5, 0.75]]),
        material: None,
    };
    let skeleton = sinew::body::Skeleton {
        segments: vec![sinew::body::Segment {
            name: "head".into(),
            parent: None,
            rest_translation: Vec3::ZERO,
            rest_rotation: glam::Quat::IDENTITY,
            limits_min: Vec3::splat(-1.0),
            limits_max: Vec3::splat(1.0),
        }],
    };
    let attachments = [hat.clone()];
    let (carried, warnings) = carriers(&attachments, &skeleton);
    assert!(warnings.is_empty());
    let moved: Vec<Vec3> = hat.positions.iter().map(|p| *p + Vec3::X).collect();
    let frame = [placed(moved.clone(), &hat.triangles)];
    let path = dir.join("0000.obj");
    let normals = vec![Vec3::Z; 3];
    write_obj_frame(&path, &skin.positions, &normals, &skin, &carried, &frame).unwrap();

    let opts = tobj::LoadOptions {
        triangulate: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(&path, &opts).unwrap();
    let names: Vec<&str> = models.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["skin", "a_hat"]);
    let m = &models[1].mesh;
    let corners: Vec<Vec3> = m
        .indices
        .iter()
        .map(|&i| Vec3::from_slice(&m.positions[3 * i as usize..3 * i as usize + 3]))
        .collect();
    assert_eq!(corners, moved);
    let uv: Vec<[f32; 2]> = m
        .texcoord_indices
        .iter()
        .map(|&i| [m.texcoords[2 * i as usize], m.texcoords[2 * i as usize + 1]])
        .collect();
    assert_eq!(Some(uv), hat.texcoords);
    let n: Vec<f32> = m
        .normal_indices
        .iter()
        .flat_map(|&i| m.normals[3 * i as usize..3 * i as usize + 3].to_vec())
        .collect();
    assert_eq!(n, [0.0, 0.0, 1.0].repeat(3), "the hat faces +z");
    // The skin's lines come first, as without attachments.
    let text = std::fs::read_to_string(&path).unwrap();
    let mut alone = Vec::new();
    sinew::io::obj::write_obj_to(&mut alone, &skin.positions, &normals, &skin).unwrap();
    assert!(text.starts_with(std::str::from_utf8(&alone).unwrap()));
    // A rig without the joint's segment leaves the hat out, saying so.
    let other = sinew::body::Skeleton {
        segments: vec![sinew::body::Segment {
            name: "tail".into(),
            ..skeleton.segments[0].clone()
        }],
    };
    let (none, warnings) = carriers(&attachments, &other);
    assert!(none.is_empty());
    assert!(warnings[0].contains("attachment \"a hat\""), "{warnings:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Odd but valid files load: a mesh node in a cycle of parents away from the joints is under
/// no joint (the climb ends), and an attachment whose only primitive is points is ignored.
#[test]
fn a_cycle_away_from_the_joints_and_a_point_cloud_are_ignored_with_warnings() {
    sinew::require_assets!();
    let dir = temp("odd");
    let path = horse_with_antler(&dir);
    let mut j: serde_json::Value = serde_json::from_slice(&std::fs::read(&path).unwrap()).unwrap();
    let nodes = j["nodes"].as_array().unwrap().len();
    let mesh = j["meshes"].as_array().unwrap().len() - 1;
    let nodes_json = j["nodes"].as_array_mut().unwrap();
    nodes_json.push(json!({ "name": "Loop1", "mesh": mesh, "children": [nodes + 1] }));
    nodes_json.push(json!({ "name": "Loop2", "children": [nodes] }));
    j["meshes"][mesh]["primitives"][0]["mode"] = 0.into(); // POINTS
    std::fs::write(&path, serde_json::to_vec(&j).unwrap()).unwrap();
    let asset = load_gltf(&path).unwrap();
    assert!(asset.attachments.is_empty());
    let has = |s: &str| asset.warnings.iter().any(|w| w.contains(s));
    assert!(
        has("node \"Loop1\" (a mesh without a skin, under no joint)"),
        "{:?}",
        asset.warnings
    );
    assert!(
        has("node \"Antler\": its mesh has no triangles; ignored"),
        "{:?}",
        asset.warnings
    );
    assert!(has("mode Points is not a surface"), "{:?}", asset.warnings);
    let _ = std::fs::remove_dir_all(&dir);
}
