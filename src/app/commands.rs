//! `sinew demo`, `sinew deform` and `sinew anchor`: load (or generate), anchor, then run the
//! frame loop of `job`.

use std::path::{Path, PathBuf};

use crate::anchor::{build_model, AnchorReport, BuildOptions};
use crate::creature::Creature;
use crate::error::{Error, Result};
use crate::io::obj::ObjMesh;
use crate::io::write_atomic;
use crate::rig::load_rig;
use crate::skin::Skin;

use super::job::{parse_frames, Job};
use super::OutputFormat;
use crate::backend::BackendChoice;

/// `sinew demo`: the built-in creature through its trot.
pub fn demo(
    out: PathBuf,
    frames: Option<usize>,
    resolution: usize,
    backend: BackendChoice,
    force: bool,
) -> Result<()> {
    let started = std::time::Instant::now();
    let creature = Creature::try_new(resolution)?;
    let mesh = ObjMesh::from_triangles(
        creature.skin.positions.clone(),
        creature.skin.triangles.clone(),
    );
    let animation = creature.animation.clone();
    let (model, anchoring) = build_model(
        creature.body,
        creature.skin,
        creature.params,
        BuildOptions::default(),
    )?;
    eprintln!(
        "sinew: built-in creature, {} skin vertices, {} components, anchored in {:.2} s",
        model.vertex_count(),
        model.body.component_count(),
        started.elapsed().as_secs_f64()
    );
    let count = frames.unwrap_or_else(|| animation.frame_count());
    let job = Job {
        model: &model,
        animation: &animation,
        mesh: &mesh,
        anchoring: &anchoring,
        frames: 0..count,
        out: out.clone(),
        format: OutputFormat::Gltf,
        also_obj: true,
        render: true,
        report: None,
        backend,
        force,
        warnings: &[],
        attachments: &[],
        gltf_surface: None,
        batch: 1,
    };
    let report = super::job::run(&job)?;
    print_summary(&report, &out);
    Ok(())
}

/// The line `demo` and `deform` end with: how many frames went where, and the largest volume
/// change among them.
fn print_summary(report: &super::job::RunReport, out: &Path) {
    let worst = report
        .frames
        .iter()
        .map(|f| f.stats.volume_change.abs())
        .fold(0.0, f64::max);
    eprintln!(
        "sinew: wrote {} frames to {} (largest volume change {:.2} %)",
        report.frames.len(),
        out.display(),
        100.0 * worst
    );
}

/// `sinew deform RIG`.
pub fn deform(args: &super::DeformArgs) -> Result<()> {
    let rig_path = args.rig.as_path();
    let out = args.out.clone();
    let rig = load_rig(rig_path)?;
    let skin = rig.skin();
    let warnings = print_warnings(rig_path, &rig, &skin);
    let range = parse_frames(args.frames.as_deref(), rig.animation.frame_count())?;
    let options = rig.build_options(&skin);
    let (model, anchoring) = build_model(rig.body.clone(), skin, rig.params.clone(), options)?;
    let job = Job {
        model: &model,
        animation: &rig.animation,
        mesh: &rig.skin_mesh,
        anchoring: &anchoring,
        frames: range,
        out: out.clone(),
        format: args.format,
        also_obj: false,
        render: args.render,
        report: args.output.report.clone(),
        backend: args.backend,
        force: args.output.overwrite.force,
        warnings: &warnings,
        attachments: &rig.attachments,
        batch: args.batch as usize,
        gltf_surface: rig.gltf_surface.as_ref(),
    };
    let report = super::job::run(&job)?;
    print_summary(&report, &out);
    Ok(())
}

