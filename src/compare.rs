//! sinew against plain linear blend skinning (LBS) on a rigged glTF clip: per frame, the
//! enclosed volume's change from rest, the number of self-intersecting triangle pairs, and the
//! mean and largest edge strain, for both deformers on the same skin and the same pose.

use glam::Vec3;
use serde::Serialize;

use crate::app::backend::{BackendChoice, Deformer};
use crate::body::Pose;
use crate::error::{Error, Result};
use crate::import::gltf::GltfAsset;
use crate::model::Model;

/// One deformer's measures on one frame.
#[derive(Clone, Debug, Serialize)]
pub struct Measures {
    pub volume_change: f64,
    pub self_intersections: usize,
    pub strain_mean: f64,
    pub strain_max: f64,
}

#[derive(Clone, Debug, Serialize)]
pub struct CompareRow {
    pub frame: usize,
    pub time: f32,
    pub sinew: Measures,
    pub lbs: Measures,
}

fn measures(model: &Model, rest_volume: f64, x: &[Vec3]) -> Measures {
    let skin = &model.skin;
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
    Measures {
        volume_change: (skin.volume(x) - rest_volume) / rest_volume,
        self_intersections: crate::quality::self_intersecting_pairs(x, &skin.triangles),
        strain_mean: sum / n.max(1) as f64,
        strain_max: max,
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

/// Frames `k = 0..frames` at time `k / frames x T` (T = the clip's last key time), as the
/// reference poses in `../shared/data/horse/poses/` are sampled.
pub fn compare_clip(
    asset: &GltfAsset,
    model: &Model,
    clip: &str,
    frames: usize,
    backend: BackendChoice,
) -> Result<Vec<CompareRow>> {
    // The model's skin must be the asset's welded skin, vertex for vertex.
    if model.skin.positions.len() != asset.positions.len()
        || model
            .skin
            .positions
            .iter()
            .zip(&asset.positions)
            .any(|(a, b)| a != b)
    {
        return Err(Error::input(
            "compare",
            "the rig's skin is not the glTF's welded skin in the same order",
        ));
    }
    let duration = asset.clip_duration(clip)?;
    let rest_volume = model.skin.volume(&model.skin.positions);
    let mut deformer = Deformer::new(model, backend)?;
    let mut rows = Vec::with_capacity(frames);
    for k in 0..frames {
        let t = k as f32 / frames as f32 * duration;
        let input = model.frame_input(&pose_for(asset, model, clip, t)?);
        let d = deformer.frame(&input)?;
        let sinew: Vec<Vec3> = d
            .positions
            .iter()
            .map(|p| Vec3::new(p[0], p[1], p[2]))
            .collect();
        let lbs = crate::import::lbs::skin_clip(asset, clip, t)?;
        rows.push(CompareRow {
            frame: k,
            time: t,
            sinew: measures(model, rest_volume, &sinew),
            lbs: measures(model, rest_volume, &lbs),
        });
    }
    Ok(rows)
}

/// The rows as a Markdown table.
pub fn table(clip: &str, rows: &[CompareRow]) -> String {
    let mut s = format!("| {clip} frame | volume change sinew | LBS | self-intersections sinew | LBS | strain mean sinew | LBS | strain max sinew | LBS |\n|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        s += &format!(
            "| {} | {:+.2} % | {:+.2} % | {} | {} | {:.3} | {:.3} | {:.3} | {:.3} |\n",
            r.frame,
            100.0 * r.sinew.volume_change,
            100.0 * r.lbs.volume_change,
            r.sinew.self_intersections,
            r.lbs.self_intersections,
            r.sinew.strain_mean,
            r.lbs.strain_mean,
            r.sinew.strain_max,
            r.lbs.strain_max
        );
    }
    s
}

/// Fits a rig to the glTF (into a temporary directory), deforms `clip` with it and compares
/// each frame with the glTF's own LBS.
pub fn fit_and_compare(
    gltf: &std::path::Path,
    clip: &str,
    frames: usize,
    backend: BackendChoice,
) -> Result<Vec<CompareRow>> {
    // One directory per call: callers may compare in parallel (tests do).
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let dir = std::env::temp_dir().join(format!(
        "sinew-compare-{}-{call}-{clip}",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).map_err(|e| Error::io(&dir, e))?;
    let gltf = std::fs::canonicalize(gltf).map_err(|e| Error::io(gltf, e))?;
    let rig_path = dir.join("rig.json");
    crate::fit::fit_gltf(&gltf, Some(clip), &rig_path)?;
    let rig = crate::rig::load_rig(&rig_path)?;
    let (model, _) = rig.build_model()?;
    let asset = crate::import::gltf::load_gltf(&gltf)?;
    let rows = compare_clip(&asset, &model, clip, frames, backend);
    let _ = std::fs::remove_dir_all(&dir);
    rows
}
