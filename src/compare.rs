//! sinew against the two baselines on a rigged glTF clip: linear blend skinning (LBS, what
//! every glTF viewer does: [`crate::import::lbs`]) and dual-quaternion skinning (DQS:
//! [`crate::import::dqs`]), on the same welded skin at the same pose.
//!
//! Per frame and deformer ([`Measures`]), as SPEC §10 defines them:
//! - `volume_change`: the enclosed volume's change from the bind pose, a fraction;
//! - `crossings`: edge–triangle crossings beyond those the bind pose already has
//!   ([`crate::quality::crossings_beyond`]);
//! - `self_intersections`: intersecting triangle pairs sharing no vertex, all of them
//!   ([`crate::quality::self_intersecting_pairs`]);
//! - `strain_mean`, `strain_max`: edge strain `|l / r − 1|` over the skin's springs.
//!
//! Frame `k` of `N` is the clip at `t = k / N × T`, `T` its last key time. The "worst" frame of
//! a deformer is the one with its largest `|volume_change|` ([`worst_frame`]).

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::backend::{BackendChoice, Deformer};
use crate::body::Pose;
use crate::error::{Error, Result};
use crate::import::gltf::GltfAsset;
use crate::model::Model;
use crate::quality::Crossing;

/// The three deformers compared.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// sinew itself: virtual anchors on the anatomy, then the relaxed skin springs.
    Sinew,
    /// Linear blend skinning with the glTF's own joint weights (`import::lbs`).
    Lbs,
    /// Dual-quaternion skinning with the same weights (`import::dqs`).
    Dqs,
}

impl Method {
    /// In the order of tables, reports and the side-by-side picture.
    pub const ALL: [Method; 3] = [Method::Sinew, Method::Lbs, Method::Dqs];

    /// The label in printed tables and captions: `sinew`, `LBS` or `DQS`.
    pub fn name(self) -> &'static str {
        match self {
            Method::Sinew => "sinew",
            Method::Lbs => "LBS",
            Method::Dqs => "DQS",
        }
    }
}

/// One deformer's measures on one frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Measures {
    /// (volume - bind volume) / bind volume of the enclosed skin: a fraction, 0.01 = +1 %.
    pub volume_change: f64,
    /// Edge–triangle crossings beyond the bind pose's.
    pub crossings: usize,
    /// Intersecting triangle pairs (those of the bind pose included).
    pub self_intersections: usize,
    /// Mean edge strain `|l / r - 1|` over the undirected edges of non-zero rest length.
    pub strain_mean: f64,
    /// Largest edge strain `|l / r - 1|` over the same edges.
    pub strain_max: f64,
}

/// One frame of the comparison: each deformer's [`Measures`] at the same clip time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareRow {
    /// Frame index `k` in `0..N`.
    pub frame: usize,
    /// Clip time of the frame, `k / N × T`, in seconds.
    pub time: f32,
    /// sinew's measures on this frame.
    pub sinew: Measures,
    /// Linear blend skinning's measures on this frame.
    pub lbs: Measures,
    /// Dual-quaternion skinning's measures on this frame.
    pub dqs: Measures,
}

impl CompareRow {
    /// The measures of `method` (the `sinew`, `lbs` or `dqs` field).
    pub fn of(&self, method: Method) -> &Measures {
        match method {
            Method::Sinew => &self.sinew,
            Method::Lbs => &self.lbs,
            Method::Dqs => &self.dqs,
        }
    }
}

/// The row where `method` changes the volume most (largest `|volume_change|`; the first of
/// equals); `None` without rows.
pub fn worst_frame(rows: &[CompareRow], method: Method) -> Option<&CompareRow> {
    rows.iter().reduce(|best, r| {
        let (a, b) = (
            r.of(method).volume_change.abs(),
            best.of(method).volume_change.abs(),
        );
        if a > b {
            r
        } else {
            best
        }
    })
}

/// The row where `method` has the most crossings beyond the bind pose (the first of equals).
pub fn most_crossings(rows: &[CompareRow], method: Method) -> Option<&CompareRow> {
    rows.iter().reduce(|best, r| {
        if r.of(method).crossings > best.of(method).crossings {
            r
        } else {
            best
        }
    })
}

