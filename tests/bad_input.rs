//! Bad input and faults (issue 7), end to end: every wrong input ends in a clear error — what
//! is wrong and where (file, line, item, field) — with exit status 2 for bad input or usage and
//! 1 for failures at run time, never a panic, a hang or silently wrong output.
//!
//! The loaders' own error tables live in tests/obj.rs, tests/rig.rs and tests/gltf_import.rs,
//! anchoring's in tests/anchor.rs and the engine's limits in tests/gpu_conformance.rs. This file
//! covers what they do not: the same faults as a user meets them through the `sinew` binary
//! (messages on stderr, exit codes, outputs left alone), the skin defects that are handled with
//! a warning, far vertices counted against an analytic distance, the GPU backend policy without
//! an adapter, a device lost mid-run, and atomic, non-clobbering outputs.
//!
//! GPU tests need an adapter: `WGPU_BACKEND=vulkan WGPU_ADAPTER_NAME=llvmpipe` on a machine
//! without a GPU. They fail, never skip, without one.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use glam::Vec3;
use serde_json::{json, Value};
use sinew::io::obj::{load_obj, parse_obj};
use sinew::Error;

// ---- helpers ----

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig")
}

fn horse_gltf() -> PathBuf {
    sinew::assets::path("horse/Horse.gltf")
}

/// An empty directory for one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-bad-input-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The example rig (with its meshes) in a fresh directory, changed by `change`; returns its path.
fn example_rig(test: &str, change: impl FnOnce(&mut Value)) -> PathBuf {
    let dir = temp_dir(test);
    for f in ["skin.obj", "foot.obj"] {
        std::fs::copy(data_dir().join(f), dir.join(f)).unwrap();
    }
    let mut v: Value =
        serde_json::from_str(&std::fs::read_to_string(data_dir().join("example.json")).unwrap())
            .unwrap();
    change(&mut v);
    let path = dir.join("rig.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    path
}

/// Runs the `sinew` binary with `args` and extra environment variables.
fn sinew(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(env!("CARGO_BIN_EXE_sinew"));
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("the sinew binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The binary failed with `code` and said `needle` on stderr, without panicking.
fn assert_fails(o: &Output, code: i32, needle: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(code), "exit status; stderr:\n{err}");
    assert!(err.contains(needle), "stderr lacks {needle:?}:\n{err}");
    assert!(!err.contains("panicked"), "a panic:\n{err}");
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

/// Every file under `dir`, recursively, with its bytes.
fn snapshot(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let path = e.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).unwrap();
                out.push((path, bytes));
            }
        }
    }
    out.sort();
    out
}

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

