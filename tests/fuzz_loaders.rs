//! Property-based fuzzing of the two loaders users feed by hand: OBJ meshes (`io::obj`) and rig
//! files (`rig`).
//!
//! The property is the loaders' contract (issue 7): whatever the bytes, the result is `Ok` or a
//! clean `Error` — an `Input` or `Io` error whose text is not empty and names the file — never a
//! panic, a hang or a value that blows up later. Inputs are random bytes and, more usefully,
//! valid files broken a little: truncated, with flipped bytes, deleted or repeated lines,
//! numbers replaced by NaN, infinities or huge values, keys renamed or removed, values of the
//! wrong type. A rig that still loads is carried on through anchoring and one CPU frame, whose
//! positions must be finite: a file the loader accepts must not poison the deformation.
//!
//! Every crasher found is kept below as a named regression test.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use serde_json::Value;
use sinew::io::obj::parse_obj;
use sinew::rig::{build_rig, parse_rig};
use sinew::Error;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/rig")
}

fn read(name: &str) -> String {
    std::fs::read_to_string(data_dir().join(name)).unwrap()
}

/// A fresh directory holding the example rig's meshes, for one test.
fn rig_dir(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("sinew-fuzz-{}-{test}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for f in ["skin.obj", "foot.obj"] {
        std::fs::copy(data_dir().join(f), dir.join(f)).unwrap();
    }
    dir
}

/// A generated OBJ that uses every feature the reader knows: `vt`, `vn`, quads, `v/vt/vn`,
/// `v//vn`, negative indices, groups, materials, comments and a continued line.
fn generated_obj() -> String {
    let (rings, sectors) = (5, 8);
    let mut s = String::from("# generated\nmtllib m.mtl\no sphere\n");
    for r in 0..=rings {
        let phi = std::f32::consts::PI * r as f32 / rings as f32;
        for k in 0..sectors {
            let th = std::f32::consts::TAU * k as f32 / sectors as f32;
            let (x, y, z) = (phi.sin() * th.cos(), phi.cos(), phi.sin() * th.sin());
            s += &format!(
                "v {x} {y} {z}\nvt {} {}\nvn {x} {y} {z}\n",
                k as f32 / 8.0,
                r as f32 / 5.0
            );
        }
    }
    s += "g body\nusemtl skin\ns 1\n";
    let id = |r: usize, k: usize| r * sectors + k % sectors + 1;
    for r in 0..rings {
        for k in 0..sectors {
            let (a, b, c, d) = (id(r, k), id(r, k + 1), id(r + 1, k + 1), id(r + 1, k));
            if r % 2 == 0 {
                s += &format!("f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c} {d}/{d}/{d}\n");
            } else {
                s += &format!("f {a}//{a} {b}//{b} \\\n {c}//{c}\nf {a} {c} {d}\n");
            }
        }
    }
    s += "f -1 -2 -3\n";
    s
}

/// The values a number is replaced with: non-finite, huge, tiny, negative, zero, not a number.
const NUMBERS: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e39",
    "-1e39",
    "3.4e38",
    "-3.4e38",
    "1e-45",
    "0",
    "-0",
    "-1",
    "1e300",
    "99999999999999999999",
    "4294967296",
    "2147483648",
    "-9223372036854775808",
    "",
    "1.5",
    "x",
    "0x10",
    "1e",
    ".",
    "-",
];

/// One small edit of a file's text.
#[derive(Clone, Debug)]
enum Edit {
    Truncate(usize),
    FlipByte(usize, u8),
    InsertByte(usize, u8),
    DeleteLine(usize),
    DuplicateLine(usize),
    SwapLines(usize, usize),
    ReplaceNumber(usize, usize),
    RenameWord(usize, u8),
}