/// What every frame is measured against: the bind pose's volume and crossings.
struct BindPose {
    volume: f64,
    crossings: Vec<Crossing>,
}

/// The mean and largest edge strain `|l / r − 1|` of the skin at `x`, over its undirected
/// edges of non-zero rest length (what [`Measures`] reports).
pub fn edge_strain(skin: &crate::skin::Skin, x: &[Vec3]) -> (f64, f64) {
    let (mut sum, mut max, mut n) = (0.0f64, 0.0f64, 0usize);
    for i in 0..skin.vertex_count() {
        for e in skin.ring(i) {
            let j = skin.neighbours[e] as usize;
            if j > i && skin.rest_lengths[e] > 0.0 {
                let s = ((x[i] - x[j]).length() as f64 / skin.rest_lengths[e] as f64 - 1.0).abs();
                sum += s;
                max = max.max(s);
                n += 1;
            }
        }
    }
    (sum / n.max(1) as f64, max)
}

fn measures(model: &Model, bind: &BindPose, x: &[Vec3]) -> Measures {
    let skin = &model.skin;
    let (strain_mean, strain_max) = edge_strain(skin, x);
    Measures {
        volume_change: (skin.volume(x) - bind.volume) / bind.volume,
        crossings: crate::quality::crossings_beyond(&bind.crossings, x, &skin.triangles),
        self_intersections: crate::quality::self_intersecting_pairs(x, &skin.triangles),
        strain_mean,
        strain_max,
    }
}

/// The clip's pose at `t` in the model's segment order (segments matched to joints by name).
pub fn pose_for(asset: &GltfAsset, model: &Model, clip: &str, t: f32) -> Result<Pose> {
    let skeleton = asset.skeleton();
    let clip_pose = asset.pose_at(clip, t)?;
    let mut pose = Pose::rest(model.body.skeleton.len());
    for (i, seg) in model.body.skeleton.segments.iter().enumerate() {
        if let Some(j) = skeleton.index_of(&seg.name) {
            pose.angles[i] = clip_pose.angles[j];
            pose.translations[i] = clip_pose.translations[j];
        }
    }
    Ok(pose)
}

/// The three deformers' skins on one frame (welded vertex order).
#[derive(Clone, Debug, PartialEq)]
pub struct FramePositions {
    /// Frame index `k` in `0..N`.
    pub frame: usize,
    /// Clip time of the frame, in seconds.
    pub time: f32,
    /// sinew's deformed skin positions.
    pub sinew: Vec<Vec3>,
    /// Linear blend skinning's positions.
    pub lbs: Vec<Vec3>,
    /// Dual-quaternion skinning's positions.
    pub dqs: Vec<Vec3>,
}

impl FramePositions {
    /// The skin positions of `method` (the `sinew`, `lbs` or `dqs` field).
    pub fn of(&self, method: Method) -> &[Vec3] {
        match method {
            Method::Sinew => &self.sinew,
            Method::Lbs => &self.lbs,
            Method::Dqs => &self.dqs,
        }
    }
}

/// A whole comparison: the rows, what they were measured against, where sinew ran, and the
/// three skins at LBS's worst frame (for pictures).
#[derive(Clone, Debug)]
pub struct Comparison {
    /// One row per frame, in frame order.
    pub rows: Vec<CompareRow>,
    /// Enclosed volume of the bind-pose skin, skin units³ (the base of `volume_change`).
    pub rest_volume: f64,
    /// Edge–triangle crossings of the bind pose (not counted against any deformer).
    pub rest_crossings: usize,
    /// The backend sinew ran on: `gpu` or `cpu` (what `--backend auto` resolved to).
    pub backend: String,
    /// The GPU adapter's summary, or `CPU reference (N threads)`.
    pub adapter: String,
    /// The skins at [`worst_frame`]`(rows, Method::Lbs)`; `None` without frames.
    pub lbs_worst: Option<FramePositions>,
}

/// The model's skin must be the asset's welded skin, vertex for vertex.
fn check_same_skin(asset: &GltfAsset, model: &Model) -> Result<()> {
    let p = &model.skin.positions;
    if p.len() != asset.positions.len() || p.iter().zip(&asset.positions).any(|(a, b)| a != b) {
        return Err(Error::input(
            "compare",
            "the rig's skin is not the glTF's welded skin in the same order",
        ));
    }
    Ok(())
}

