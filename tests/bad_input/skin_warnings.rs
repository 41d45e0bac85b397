//! Skin defects handled with a warning instead of refused: defect counts (duplicate, degenerate,
//! non-manifold, boundary, isolated, parts) and far vertices against an analytic distance.

use glam::Vec3;
use serde_json::{json, Value};
use sinew::io::obj::{load_obj, parse_obj};

use crate::support::{p, sinew, stderr, stdout, temp_dir};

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