fn edit() -> impl Strategy<Value = Edit> {
    let i = any::<usize>();
    prop_oneof![
        i.prop_map(Edit::Truncate),
        (i, any::<u8>()).prop_map(|(p, b)| Edit::FlipByte(p, b)),
        (i, any::<u8>()).prop_map(|(p, b)| Edit::InsertByte(p, b)),
        i.prop_map(Edit::DeleteLine),
        i.prop_map(Edit::DuplicateLine),
        (i, i).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        (i, 0..NUMBERS.len()).prop_map(|(a, b)| Edit::ReplaceNumber(a, b)),
        (i, any::<u8>()).prop_map(|(a, b)| Edit::RenameWord(a, b)),
    ]
}

/// Byte ranges of the numbers (and of the words) in `text`.
fn tokens(text: &[u8], number: bool) -> Vec<(usize, usize)> {
    let is = |b: u8| {
        if number {
            b.is_ascii_digit() || b == b'.' || b == b'-' || b == b'e' || b == b'+'
        } else {
            b.is_ascii_alphabetic() || b == b'_'
        }
    };
    let mut out = Vec::new();
    let mut start = None;
    for (i, &b) in text.iter().chain([b' '].iter()).enumerate() {
        match (start, is(b)) {
            (None, true) => start = Some(i),
            (Some(s), false) => {
                if !number || text[s..i].iter().any(u8::is_ascii_digit) {
                    out.push((s, i));
                }
                start = None;
            }
            _ => {}
        }
    }
    out
}

fn apply(text: &[u8], edit: &Edit) -> Vec<u8> {
    let mut t = text.to_vec();
    let n = t.len().max(1);
    let lines = || -> Vec<Vec<u8>> { text.split(|&b| b == b'\n').map(<[u8]>::to_vec).collect() };
    match *edit {
        Edit::Truncate(p) => t.truncate(p % n),
        Edit::FlipByte(p, b) if !t.is_empty() => t[p % n] ^= b.max(1),
        Edit::FlipByte(..) => {}
        Edit::InsertByte(p, b) => t.insert(p % (t.len() + 1), b),
        Edit::DeleteLine(l) => {
            let mut ls = lines();
            ls.remove(l % ls.len());
            t = ls.join(&b'\n');
        }
        Edit::DuplicateLine(l) => {
            let mut ls = lines();
            let k = l % ls.len();
            ls.insert(k, ls[k].clone());
            t = ls.join(&b'\n');
        }
        Edit::SwapLines(a, b) => {
            let mut ls = lines();
            let len = ls.len();
            ls.swap(a % len, b % len);
            t = ls.join(&b'\n');
        }
        Edit::ReplaceNumber(k, v) => {
            let toks = tokens(text, true);
            if let Some(&(s, e)) = toks.get(k % toks.len().max(1)) {
                t.splice(s..e, NUMBERS[v].bytes());
            }
        }
        Edit::RenameWord(k, b) => {
            let toks = tokens(text, false);
            if let Some(&(s, e)) = toks.get(k % toks.len().max(1)) {
                // Change one letter, or append one: "radii" -> "radiu", "radiix".
                let at = s + (b as usize) % (e - s + 1);
                let c = b'a' + b % 26;
                if at == e {
                    t.insert(e, c);
                } else {
                    t[at] = c;
                }
            }
        }
    }
    t
}

fn apply_all(text: &[u8], edits: &[Edit]) -> Vec<u8> {
    edits.iter().fold(text.to_vec(), |t, e| apply(&t, e))
}

/// The loaders' contract for one result: `Ok`, or an `Input`/`Io` error naming `file`.
fn clean<T>(r: sinew::Result<T>, file: &str) -> Result<Option<T>, TestCaseError> {
    match r {
        Ok(v) => Ok(Some(v)),
        Err(e) => {
            let text = e.to_string();
            prop_assert!(
                matches!(e, Error::Input { .. } | Error::Read { .. }),
                "not an input error: {e:?}"
            );
            prop_assert!(!text.trim().is_empty());
            prop_assert!(
                text.contains(file),
                "the error does not name {file}: {text}"
            );
            Ok(None)
        }
    }
}