/// A skin with every defect `Skin::new` handles instead of refusing: the counts are the ones
/// built in, `sinew deform` says each on stderr, and the frames keep every input vertex.
#[test]
fn skin_defects_are_counted_and_reported() {
    // A closed tetrahedron around the origin (4 triangles, 6 edges, no boundary) ...
    let mut obj = String::from(
        "v 0.3 0.3 0.3\nv -0.3 -0.3 0.3\nv -0.3 0.3 -0.3\nv 0.3 -0.3 -0.3\n\
         f 1 2 3\nf 1 4 2\nf 1 3 4\nf 2 4 3\n",
    );
    // ... a duplicate of its first triangle (other winding), a triangle with a repeated corner,
    // and a zero-area one (vertex 5 is the midpoint of 1 and 2) ...
    obj += "f 3 2 1\nf 1 1 2\nv 0 0 0.3\nf 1 5 2\n";
    // ... a fin on edge 1-2 (that edge now has three triangles: non-manifold; two new boundary
    // edges), an isolated vertex, and a second part: a lone triangle (three boundary edges).
    obj += "v 0 0 0.8\nf 1 2 6\nv 0 0.5 0\nv 0.6 0 0\nv 0.7 0 0\nv 0.6 0.1 0\nf 8 9 10\n";
    // Vertex 5 is used only by the dropped zero-area triangle: isolated too.
    let mesh = parse_obj(obj.as_bytes(), "defects.obj").unwrap();
    let skin = sinew::skin::Skin::new(&mesh.positions, &mesh.triangles);
    let w = &skin.warnings;
    assert_eq!(w.duplicate_triangles, 1, "{w:?}");
    assert_eq!(w.degenerate_triangles, 2, "{w:?}");
    assert_eq!(w.non_manifold_edges, 1, "{w:?}");
    assert_eq!(w.boundary_edges, 2 + 3, "{w:?}");
    assert_eq!(w.isolated_vertices, 2, "{w:?}");
    assert_eq!(skin.triangles.len(), 4 + 1 + 1);

    let dir = temp_dir("defects");
    std::fs::write(dir.join("skin.obj"), &obj).unwrap();
    let rig = json!({
        "format": "sinew-rig", "version": 1,
        "skin": { "obj": "skin.obj" },
        "segments": [ { "name": "root" } ],
        "bones": [ { "name": "core", "segment": "root", "ellipsoid": { "radii": [0.2, 0.2, 0.2] } } ]
    });
    let rig_path = dir.join("rig.json");
    std::fs::write(&rig_path, rig.to_string()).unwrap();
    let out = dir.join("out");
    let o = sinew(
        &["deform", p(&rig_path), "--out", p(&out), "--backend", "cpu"],
        &[],
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    for needle in [
        "2 degenerate triangles dropped",
        "1 duplicate triangles dropped",
        "1 non-manifold edges",
        "5 boundary edges",
        "2 isolated vertices",
        "2 separate parts",
    ] {
        assert!(err.contains(needle), "stderr lacks {needle:?}:\n{err}");
    }
    assert!(
        err.contains(&format!("{}: skin:", rig_path.display())),
        "{err}"
    );
    // The frame holds every input vertex, in order, the isolated ones included.
    let frame = load_obj(&out.join("frames/0000.obj")).unwrap();
    assert_eq!(frame.positions.len(), mesh.positions.len());
    assert_eq!(frame.face_count(), mesh.face_count());
    // At the rest pose every vertex stays where it was.
    for (a, b) in frame.positions.iter().zip(&mesh.positions) {
        assert!((*a - *b).length() < 1e-5, "{a} vs {b}");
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
            // on the femur (center (0, 0.5, 0.3), radii (0.05, 0.25, 0.05)), as in tests/rig.rs.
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

/// Usage errors exit with 2 as well, with clap's message.
#[test]
fn usage_errors_exit_with_2() {
    let o = sinew(&["deform"], &[]);
    assert_fails(&o, 2, "RIG");
    let o = sinew(&["deform", "rig.json", "--backend", "quantum"], &[]);
    assert_fails(&o, 2, "quantum");
    let rig = example_rig("usage-frames", |_| {});
    let o = sinew(
        &["deform", p(&rig), "--frames", "5..2", "--backend", "cpu"],
        &[],
    );
    assert_fails(&o, 2, "--frames: `5..2` is not a range A..B");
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

// ---- anchoring ----

/// A skin part with nothing under it: `sinew anchor` counts the far vertices and gives the
/// worst distance, both as the analytic distance to a sphere bone says.
#[test]
fn far_vertices_are_counted_with_the_worst_distance() {
    // An octahedron of radius 1 around a sphere bone of radius 0.5, and a small triangle out at
    // x = 4: distances to the sphere's surface are |x| - 0.5.
    let mut points = vec![
        Vec3::X,
        -Vec3::X,
        Vec3::Y,
        -Vec3::Y,
        Vec3::Z,
        -Vec3::Z,
        Vec3::new(4.0, 0.0, 0.0),
        Vec3::new(4.2, 0.1, 0.0),
        Vec3::new(4.0, 0.0, 0.2),
    ];
    let mut obj: String = points
        .iter()
        .map(|v| format!("v {} {} {}\n", v.x, v.y, v.z))
        .collect();
    obj += "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\nf 7 8 9\n";
    let dir = temp_dir("far");
    std::fs::write(dir.join("skin.obj"), obj).unwrap();
    let rig = json!({
        "format": "sinew-rig", "version": 1,
        "skin": { "obj": "skin.obj" },
        "segments": [ { "name": "root" } ],
        "bones": [ { "name": "ball", "segment": "root", "ellipsoid": { "radii": [0.5, 0.5, 0.5] } } ]
    });
    let rig_path = dir.join("rig.json");
    std::fs::write(&rig_path, rig.to_string()).unwrap();
    let report = dir.join("anchor.json");
    let o = sinew(&["anchor", p(&rig_path), "--report", p(&report)], &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));

    let (lo, hi) = points.iter().fold((points[0], points[0]), |(lo, hi), q| {
        (lo.min(*q), hi.max(*q))
    });
    let threshold = 0.1 * (hi - lo).length();
    let distance = |q: &Vec3| q.length() - 0.5;
    let far = points.iter().filter(|q| distance(q) > threshold).count();
    points.sort_by(|a, b| distance(a).total_cmp(&distance(b)));
    let worst = distance(points.last().unwrap());
    assert_eq!(far, 3, "all three of the lone triangle, and no other");

    let r: Value = serde_json::from_slice(&std::fs::read(&report).unwrap()).unwrap();
    assert_eq!(r["far"]["count"], json!(far), "{r}");
    assert_eq!(
        r["far"]["worst_vertex"],
        json!(7),
        "vertex 8 of the file, (4.2, 0.1, 0)"
    );
    let got = r["far"]["worst_distance"].as_f64().unwrap();
    assert!((got - worst as f64).abs() < 1e-5, "{got} vs {worst}");
    assert!(((r["far"]["threshold"].as_f64().unwrap()) - threshold as f64).abs() < 1e-5);
    let out = stdout(&o);
    assert!(out.contains("far vertices: 3"), "{out}");
    assert!(
        out.contains(&format!("the worst, vertex 7, is {worst:.6} away")),
        "{out}"
    );
}

// ---- GPU ----

/// `--backend gpu` without the adapter asked for fails at run time (exit 1) saying how to get
/// one, and writes nothing; `--backend auto` falls back to the CPU, says so, and says which
/// backend made the frames in the report.
#[test]
fn no_adapter_gpu_fails_and_auto_falls_back() {
    let rig = example_rig("no-adapter", |_| {});
    let out = rig.with_file_name("out");
    let env = [("WGPU_ADAPTER_NAME", "no-such-adapter")];
    let o = sinew(
        &[
            "deform",
            p(&rig),
            "--out",
            p(&out),
            "--frames",
            "0..2",
            "--backend",
            "gpu",
        ],
        &env,
    );
    assert_fails(&o, 1, "GPU: no adapter named like \"no-such-adapter\"");
    assert!(stderr(&o).contains("--backend cpu"), "{}", stderr(&o));
    assert!(!out.join("report.json").exists() && !out.join("frames").exists());

    let o = sinew(
        &[
            "deform",
            p(&rig),
            "--out",
            p(&out),
            "--frames",
            "0..2",
            "--backend",
            "auto",
        ],
        &env,
    );
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(0), "{err}");
    assert!(
        err.contains("no GPU adapter") && err.contains("using the CPU reference"),
        "{err}"
    );
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["backend"], json!("cpu"), "{report}");
    assert_eq!(report["frames"].as_array().unwrap().len(), 2);
}

/// A device lost between frames: the next frame and the read-back are errors, not panics.
#[test]
fn device_lost_mid_run_is_an_error() {
    use sinew::gpu::{Engine, GpuContext};
    let rig = sinew::rig::load_rig(&data_dir().join("example.json")).unwrap();
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let (model, _) =
        sinew::anchor::build_model(rig.body.clone(), rig_skin, rig.params.clone(), rig_options)
            .unwrap();
    let ctx = GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    eprintln!("adapter: {}", ctx.summary());
    let mut engine = Engine::new(&ctx, &model).unwrap();
    let input = model.frame_input(&rig.animation.sample_frame(model.body.skeleton.len(), 3));
    engine.frame(&input).unwrap();
    let before = engine.read_back().unwrap();
    assert_eq!(before.positions.len(), model.vertex_count());

    ctx.device.destroy();
    // The engine learns of the loss through the device-lost callback and refuses the frame.
    let after = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| engine.frame(&input)));
    match after {
        Ok(Err(e)) => {
            let text = e.to_string();
            eprintln!("after device.destroy(): {text}");
            assert!(matches!(e, Error::Gpu(_)), "{e:?}");
            assert_eq!(e.exit_code(), 1);
            assert!(
                text.contains("device was lost") && text.contains("--backend cpu"),
                "{text}"
            );
        }
        Ok(Ok(())) => panic!("a frame on a destroyed device succeeded"),
        Err(panic) => panic!(
            "a frame on a destroyed device panicked: {}",
            panic
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default()
        ),
    }
}