/// Frames `k = 0..frames` at time `k / frames x T` (T = the clip's last key time), as the
/// reference poses in `../shared/data/horse/poses/` are sampled: each deformed by sinew on
/// `backend`, by LBS and by DQS, and measured.
pub fn run_comparison(
    asset: &GltfAsset,
    model: &Model,
    clip: &str,
    frames: usize,
    backend: BackendChoice,
) -> Result<Comparison> {
    check_same_skin(asset, model)?;
    let duration = asset.clip_duration(clip)?;
    let rest = &model.skin.positions;
    let bind = BindPose {
        volume: model.skin.volume(rest),
        crossings: crate::quality::edge_triangle_crossings(rest, &model.skin.triangles),
    };
    let mut deformer = Deformer::new(model, backend)?;
    let mut rows: Vec<CompareRow> = Vec::with_capacity(frames);
    let mut lbs_worst: Option<FramePositions> = None;
    for k in 0..frames {
        let t = k as f32 / frames as f32 * duration;
        let input = model.frame_input(&pose_for(asset, model, clip, t)?);
        let d = deformer.frame(&input)?;
        let skins = FramePositions {
            frame: k,
            time: t,
            sinew: d.positions.iter().map(crate::math::vec3::point).collect(),
            lbs: crate::import::lbs::skin_clip(asset, clip, t)?,
            dqs: crate::import::dqs::skin_clip(asset, clip, t)?,
        };
        let m = |method| measures(model, &bind, skins.of(method));
        rows.push(CompareRow {
            frame: k,
            time: t,
            sinew: m(Method::Sinew),
            lbs: m(Method::Lbs),
            dqs: m(Method::Dqs),
        });
        if worst_frame(&rows, Method::Lbs).map(|r| r.frame) == Some(k) {
            lbs_worst = Some(skins);
        }
    }
    Ok(Comparison {
        rows,
        rest_volume: bind.volume,
        rest_crossings: bind.crossings.len(),
        backend: deformer.backend_name().to_string(),
        adapter: deformer.adapter(),
        lbs_worst,
    })
}

/// [`run_comparison`]'s rows.
pub fn compare_clip(
    asset: &GltfAsset,
    model: &Model,
    clip: &str,
    frames: usize,
    backend: BackendChoice,
) -> Result<Vec<CompareRow>> {
    Ok(run_comparison(asset, model, clip, frames, backend)?.rows)
}

/// The rows as a Markdown table: per frame, each measure for sinew, LBS and DQS.
pub fn table(clip: &str, rows: &[CompareRow]) -> String {
    let mut s = format!("| {clip} frame |");
    for what in [
        "volume change",
        "crossings",
        "self-intersections",
        "strain mean",
        "strain max",
    ] {
        s += &format!(" {what} sinew | LBS | DQS |");
    }
    s += &format!("\n|---|{}\n", "---|".repeat(15));
    for r in rows {
        s += &format!("| {} |", r.frame);
        let cells: [&dyn Fn(&Measures) -> String; 5] = [
            &|m| format!("{:+.2} %", 100.0 * m.volume_change),
            &|m| m.crossings.to_string(),
            &|m| m.self_intersections.to_string(),
            &|m| format!("{:.3}", m.strain_mean),
            &|m| format!("{:.3}", m.strain_max),
        ];
        for cell in cells {
            for method in Method::ALL {
                s += &format!(" {} |", cell(r.of(method)));
            }
        }
        s += "\n";
    }
    s
}

/// A temporary directory, removed when dropped (also on errors).
struct TempDir(std::path::PathBuf);