fn check_obj(bytes: &[u8]) -> Result<(), TestCaseError> {
    if let Some(mesh) = clean(parse_obj(bytes, "fuzz.obj"), "fuzz.obj")? {
        // What the reader accepts is usable: references in range, coordinates finite, and a
        // skin can be built from it.
        let n = mesh.positions.len() as u32;
        prop_assert!(mesh.triangles.iter().flatten().all(|&i| i < n));
        prop_assert!(mesh.positions.iter().all(|p| p.is_finite()));
        prop_assert!(!mesh.triangles.is_empty());
        let skin = sinew::skin::Skin::new(&mesh.positions, &mesh.triangles);
        prop_assert!(skin.source_to_vertex.len() == mesh.positions.len());
    }
    Ok(())
}

/// Parses and builds a rig from `text` as `dir/rig.json`; when it loads, anchors it and runs one
/// CPU frame of its animation, whose positions must be finite.
fn check_rig(text: &[u8], dir: &Path) -> Result<(), TestCaseError> {
    let text = String::from_utf8_lossy(text);
    let path = dir.join("rig.json");
    let Some(source) = clean(parse_rig(&text, &path.display().to_string()), "rig.json")? else {
        return Ok(());
    };
    let Some(rig) = clean(build_rig(source, &path), "rig.json")? else {
        return Ok(());
    };
    check_deforms(&rig)
}

fn check_deforms(rig: &sinew::rig::Rig) -> Result<(), TestCaseError> {
    let rig_skin = rig.skin();
    let rig_options = rig.build_options(&rig_skin);
    let (model, _) = match sinew::anchor::build_model(
        rig.body.clone(),
        rig_skin,
        rig.params.clone(),
        rig_options,
    ) {
        Ok(m) => m,
        Err(e) => {
            // Not a loader error, but still a clean one.
            prop_assert!(!e.to_string().trim().is_empty());
            return Ok(());
        }
    };
    let segments = model.body.skeleton.len();
    let last = rig.animation.frame_count().saturating_sub(1).min(1000);
    for k in [0, last] {
        let input = model.frame_input(&rig.animation.sample_frame(segments, k));
        // A few iterations are enough to show a NaN; a mutated count must not make this slow.
        let out = sinew::cpu::frame(&model, &input, Some(model.params.iterations.min(8)))
            .map_err(|e| TestCaseError::fail(format!("frame {k}: built model refused: {e}")))?;
        let bad = out
            .positions
            .iter()
            .position(|p| !p.iter().all(|x| x.is_finite()));
        prop_assert!(bad.is_none(), "frame {k}: vertex {bad:?} is not finite");
    }
    Ok(())
}

/// A structural edit of the rig's JSON: at a random place, remove a key, rename it, or replace a
/// value by one of the wrong type or an out-of-range number.
#[derive(Clone, Debug)]
enum JsonEdit {
    Remove(usize),
    Rename(usize),
    Replace(usize, usize),
}

fn json_edit() -> impl Strategy<Value = JsonEdit> {
    let i = any::<usize>();
    prop_oneof![
        i.prop_map(JsonEdit::Remove),
        i.prop_map(JsonEdit::Rename),
        (i, 0..16usize).prop_map(|(a, b)| JsonEdit::Replace(a, b)),
    ]
}

fn replacement(k: usize) -> Value {
    use serde_json::json;
    [
        json!(null),
        json!(true),
        json!(-1),
        json!(0),
        json!(1e39),
        json!(-1e39),
        json!(3.0e38),
        json!(1e-40),
        json!(u64::MAX),
        json!(4294967296u64),
        json!("text"),
        json!([]),
        json!({}),
        json!([0, 0]),
        json!([1e30, 1e30, 1e30]),
        json!([[1, 1]]),
    ][k % 16]
        .clone()
}

/// Every value in `v`, depth first, as a JSON pointer.
fn pointers(v: &Value, at: String, out: &mut Vec<String>) {
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                let p = format!("{at}/{}", k.replace('~', "~0").replace('/', "~1"));
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                let p = format!("{at}/{i}");
                out.push(p.clone());
                pointers(x, p, out);
            }
        }
        _ => {}
    }
}