/// `sinew anchor RIG`: the anchoring table on stdout and, when asked, as JSON.
pub fn anchor(rig_path: &Path, report: Option<&Path>, force: bool) -> Result<AnchorReport> {
    let rig = load_rig(rig_path)?;
    let started = std::time::Instant::now();
    let skin = rig.skin();
    print_warnings(rig_path, &rig, &skin);
    let options = rig.build_options(&skin);
    let (_, r) = build_model(rig.body.clone(), skin, rig.params.clone(), options)?;
    println!(
        "{} skin vertices anchored in {:.3} s",
        r.vertices,
        started.elapsed().as_secs_f64()
    );
    println!(
        "{:<28} {:<9} {:>9} {:>13}",
        "component", "kind", "vertices", "max distance"
    );
    for c in &r.components {
        println!(
            "{:<28} {:<9} {:>9} {:>13.6}",
            c.name,
            c.kind.as_str(),
            c.vertices,
            c.max_distance
        );
    }
    println!(
        "Newton failures: {}; re-anchored off ill-conditioned muscles: {}; far vertices: {}; blended across seams: {}",
        r.failures.len(),
        r.reanchored.len(),
        r.far.count,
        r.blended
    );
    if r.far.count > 0 {
        println!(
            "{} vertices lie farther than {:.6} (a tenth of the skin's extent) from every component; the worst, vertex {}, is {:.6} away: add anatomy under that part of the skin",
            r.far.count,
            r.far.threshold,
            r.far.worst_vertex.map_or("?".to_string(), |v| v.to_string()),
            r.far.worst_distance
        );
    }
    for f in &r.failures {
        println!(
            "vertex {}: Newton did not converge in muscle {} (residual {:.3e}); anchored to {}",
            f.vertex, r.components[f.component].name, f.error, f.fallback
        );
    }
    if let Some(path) = report {
        let text =
            serde_json::to_string_pretty(&r).map_err(|e| Error::Runtime(format!("report: {e}")))?;
        write_atomic(path, text.as_bytes(), force)?;
    }
    Ok(r)
}

/// Everything the loaders noticed and handled rather than refused, printed on stderr (one
/// `sinew: warning:` line each, naming the rig) so that nothing is deformed silently, and
/// returned for the report: the rig's own warnings (a glTF's, `Rig::warnings`) and the skin's
/// (`skin_notes`).
pub fn print_warnings(rig_path: &Path, rig: &crate::rig::Rig, skin: &Skin) -> Vec<String> {
    let mut lines = rig.warnings.clone();
    if let Some(notes) = skin_notes(skin) {
        lines.push(format!("skin: {notes}"));
    }
    for line in &lines {
        eprintln!("sinew: warning: {}: {line}", rig_path.display());
    }
    lines
}

/// What `Skin::new` handled rather than refused: dropped triangles, holes, non-manifold edges,
/// loose vertices and parts, in one line (`None` when there is nothing to say).
pub fn skin_notes(skin: &Skin) -> Option<String> {
    let w = &skin.warnings;
    let parts = skin_parts(skin);
    let mut notes = Vec::new();
    for (n, what) in [
        (
            w.degenerate_triangles,
            "degenerate triangles dropped (two corners at one place, or zero area)",
        ),
        (w.duplicate_triangles, "duplicate triangles dropped"),
        (
            w.non_manifold_edges,
            "non-manifold edges (shared by more than two triangles)",
        ),
        (
            w.boundary_edges,
            "boundary edges (the skin has holes; volumes are approximate)",
        ),
        (
            w.isolated_vertices,
            "isolated vertices (in no triangle: they follow their anchor only)",
        ),
    ] {
        if n > 0 {
            notes.push(format!("{n} {what}"));
        }
    }
    if parts > 1 {
        notes.push(format!("{parts} separate parts (no spring joins them)"));
    }
    (!notes.is_empty()).then(|| notes.join("; "))
}

/// Connected parts of the skin's triangles (isolated vertices not counted), by union-find.
fn skin_parts(skin: &Skin) -> usize {
    let n = skin.vertex_count();
    let mut parent: Vec<u32> = (0..n as u32).collect();
    fn root(parent: &mut [u32], mut i: u32) -> u32 {
        while parent[i as usize] != i {
            parent[i as usize] = parent[parent[i as usize] as usize];
            i = parent[i as usize];
        }
        i
    }
    for t in &skin.triangles {
        for e in 1..3 {
            let (a, b) = (root(&mut parent, t[0]), root(&mut parent, t[e]));
            parent[a as usize] = b;
        }
    }
    let mut used = vec![false; n];
    for &v in skin.triangles.iter().flatten() {
        used[v as usize] = true;
    }
    (0..n as u32)
        .filter(|&i| used[i as usize] && root(&mut parent, i) == i)
        .count()
}
