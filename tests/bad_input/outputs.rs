//! Outputs written whole: a second run refuses to overwrite without `--force` and leaves every
//! byte as it was, and an interrupted write leaves the old file whole with no temporary file.

use glam::Vec3;
use sinew::io::obj::parse_obj;

use crate::support::{assert_fails, example_rig, p, sinew, snapshot, stderr, temp_dir};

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