fn apply_json(v: &mut Value, e: &JsonEdit) {
    let mut all = Vec::new();
    pointers(v, String::new(), &mut all);
    let pick = |i: usize| all[i % all.len()].clone();
    let (i, replace) = match *e {
        JsonEdit::Remove(i) | JsonEdit::Rename(i) => (i, None),
        JsonEdit::Replace(i, k) => (i, Some(replacement(k))),
    };
    let p = pick(i);
    let (parent, last) = p.rsplit_once('/').expect("pointers start with /");
    if let Some(new) = replace {
        *v.pointer_mut(&p).expect("listed") = new;
        return;
    }
    let key = last.replace("~1", "/").replace("~0", "~");
    match v.pointer_mut(parent).expect("listed") {
        Value::Object(m) => {
            let x = m.remove(&key).expect("listed");
            if matches!(e, JsonEdit::Rename(_)) {
                m.insert(format!("{key}s"), x);
            }
        }
        Value::Array(a) => {
            a.remove(key.parse::<usize>().expect("an index"));
        }
        _ => unreachable!(),
    }
}

fn config(cases: u32) -> ProptestConfig {
    // A fixed seed keeps CI deterministic; PROPTEST_RNG_SEED=<n> explores other cases and
    // PROPTEST_CASES=<n> sets their number.
    let seeded = std::env::var_os("PROPTEST_RNG_SEED").is_some();
    let base = ProptestConfig::default();
    ProptestConfig {
        cases: if std::env::var_os("PROPTEST_CASES").is_some() {
            base.cases
        } else {
            cases
        },
        rng_seed: if seeded {
            base.rng_seed
        } else {
            proptest::test_runner::RngSeed::Fixed(0x5EED_0007)
        },
        // Shrunk crashers are copied into the named tests below; no files are written.
        failure_persistence: None,
        ..base
    }
}

proptest! {
    #![proptest_config(config(3000))]

    #[test]
    fn random_bytes_are_not_an_obj(bytes in proptest::collection::vec(any::<u8>(), 0..400)) {
        check_obj(&bytes)?;
    }

    #[test]
    fn random_obj_like_lines(lines in proptest::collection::vec(
        (prop_oneof![Just("v"), Just("vt"), Just("vn"), Just("f"), Just("o"), Just("#"), Just("l")],
         proptest::collection::vec(prop_oneof![
            (-5i64..12).prop_map(|i| i.to_string()),
            (-5i64..12, -3i64..4).prop_map(|(a, b)| format!("{a}/{b}")),
            (-5i64..12, -3i64..4).prop_map(|(a, b)| format!("{a}//{b}")),
            (0..NUMBERS.len()).prop_map(|k| NUMBERS[k].to_string()),
            any::<f32>().prop_map(|x| x.to_string()),
         ], 0..6)),
        0..30)) {
        let text: String = lines.iter().map(|(k, w)| format!("{k} {}\n", w.join(" "))).collect();
        check_obj(text.as_bytes())?;
    }
}

proptest! {
    #![proptest_config(config(1500))]

    #[test]
    fn mutated_skin_obj(edits in proptest::collection::vec(edit(), 1..5)) {
        check_obj(&apply_all(read("skin.obj").as_bytes(), &edits))?;
    }

    #[test]
    fn mutated_foot_obj(edits in proptest::collection::vec(edit(), 1..5)) {
        check_obj(&apply_all(read("foot.obj").as_bytes(), &edits))?;
    }

    #[test]
    fn mutated_generated_obj(edits in proptest::collection::vec(edit(), 1..5)) {
        check_obj(&apply_all(generated_obj().as_bytes(), &edits))?;
    }

    #[test]
    fn random_bytes_are_not_a_rig(bytes in proptest::collection::vec(any::<u8>(), 0..300)) {
        check_rig(&bytes, &rig_dir("random"))?;
    }
}