impl TempDir {
    fn new(what: &str) -> Result<TempDir> {
        // One directory per call: callers may compare in parallel (tests do).
        static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!(
            "sinew-compare-{}-{call}-{what}",
            std::process::id()
        ));
        std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
        Ok(TempDir(dir))
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// A glTF with a rig fitted to it: the glTF itself, the rig's model and the fitter's report.
pub struct Fitted {
    /// The loaded glTF: welded skin, joint weights, skeleton and clips (what LBS and DQS use).
    pub asset: GltfAsset,
    /// The anchored model built from the fitted rig file (its skin is the glTF's welded skin).
    pub model: Model,
    /// What the fitter did (the summary `sinew fit` prints).
    pub fit: crate::fit::FitReport,
}

/// Fits a rig to the glTF with `sinew fit`'s fitter (into a temporary directory, removed
/// afterwards) and builds its model.
pub fn fit_model(gltf: &std::path::Path, clip: &str) -> Result<Fitted> {
    fit_and_edit(gltf, clip, None)
}

/// [`fit_model`], with `skin_params` fields replaced by `overrides` (the rig file rewritten
/// before it is loaded) when given; without, the fitted file is loaded as written.
fn fit_and_edit(
    gltf: &std::path::Path,
    clip: &str,
    overrides: Option<serde_json::Map<String, serde_json::Value>>,
) -> Result<Fitted> {
    let gltf = std::fs::canonicalize(gltf).map_err(|e| Error::read(gltf, e))?;
    let dir = TempDir::new("fit")?;
    let rig_path = dir.0.join("rig.json");
    let fit = crate::fit::fit_gltf(&gltf, Some(clip), &rig_path)?;
    if let Some(overrides) = overrides {
        let text = std::fs::read_to_string(&rig_path).map_err(|e| Error::read(&rig_path, e))?;
        let mut json: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| Error::Runtime(format!("the fitted rig: {e}")))?;
        for (k, v) in overrides {
            json["skin_params"][k] = v;
        }
        crate::io::write_bytes_atomically(&rig_path, json.to_string().as_bytes())?;
    }
    let rig = crate::rig::load_rig(&rig_path)?;
    let skin = rig.skin();
    let options = rig.build_options(&skin);
    let (model, _) =
        crate::anchor::build_model(rig.body.clone(), skin, rig.params.clone(), options)?;
    let asset = crate::import::gltf::load_gltf(&gltf)?;
    Ok(Fitted { asset, model, fit })
}

/// [`fit_model`] with some of the fitted rig's `skin_params` replaced by those of
/// `overrides`, a JSON object (`{"anchor_stiffness": 1, "lbs_blend": 0}`), for trying a
/// parameter on a model (the measurement scripts' `OVERRIDE`). Unknown or bad fields are
/// refused as in a rig file.
pub fn fit_model_with(gltf: &std::path::Path, clip: &str, overrides: &str) -> Result<Fitted> {
    let bad = |e: String| Error::input("skin_params overrides", e);
    let extra: serde_json::Value =
        serde_json::from_str(overrides).map_err(|e| bad(e.to_string()))?;
    let extra = extra
        .as_object()
        .ok_or_else(|| bad("not a JSON object of skin_params fields".into()))?
        .clone();
    fit_and_edit(gltf, clip, Some(extra))
}

/// Fits a rig to the glTF ([`fit_model`]), deforms `clip` with it and compares each frame
/// with the glTF's own LBS and with DQS.
pub fn fit_and_compare(
    gltf: &std::path::Path,
    clip: &str,
    frames: usize,
    backend: BackendChoice,
) -> Result<Vec<CompareRow>> {
    let f = fit_model(gltf, clip)?;
    compare_clip(&f.asset, &f.model, clip, frames, backend)
}

/// A deformer's worst frames: the largest volume change, and the most crossings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WorstOf {
    /// The frame with the largest `|volume_change|` (the first of equals).
    pub volume_frame: usize,
    /// The signed `volume_change` on that frame, a fraction of the bind volume.
    pub volume_change: f64,
    /// The frame with the most crossings beyond the bind pose's (the first of equals).
    pub crossings_frame: usize,
    /// The crossings beyond the bind pose's on that frame.
    pub crossings: usize,
}

impl WorstOf {
    /// The worst frames of `method` over `rows`; `None` without rows.
    pub fn of(rows: &[CompareRow], method: Method) -> Option<WorstOf> {
        let v = worst_frame(rows, method)?;
        let c = most_crossings(rows, method)?;
        Some(WorstOf {
            volume_frame: v.frame,
            volume_change: v.of(method).volume_change,
            crossings_frame: c.frame,
            crossings: c.of(method).crossings,
        })
    }
}

/// The report's `worst`: each deformer's worst frames over the same rows.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Worst {
    /// sinew's worst frames.
    pub sinew: WorstOf,
    /// Linear blend skinning's worst frames.
    pub lbs: WorstOf,
    /// Dual-quaternion skinning's worst frames.
    pub dqs: WorstOf,
}

