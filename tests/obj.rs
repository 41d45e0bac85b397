//! OBJ input and output: the file's own indexing, fan triangulation checked against `tobj`,
//! every error naming file and line, exact write -> read round trips, and seams welded by
//! `Skin`.

use std::path::{Path, PathBuf};

use glam::Vec3;
use sinew::io::obj::{load_obj, parse_obj, write_obj, NO_INDEX};
use sinew::skin::Skin;
use sinew::Error;

/// A fresh, empty directory under the system temp dir, unique to this test and process.
fn temp_dir(test: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("sinew-obj-{test}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The error of parsing `text`, as displayed.
fn parse_err(text: &str) -> String {
    match parse_obj(text.as_bytes(), "m.obj") {
        Err(e @ Error::Input { .. }) => e.to_string(),
        Err(e) => panic!("expected an Input error, got {e}"),
        Ok(_) => panic!("expected an error for:\n{text}"),
    }
}

/// Triangles as position triples, through tobj (`single_index: false`, `triangulate: true`),
/// merging its models in order: the independent reference for our triangulation.
fn tobj_triangles(path: &Path) -> Vec<[[f32; 3]; 3]> {
    let opts = tobj::LoadOptions {
        single_index: false,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj(path, &opts).unwrap();
    let mut out = Vec::new();
    for m in models {
        let p = &m.mesh.positions;
        let at = |i: u32| {
            [
                p[3 * i as usize],
                p[3 * i as usize + 1],
                p[3 * i as usize + 2],
            ]
        };
        for t in m.mesh.indices.chunks(3) {
            out.push([at(t[0]), at(t[1]), at(t[2])]);
        }
    }
    out
}

const MIXED: &str = "\
# two objects, a quad, a pentagon, negative indices, a forward reference
mtllib mats.mtl
o first
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
vt 0 0
vt 1 0
vt 1 1
vt 0 1
vn 0 0 1
usemtl skin
f 1/1/1 2/2/1 3/3/1 4/4/1
o second
v 2 0 0
v 3 0 0
v 3.5 1 0
v 2.5 2 0 # a comment after the numbers
v 1.5 1 0
f -5 -4 -3 -2 -1
g tri
s off
f 1 2 \\
  10
v 9 9 9
v 8 8 8
v 7 7 7
l 1 2
";

#[test]
fn polygons_are_fan_triangulated_like_tobj() {
    let dir = temp_dir("fan");
    let path = write(&dir, "mixed.obj", MIXED);
    let mesh = load_obj(&path).unwrap();
    // The file's own vertices, in order and number, including the unreferenced last two.
    assert_eq!(mesh.positions.len(), 12);
    assert_eq!(mesh.positions[9], Vec3::new(9.0, 9.0, 9.0));
    assert_eq!(mesh.positions[7], Vec3::new(2.5, 2.0, 0.0));
    // Faces as written; triangles as fans from the first corner.
    assert_eq!(mesh.face_count(), 3);
    assert_eq!(
        mesh.face_positions,
        vec![0, 1, 2, 3, 4, 5, 6, 7, 8, 0, 1, 9]
    );
    assert_eq!(
        mesh.triangles,
        vec![
            [0, 1, 2],
            [0, 2, 3],
            [4, 5, 6],
            [4, 6, 7],
            [4, 7, 8],
            [0, 1, 9]
        ]
    );
    assert_eq!(mesh.triangle_faces, vec![0, 0, 1, 1, 1, 2]);
    // Texture coordinates per triangle corner; faces without any get NO_INDEX.
    assert_eq!(mesh.texcoord_indices[0], [0, 1, 2]);
    assert_eq!(mesh.texcoord_indices[1], [0, 2, 3]);
    assert_eq!(mesh.texcoord_indices[2], [NO_INDEX; 3]);
    assert_eq!(mesh.normal_count, 1);
    let kept: Vec<&str> = mesh.statements.iter().map(|s| s.text.as_str()).collect();
    assert_eq!(
        kept,
        [
            "mtllib mats.mtl",
            "o first",
            "usemtl skin",
            "o second",
            "g tri",
            "s off"
        ]
    );
    assert_eq!(mesh.statements[3].before_face, 1);

    // tobj splits objects and renumbers their vertices; through positions, the triangles must be
    // the same ones in the same order. (tobj reads neither comments after numbers nor continued
    // lines, so it gets the same file without them.)
    let plain = MIXED
        .replace(" # a comment after the numbers", "")
        .replace("\\\n  ", "");
    let tobj_path = write(&dir, "plain.obj", &plain);
    assert_eq!(load_obj(&tobj_path).unwrap(), mesh, "the same mesh to us");
    let ours: Vec<[[f32; 3]; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize].to_array()))
        .collect();
    assert_eq!(ours, tobj_triangles(&tobj_path));
}

#[test]
fn a_large_generated_mesh_matches_tobj() {
    // A 40 x 30 grid of quads with random heights and texture coordinates, in several groups.
    let mut rng = sinew::math::SplitMix64(7);
    let (nx, ny) = (41, 31);
    let mut text = String::new();
    for y in 0..ny {
        for x in 0..nx {
            text += &format!(
                "v {} {} {}\nvt {} {}\n",
                x as f32 * 0.1,
                y as f32 * 0.1,
                rng.range(-1.0, 1.0),
                rng.next_f32(),
                rng.next_f32()
            );
        }
    }
    for y in 0..ny - 1 {
        if y % 7 == 0 {
            text += &format!("g band{y}\n");
        }
        for x in 0..nx - 1 {
            let i = 1 + y * nx + x;
            text += &format!(
                "f {i}/{i} {}/{} {}/{} {}/{}\n",
                i + 1,
                i + 1,
                i + 1 + nx,
                i + 1 + nx,
                i + nx,
                i + nx
            );
        }
    }
    let dir = temp_dir("grid");
    let path = write(&dir, "grid.obj", &text);
    let mesh = load_obj(&path).unwrap();
    assert_eq!(mesh.positions.len(), nx * ny);
    assert_eq!(mesh.triangles.len(), 2 * (nx - 1) * (ny - 1));
    let ours: Vec<[[f32; 3]; 3]> = mesh
        .triangles
        .iter()
        .map(|t| t.map(|i| mesh.positions[i as usize].to_array()))
        .collect();
    assert_eq!(ours, tobj_triangles(&path));
    // Position i is the i-th v line, exactly as parsed by Rust (the same parser as tobj's).
    let first_z: f32 = text
        .lines()
        .next()
        .unwrap()
        .split(' ')
        .nth(3)
        .unwrap()
        .parse()
        .unwrap();
    assert_eq!(mesh.positions[0].z, first_z);
}

#[test]
fn write_then_read_gives_back_the_same_mesh() {
    let dir = temp_dir("roundtrip");
    let mesh = load_obj(&write(&dir, "mixed.obj", MIXED)).unwrap();
    // New positions and normals with values that need all of f32's digits.
    let mut rng = sinew::math::SplitMix64(3);
    let positions: Vec<Vec3> = (0..mesh.positions.len())
        .map(|_| rng.in_unit_ball() * 123.456)
        .collect();
    let normals: Vec<Vec3> = (0..mesh.positions.len())
        .map(|_| rng.unit_vector())
        .collect();
    let out = dir.join("out.obj");
    write_obj(&out, &positions, &normals, &mesh).unwrap();
    let back = load_obj(&out).unwrap();
    assert_eq!(back.positions, positions, "positions round-trip exactly");
    assert_eq!(back.normal_count, positions.len());
    assert_eq!(back.texcoords, mesh.texcoords);
    assert_eq!(back.face_offsets, mesh.face_offsets);
    assert_eq!(back.face_positions, mesh.face_positions);
    assert_eq!(back.face_texcoords, mesh.face_texcoords);
    assert_eq!(back.triangles, mesh.triangles);
    assert_eq!(back.statements, mesh.statements);
    // Written as f v/vt/vn with the normal index equal to the vertex index.
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(text.contains("\nf 1/1/1 2/2/2 3/3/3 4/4/4\n"), "{text}");
    assert!(text.contains("\nf 1//1 2//2 10//10\n"), "{text}");
    // Without normals: no vn lines, f v/vt.
    write_obj(&out, &positions, &[], &mesh).unwrap();
    let text = std::fs::read_to_string(&out).unwrap();
    assert!(!text.contains("vn "), "{text}");
    assert!(text.contains("\nf 1/1 2/2 3/3 4/4\n"), "{text}");
    // Only the output file is left: the temporary file was renamed over it.
    let names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    let mut names = names;
    names.sort();
    assert_eq!(names, ["mixed.obj", "out.obj"]);
}

#[test]
fn writing_refuses_wrong_counts_and_reports_io_errors() {
    let mesh = parse_obj(b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "t.obj").unwrap();
    let dir = temp_dir("writeerr");
    let p3 = [Vec3::ZERO; 3];
    assert!(matches!(
        write_obj(&dir.join("a.obj"), &p3[..2], &[], &mesh),
        Err(Error::Runtime(_))
    ));
    assert!(matches!(
        write_obj(&dir.join("a.obj"), &p3, &p3[..1], &mesh),
        Err(Error::Runtime(_))
    ));
    let missing = dir.join("no/such/dir/a.obj");
    match write_obj(&missing, &p3, &p3, &mesh) {
        Err(Error::Io { path, .. }) => assert_eq!(path, missing.display().to_string()),
        other => panic!("{other:?}"),
    }
    // A failed write leaves an existing file as it was.
    let existing = write(&dir, "keep.obj", "old");
    let bad = [Vec3::ZERO; 2];
    assert!(write_obj(&existing, &bad, &[], &mesh).is_err());
    assert_eq!(std::fs::read_to_string(&existing).unwrap(), "old");
}

#[test]
fn seams_are_welded_by_skin() {
    // A cube written face by face, as exporters do for per-face UVs: 24 v lines, 8 places.
    let corners = |f: usize| -> [[f32; 3]; 4] {
        let s = if f.is_multiple_of(2) { -1.0 } else { 1.0 };
        let axis = f / 2;
        let mut quad = [[0.0; 3]; 4];
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let uv = if s > 0.0 {
            [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
        } else {
            [(-1.0, -1.0), (-1.0, 1.0), (1.0, 1.0), (1.0, -1.0)]
        };
        for (k, (a, b)) in uv.iter().enumerate() {
            quad[k][axis] = s;
            quad[k][u] = *a;
            quad[k][v] = *b;
        }
        quad
    };
    let mut text = String::new();
    for f in 0..6 {
        for p in corners(f) {
            text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
        }
        text += "vt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n";
    }
    for f in 0..6 {
        let b = 4 * f + 1;
        text += &format!(
            "f {}/{} {}/{} {}/{} {}/{}\n",
            b,
            b,
            b + 1,
            b + 1,
            b + 2,
            b + 2,
            b + 3,
            b + 3
        );
    }
    let mesh = parse_obj(text.as_bytes(), "cube.obj").unwrap();
    assert_eq!(mesh.positions.len(), 24);
    assert_eq!(mesh.triangles.len(), 12);
    let skin = Skin::new(&mesh.positions, &mesh.triangles);
    assert_eq!(skin.vertex_count(), 8);
    assert_eq!(skin.warnings.welded_vertices, 16);
    // Welded, the cube is closed: every edge has two triangles.
    assert_eq!(skin.warnings.boundary_edges, 0);
    assert_eq!(skin.warnings.non_manifold_edges, 0);
    // Every input vertex maps to a welded vertex at the same place.
    for (i, &w) in skin.source_to_vertex.iter().enumerate() {
        assert_eq!(skin.positions[w as usize], mesh.positions[i]);
    }
    // Closed and consistently wound outward: volume 8 (a 2 x 2 x 2 cube).
    assert!(
        (skin.volume(&skin.positions) - 8.0).abs() < 1e-9,
        "{}",
        skin.volume(&skin.positions)
    );
}

#[test]
fn missing_file_is_a_read_error_naming_it() {
    let p = std::env::temp_dir().join("sinew-obj-definitely-missing.obj");
    match load_obj(&p) {
        Err(e @ Error::Read { .. }) => {
            assert!(e.to_string().starts_with(&p.display().to_string()), "{e}");
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn errors_name_file_and_line() {
    let cases: &[(&str, &str)] = &[
        // malformed numbers
        ("v 0 0 0\nv 1 x 0\nf 1 1 1\n", "m.obj:2: v: \"x\" (number 2) is not a number"),
        ("v 0 0\n", "m.obj:1: v needs at least 3 numbers, found 2"),
        ("v 0 0 0\nvt\n", "m.obj:2: vt needs 1 to 3 numbers, found 0"),
        ("vn 1 0\n", "m.obj:1: vn needs 3 numbers, found 2"),
        // non-finite coordinates
        ("v 0 0 0\n\nv NaN 0 0\n", "m.obj:3: v: number 1 is NaN; coordinates must be finite"),
        ("v 0 inf 0\n", "m.obj:1: v: number 2 is inf; coordinates must be finite"),
        ("v 0 0 1e39\n", "m.obj:1: v: number 3 is 1e39; coordinates must be finite"),
        // faces
        ("v 0 0 0\nv 1 0 0\nf 1 2\n", "m.obj:3: a face needs at least 3 corners, this one has 2"),
        ("v 0 0 0\nf 1 2 x\n", "m.obj:2: face corner 3 \"x\": vertex index \"x\" is not an integer"),
        ("v 0 0 0\nf 0 1 1\n", "m.obj:2: face corner 1 \"0\": vertex index 0: OBJ indices start at 1"),
        ("v 0 0 0\nf 1 1 -2\n", "m.obj:2: face corner 3 \"-2\": relative vertex index -2 reaches before the first one (1 read so far)"),
        ("v 0 0 0\nf 1/1/1/1 1 1\n", "m.obj:2: face corner 1 \"1/1/1/1\": too many '/'-separated indices"),
        ("v 0 0 0\nf /1 1 1\n", "m.obj:2: face corner 1 \"/1\": the vertex index is missing"),
        // references to things that do not exist, checked once the whole file is read
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\n# c\nf 1 2 3\nf 1 2 4\n", "m.obj:6: face corner 3 refers to vertex 4, but the file has 3 vertices (v lines)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n", "m.obj:5: face corner 2 refers to texture coordinate 2, but the file has 1 texture coordinates (vt lines)"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", "m.obj:4: face corner 1 refers to normal 1, but the file has 0 normals (vn lines)"),
        // a continued line reports its first physical line
        ("v 0 0 0\nv 1 \\\n 0 q\n", "m.obj:2: v: \"q\" (number 3) is not a number"),
        // no faces at all
        ("v 0 0 0\nv 1 0 0\nl 1 2\n", "m.obj: no faces (f lines)"),
        ("", "m.obj: no faces (f lines)"),
    ];
    for (text, expected) in cases {
        let e = parse_err(text);
        assert!(
            e.starts_with(expected),
            "for {text:?}:\n  got      {e}\n  expected {expected}..."
        );
    }
}

#[test]
fn errors_through_the_file_name_the_path() {
    let dir = temp_dir("path");
    let p = write(&dir, "bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n");
    let e = load_obj(&p).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!(
            "{}:4: face corner 3 refers to vertex 5",
            p.display()
        )),
        "{e}"
    );
}

#[test]
fn crlf_line_ends_and_forward_references_are_read() {
    let mesh = parse_obj(b"f 1 2 3\r\nv 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\n", "crlf.obj").unwrap();
    assert_eq!(mesh.triangles, vec![[0, 1, 2]]);
    assert_eq!(mesh.positions[1], Vec3::X);
}