proptest! {
    #![proptest_config(config(600))]

    #[test]
    fn textually_mutated_rig(edits in proptest::collection::vec(edit(), 1..4)) {
        let dir = rig_dir("text");
        check_rig(&apply_all(read("example.json").as_bytes(), &edits), &dir)?;
    }

    #[test]
    fn structurally_mutated_rig(edits in proptest::collection::vec(json_edit(), 1..4)) {
        let mut v: Value = serde_json::from_str(&read("example.json")).unwrap();
        for e in &edits {
            apply_json(&mut v, e);
        }
        let dir = rig_dir("json");
        check_rig(serde_json::to_string_pretty(&v).unwrap().as_bytes(), &dir)?;
    }

    /// The same with the extensions on (anchors blended across seams, softened seams), so
    /// that their fields are mutated too and blended anchors are deformed.
    #[test]
    fn structurally_mutated_rig_with_extensions(edits in proptest::collection::vec(json_edit(), 1..4)) {
        let mut v: Value = serde_json::from_str(&read("example.json")).unwrap();
        v["skin_params"]["blend_band"] = serde_json::json!(0.1);
        v["skin_params"]["seam_band"] = serde_json::json!(0.05);
        for e in &edits {
            apply_json(&mut v, e);
        }
        let dir = rig_dir("json-ext");
        check_rig(serde_json::to_string_pretty(&v).unwrap().as_bytes(), &dir)?;
    }

    /// The rig's mesh bone replaced by a broken OBJ: the error names the rig item too.
    #[test]
    fn rig_with_a_mutated_mesh_bone(edits in proptest::collection::vec(edit(), 1..5)) {
        let dir = rig_dir("meshbone");
        std::fs::write(dir.join("foot.obj"), apply_all(read("foot.obj").as_bytes(), &edits)).unwrap();
        check_rig(read("example.json").as_bytes(), &dir)?;
    }

    /// The rig's skin replaced by a broken OBJ: refused naming the rig item, or deformed finitely.
    #[test]
    fn rig_with_a_mutated_skin(edits in proptest::collection::vec(edit(), 1..4)) {
        let dir = rig_dir("skin");
        std::fs::write(dir.join("skin.obj"), apply_all(read("skin.obj").as_bytes(), &edits)).unwrap();
        check_rig(read("example.json").as_bytes(), &dir)?;
    }
}

/// The real horse's rig as `sinew fit` writes it (glTF skin and clip, `bones_by_weights`,
/// `blend_band`), as JSON with the glTF path made absolute, fitted once.
fn fitted_horse_rig() -> &'static Value {
    static RIG: OnceLock<Value> = OnceLock::new();
    RIG.get_or_init(|| {
        let gltf = sinew::assets::path("horse/Horse.gltf");
        let gltf = std::fs::canonicalize(gltf).expect("the horse data");
        let dir = rig_dir("fit");
        let out = dir.join("horse.rig.json");
        sinew::fit::fit_gltf(&gltf, Some("Gallop"), &out).unwrap();
        let mut v: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
        let g = serde_json::json!(gltf.display().to_string());
        v["skin"]["gltf"] = g.clone();
        v["animation"]["gltf"] = g;
        v
    })
}

proptest! {
    #![proptest_config(config(150))]

    /// The fitted horse rig, structurally mutated: its glTF skin with weights picks the bones
    /// (`bones_by_weights`), its anchors blend, and its clip is sampled; a rig that loads must
    /// deform finitely.
    #[test]
    fn structurally_mutated_fitted_rig(edits in proptest::collection::vec(json_edit(), 1..4)) {
        sinew::require_assets!(Ok(()));
        let mut v = fitted_horse_rig().clone();
        for e in &edits {
            apply_json(&mut v, e);
        }
        let dir = rig_dir("json-fitted");
        check_rig(serde_json::to_string(&v).unwrap().as_bytes(), &dir)?;
    }
}

/// Loads the example rig from `dir` (which `rig_dir` filled) and returns the error text.
fn example_error(dir: &Path) -> String {
    let path = dir.join("rig.json");
    std::fs::write(&path, read("example.json")).unwrap();
    match sinew::rig::load_rig(&path) {
        Err(e @ Error::Input { .. }) => e.to_string(),
        Err(e) => panic!("not an input error: {e}"),
        Ok(_) => panic!("loaded"),
    }
}