/// `sinew compare --report`: the comparison as JSON (README, "Reports").
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CompareReport {
    /// The glTF, as given.
    pub model: String,
    /// The glTF animation's name (`--clip`).
    pub clip: String,
    /// The clip's last key time T, seconds; frame k is at k / frames x T.
    pub duration: f32,
    /// Frames compared, N (`--frames`; the number of `rows`).
    pub frames: usize,
    /// Where sinew ran (`gpu` or `cpu`) and on which device.
    pub backend: String,
    /// The GPU adapter's summary, or `CPU reference (N threads)`.
    pub adapter: String,
    /// Welded skin vertices and triangles.
    pub vertices: usize,
    /// Triangles of the welded skin.
    pub triangles: usize,
    /// Enclosed volume of the bind-pose skin, skin units³.
    pub rest_volume: f64,
    /// Edge–triangle crossings the bind pose already has (not counted against any deformer).
    pub rest_crossings: usize,
    /// One row per frame, in frame order.
    pub rows: Vec<CompareRow>,
    /// `None` when there are no rows.
    pub worst: Option<Worst>,
}

impl CompareReport {
    /// The report of comparison `c` of `clip` (of glTF `model`, `duration` seconds) on `skin`.
    pub fn new(
        model: &str,
        clip: &str,
        duration: f32,
        skin: &crate::skin::Skin,
        c: &Comparison,
    ) -> CompareReport {
        let worst = |m| WorstOf::of(&c.rows, m);
        CompareReport {
            model: model.to_string(),
            clip: clip.to_string(),
            duration,
            frames: c.rows.len(),
            backend: c.backend.clone(),
            adapter: c.adapter.clone(),
            vertices: skin.vertex_count(),
            triangles: skin.triangles.len(),
            rest_volume: c.rest_volume,
            rest_crossings: c.rest_crossings,
            rows: c.rows.clone(),
            worst: match (worst(Method::Sinew), worst(Method::Lbs), worst(Method::Dqs)) {
                (Some(sinew), Some(lbs), Some(dqs)) => Some(Worst { sinew, lbs, dqs }),
                _ => None,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(frame: usize, volumes: [f64; 3], crossings: [usize; 3]) -> CompareRow {
        let m = |k: usize| Measures {
            volume_change: volumes[k],
            crossings: crossings[k],
            self_intersections: 0,
            strain_mean: 0.0,
            strain_max: 0.0,
        };
        CompareRow {
            frame,
            time: frame as f32,
            sinew: m(0),
            lbs: m(1),
            dqs: m(2),
        }
    }

    #[test]
    fn worst_frames_are_the_largest_changes_either_way() {
        let rows = [
            row(0, [-0.01, -0.02, 0.03], [1, 0, 2]),
            row(1, [0.02, -0.05, -0.01], [1, 4, 2]),
            row(2, [-0.02, 0.04, 0.0], [0, 4, 3]),
        ];
        assert_eq!(worst_frame(&rows, Method::Sinew).unwrap().frame, 1);
        assert_eq!(worst_frame(&rows, Method::Lbs).unwrap().frame, 1);
        assert_eq!(worst_frame(&rows, Method::Dqs).unwrap().frame, 0);
        assert_eq!(most_crossings(&rows, Method::Sinew).unwrap().frame, 0);
        assert_eq!(most_crossings(&rows, Method::Lbs).unwrap().frame, 1);
        assert_eq!(most_crossings(&rows, Method::Dqs).unwrap().frame, 2);
        assert!(worst_frame(&[], Method::Lbs).is_none());
        let t = table("Run", &rows);
        let lines: Vec<&str> = t.lines().collect();
        assert_eq!(lines.len(), 5);
        // 1 + 15 cells on every line.
        assert!(lines.iter().all(|l| l.matches('|').count() == 17), "{t}");
        assert_eq!(
            lines[3],
            "| 1 | +2.00 % | -5.00 % | -1.00 % | 1 | 4 | 2 | 0 | 0 | 0 | 0.000 | 0.000 | 0.000 | 0.000 | 0.000 | 0.000 |"
        );
    }
}