// ---- outputs ----

/// `sinew deform` twice into one directory: the second run refuses (exit 2) naming the file
/// and the flag, and leaves every byte as it was; with `--force` it replaces them. No temporary
/// file is left behind.
#[test]
fn outputs_are_not_overwritten_without_force() {
    let rig = example_rig("force", |_| {});
    let out = rig.with_file_name("out");
    let args = [
        "deform",
        p(&rig),
        "--out",
        p(&out),
        "--frames",
        "0..3",
        "--backend",
        "cpu",
    ];
    let o = sinew(&args, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let first = snapshot(&out);
    let names: Vec<String> = first
        .iter()
        .map(|(f, _)| f.strip_prefix(&out).unwrap().display().to_string())
        .collect();
    assert!(
        names.contains(&"report.json".to_string())
            && names.contains(&"frames/0002.obj".to_string()),
        "{names:?}"
    );
    assert!(
        names.iter().all(|n| !n.contains(".tmp")),
        "temporary files left: {names:?}"
    );

    let o = sinew(&args, &[]);
    assert_fails(&o, 2, "already exists; pass --force to replace");
    assert_eq!(snapshot(&out), first, "the refused run changed the outputs");
    let mut forced = args.to_vec();
    forced.push("--force");
    let o = sinew(&forced, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(snapshot(&out)
        .iter()
        .all(|(f, _)| !f.display().to_string().contains(".tmp")));
}

/// `sinew demo` twice into one directory: refused the second time without `--force`.
#[test]
fn demo_twice_needs_force() {
    let out = temp_dir("demo");
    let args = [
        "demo",
        "--out",
        p(&out),
        "--frames",
        "1",
        "--resolution",
        "2000",
        "--backend",
        "cpu",
    ];
    let o = sinew(&args, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    let first = snapshot(&out);
    assert!(!first.is_empty());
    let o = sinew(&args, &[]);
    assert_fails(&o, 2, "already exists");
    assert_eq!(snapshot(&out), first);
}

/// A write interrupted half-way (the writer fails after some bytes) leaves the old file whole
/// and no temporary file: what `write_atomically` promises every output of this crate.
#[test]
fn an_interrupted_write_leaves_the_old_file_whole() {
    let dir = temp_dir("atomic");
    let path = dir.join("0000.obj");
    std::fs::write(&path, b"old contents\n").unwrap();
    let r = sinew::io::write_atomically(&path, |w| {
        use std::io::Write;
        w.write_all(&vec![b'v'; 3 << 20])?; // past the buffer: bytes reach the temporary file
        Err(std::io::Error::other("interrupted"))
    });
    let e = r.unwrap_err();
    assert!(
        e.to_string().starts_with(p(&path)) && e.to_string().contains("interrupted"),
        "{e}"
    );
    assert_eq!(std::fs::read(&path).unwrap(), b"old contents\n");
    let left: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, vec![std::ffi::OsString::from("0000.obj")], "{left:?}");
    // An OBJ frame written for a mesh of another size is refused before anything is written.
    let mesh = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "t.obj").unwrap();
    let e = sinew::io::obj::write_obj(&path, &[Vec3::ZERO], &[], &mesh).unwrap_err();
    assert!(e.to_string().contains("3 vertices with 1 positions"), "{e}");
    assert_eq!(std::fs::read(&path).unwrap(), b"old contents\n");
}

// ---- missing inputs and backend noise (issue 13, point 5) ----

/// A missing input file exits 2 naming the path, from every command that reads one.
#[test]
fn missing_input_files_exit_2_naming_the_path() {
    let dir = temp_dir("missing-inputs");
    let rig = dir.join("no-such-rig.json");
    let gltf = dir.join("no-such-horse.gltf");
    let out = dir.join("out");
    let cases: Vec<Vec<&str>> = vec![
        vec!["deform", p(&rig), "--out", p(&out), "--backend", "cpu"],
        vec!["anchor", p(&rig)],
        vec!["conformance", p(&rig)],
        vec!["fit", p(&gltf), "--out", p(&rig)],
        vec!["compare", p(&gltf), "--clip", "Walk"],
    ];
    for args in cases {
        let o = sinew(&args, &[]);
        let missing = if args[0] == "fit" || args[0] == "compare" {
            &gltf
        } else {
            &rig
        };
        assert_fails(&o, 2, p(missing));
        assert!(!out.exists(), "{args:?} wrote output");
    }
}

/// No command prints Mesa's device-select probe for a Wayland display
/// ("XDG_RUNTIME_DIR is invalid or not set") where there is no Wayland session, while the
/// adapter is still found (`sinew info` lists the llvmpipe adapter the environment pins).
#[test]
fn no_wayland_probe_noise_without_a_wayland_session() {
    let dir = temp_dir("xdg-noise");
    let run = |args: &[&str]| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_sinew"));
        c.args(args)
            .env_remove("WAYLAND_DISPLAY")
            .env_remove("NODEVICE_SELECT")
            .env_remove("MESA_VK_DEVICE_SELECT")
            .env_remove("XDG_RUNTIME_DIR");
        c.output().expect("the sinew binary runs")
    };
    let info = run(&["info"]);
    assert_eq!(info.status.code(), Some(0), "{}", stderr(&info));
    assert!(stdout(&info).contains("adapters ("), "{}", stdout(&info));
    let name = std::env::var("WGPU_ADAPTER_NAME").unwrap_or_default();
    assert!(
        stdout(&info).to_lowercase().contains(&name.to_lowercase()),
        "the adapter {name:?} is still listed:\n{}",
        stdout(&info)
    );
    let rig = example_rig("xdg-noise-rig", |_| {});
    let out = dir.join("frames");
    let deform = run(&["deform", p(&rig), "--out", p(&out), "--backend", "gpu"]);
    assert_eq!(deform.status.code(), Some(0), "{}", stderr(&deform));
    for o in [&info, &deform] {
        assert!(
            !stderr(o).contains("XDG_RUNTIME_DIR") && !stdout(o).contains("XDG_RUNTIME_DIR"),
            "backend noise:\n{}",
            stderr(o)
        );
    }
}