// ---- crashers found by the properties above, kept as regression tests ----

/// Found by `rig_with_a_mutated_mesh_bone`: a mesh-bone vertex at 3.4e38 (finite) loaded, and
/// the bone's box diagonal overflowed f32, so its half-extent became infinite and every skin
/// vertex anchored to it came out NaN. Now refused, naming the rig item and the vertex.
#[test]
fn crasher_mesh_bone_vertex_near_f32_max() {
    let dir = rig_dir("crash-meshbone");
    let foot = read("foot.obj").replacen("v 1 -1 -1", "v 3.4e38 -1 -1", 1);
    std::fs::write(dir.join("foot.obj"), foot).unwrap();
    let e = example_error(&dir);
    assert!(
        e.contains("rig.json: bones[2].mesh.obj: vertex 2 is at"),
        "{e}"
    );
    assert!(e.contains("beyond ±1e15"), "{e}");
}

/// Found by `structurally_mutated_rig`: an ellipsoid radius of 1e-40 (positive, but a subnormal)
/// passed validation; its inverse overflowed f32 and the skin anchored to it came out NaN.
#[test]
fn crasher_subnormal_ellipsoid_radius() {
    let dir = rig_dir("crash-radius");
    let mut v: Value = serde_json::from_str(&read("example.json")).unwrap();
    v["bones"][1]["ellipsoid"]["radii"][0] = serde_json::json!(1e-40);
    let path = dir.join("rig.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let e = sinew::rig::load_rig(&path).unwrap_err().to_string();
    assert!(
        e.contains(
            "rig.json: bones[1].ellipsoid.radii: radius 0 is 1e-40; radii must be at least 1e-15"
        ),
        "{e}"
    );
}

/// Found by `structurally_mutated_rig`: `edge_stiffness` 3e38 loaded; relaxation's weighted sums
/// overflowed f32 and every vertex came out NaN.
#[test]
fn crasher_huge_edge_stiffness() {
    let dir = rig_dir("crash-stiffness");
    let mut v: Value = serde_json::from_str(&read("example.json")).unwrap();
    v["skin_params"]["edge_stiffness"] = serde_json::json!(3e38);
    let path = dir.join("rig.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let e = sinew::rig::load_rig(&path).unwrap_err().to_string();
    assert!(
        e.contains("rig.json: skin_params.edge_stiffness: 3e38; stiffnesses must be at most 1e15"),
        "{e}"
    );
}

/// Found by `textually_mutated_rig`: `volume_exponent` 1e20 loaded; at the first bent pose
/// `(L0/L)^(γ/2)` overflowed and the muscle's skin came out infinite.
#[test]
fn crasher_keys_a_subnormal_time_apart() {
    // Found with PROPTEST_RNG_SEED=3: keys at 0 s and 1e-40 s made the smooth interpolation's
    // first velocity infinite (1 / 1e-40 overflows f32), and infinity times the zero Hermite
    // weight at the key is NaN.
    let dir = rig_dir("crasher-key-time");
    let mut v: Value = serde_json::from_str(&read("example.json")).unwrap();
    v["animation"]["keys"][1]["time"] = serde_json::json!(1e-40);
    let path = dir.join("rig.json");
    std::fs::write(&path, serde_json::to_string_pretty(&v).unwrap()).unwrap();
    let rig = sinew::rig::load_rig(&path).unwrap();
    check_deforms(&rig).unwrap();
}

#[test]
fn crasher_huge_volume_exponent() {
    let dir = rig_dir("crash-gamma");
    let mut v: Value = serde_json::from_str(&read("example.json")).unwrap();
    v["muscles"][0]["volume_exponent"] = serde_json::json!(1e20);
    let path = dir.join("rig.json");
    std::fs::write(&path, v.to_string()).unwrap();
    let e = sinew::rig::load_rig(&path).unwrap_err().to_string();
    assert!(
        e.contains("rig.json: muscles[0].volume_exponent: 1e20; it must be at most 10"),
        "{e}"
    );
}
