//! Bad command lines: usage errors and input files that are not there exit 2 with a message
//! saying what is wrong, and write nothing.

use crate::support::{assert_fails, example_rig, p, sinew, temp_dir};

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