/// A model corrupted by hand is refused with the same error naming the entry on both backends
/// (`Model::validate`, called by `cpu::frame`, the CPU deformer and `gpu::Engine`), never a
/// panic or a read of the wrong vertex.
#[test]
fn a_corrupt_model_is_the_same_named_error_on_the_cpu_and_the_gpu() {
    use sinew::backend::{BackendChoice, Deformer};
    use sinew::gpu::{Engine, GpuContext};
    let ctx = GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    eprintln!("adapter: {}", ctx.summary());
    let creature = sinew::creature::Creature::new(1_000);
    let (model, _) = sinew::anchor::build_model(
        creature.body,
        creature.skin,
        creature.params,
        Default::default(),
    )
    .unwrap();
    assert!(model.contact_steps() > 0, "the creature has contact");
    let v = model.vertex_count() as u32;
    type Corrupt = Box<dyn Fn(&mut sinew::model::Model)>;
    let cases: Vec<(&str, Corrupt)> = vec![
        (
            "model.springs[0].neighbour",
            Box::new(move |m| m.springs[0].neighbour = v),
        ),
        (
            "model.skin.triangles[3]",
            Box::new(move |m| m.skin.triangles[3][1] = v + 7),
        ),
        (
            "model.anchor_weights",
            Box::new(|m| {
                m.anchor_weights.pop();
            }),
        ),
        (
            "model.contact_rest",
            Box::new(|m| {
                m.contact_rest.pop();
            }),
        ),
        (
            "model.contact_params",
            Box::new(|m| m.contact_params.buckets = 3),
        ),
        (
            "model.packed.muscles[0]",
            Box::new(|m| m.packed.muscles[0].slice_count = 1),
        ),
    ];
    for (field, corrupt) in cases {
        let mut bad = model.clone();
        corrupt(&mut bad);
        let message = |choice| match Deformer::new(&bad, choice) {
            Ok(_) => panic!("{field}: {choice:?} took the corrupt model"),
            Err(e) => e.to_string(),
        };
        let cpu = message(BackendChoice::Cpu);
        let gpu = message(BackendChoice::Gpu);
        assert!(cpu.contains(field), "{field}: {cpu}");
        assert_eq!(cpu, gpu, "{field}: the two backends say different things");

        // The same through the bare entry points: `cpu::frame` validates on every call.
        let input = model.frame_input(&sinew::body::Pose::rest(model.body.skeleton.len()));
        let frame = match sinew::cpu::frame(&bad, &input, None) {
            Ok(_) => panic!("{field}: cpu::frame took the corrupt model"),
            Err(e) => e,
        };
        assert_eq!(frame.exit_code(), 2, "{field}: {frame:?}");
        let engine = match Engine::new(&ctx, &bad) {
            Ok(_) => panic!("{field}: Engine::new took the corrupt model"),
            Err(e) => e.to_string(),
        };
        assert_eq!(
            frame.to_string(),
            engine,
            "{field}: cpu::frame vs Engine::new"
        );
        assert_eq!(
            frame.to_string(),
            cpu,
            "{field}: cpu::frame vs the CPU deformer"
        );
    }
}

/// A frame input with the wrong number of transforms (built by hand, or for another body) is
/// the same error naming the field on both backends (`Model::check_input`), never a panic.
#[test]
fn a_wrong_length_frame_input_is_the_same_error_on_the_cpu_and_the_gpu() {
    use sinew::backend::{BackendChoice, Deformer};
    use sinew::gpu::{Engine, GpuContext};
    let ctx = GpuContext::new().unwrap_or_else(|e| panic!("GPU tests need an adapter: {e}"));
    eprintln!("adapter: {}", ctx.summary());
    let creature = sinew::creature::Creature::new(1_000);
    let (model, _) = sinew::anchor::build_model(
        creature.body,
        creature.skin,
        creature.params,
        Default::default(),
    )
    .unwrap();
    let segments = model.body.skeleton.len();
    let rigids = model.body.rigids.len();
    assert!(
        segments > 1 && rigids > 0,
        "{segments} segments, {rigids} rigids"
    );
    let good = model.frame_input(&sinew::body::Pose::rest(segments));
    let mut engine = Engine::new(&ctx, &model).unwrap();
    let mut deformer = Deformer::new(&model, BackendChoice::Cpu).unwrap();

    type Change = Box<dyn Fn(&mut sinew::model::FrameInput)>;
    let cases: Vec<(&str, String, Change)> = vec![
        (
            "frame input: segment_world",
            format!(
                "{} transforms given, the body has {segments} segments",
                segments - 1
            ),
            Box::new(|i| {
                i.segment_world.pop();
            }),
        ),
        (
            "frame input: segment_world",
            format!(
                "{} transforms given, the body has {segments} segments",
                segments + 1
            ),
            Box::new(|i| i.segment_world.push(i.segment_world[0])),
        ),
        (
            "frame input: component_world",
            format!(
                "{} transforms given, the body has {rigids} rigid components",
                rigids - 1
            ),
            Box::new(|i| {
                i.component_world.pop();
            }),
        ),
    ];
    for (field, what, change) in cases {
        let mut input = good.clone();
        change(&mut input);
        let cpu = match sinew::cpu::frame(&model, &input, None) {
            Ok(_) => panic!("{field}: cpu::frame took the input"),
            Err(e) => e,
        };
        assert_eq!(cpu.exit_code(), 2, "{field}: {cpu:?}");
        let cpu = cpu.to_string();
        assert_eq!(cpu, format!("{field}: {what}"));
        let gpu = match engine.frame(&input) {
            Ok(()) => panic!("{field}: the engine took the input"),
            Err(e) => e.to_string(),
        };
        assert_eq!(cpu, gpu, "{field}: cpu::frame vs Engine::frame");
        let deformed = match deformer.frame(&input) {
            Ok(_) => panic!("{field}: the CPU deformer took the input"),
            Err(e) => e.to_string(),
        };
        assert_eq!(cpu, deformed, "{field}: cpu::frame vs the CPU deformer");
    }
    // The good input still deforms, the same on the CPU entry point and the CPU deformer.
    let frame = sinew::cpu::frame(&model, &good, None).expect("CPU frame");
    assert_eq!(frame, deformer.frame(&good).expect("CPU deformer frame"));
    engine
        .frame(&good)
        .expect("GPU frame after the refused inputs");
}
