//! Per-frame measurements for reports (SPEC §7): enclosed volume and its change from rest,
//! edge strain, and how far the relaxed skin sits from its virtual anchors.

use serde::Serialize;

use crate::model::Model;

/// Shape measurements of one deformed frame, in welded vertex order.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FrameStats {
    /// Enclosed volume of the deformed skin (skin units³).
    pub volume: f64,
    /// (volume - rest volume) / rest volume.
    pub volume_change: f64,
    /// Mean and largest |length / rest length - 1| over undirected edges.
    pub edge_strain_mean: f64,
    /// Largest |length / rest length - 1| over undirected edges (0: all at rest length).
    pub edge_strain_max: f64,
    /// Largest |x_i - A_i|: how far relaxation moved a vertex from its virtual anchor.
    pub max_anchor_distance: f64,
}

/// A GPU `vec4`'s point in f64, where the statistics sum.
fn xyz_f64(a: &[f32; 4]) -> glam::DVec3 {
    crate::math::vec3::point(a).as_dvec3()
}

/// Enclosed volume of the model's skin at the given positions.
pub fn volume(model: &Model, positions: &[[f32; 4]]) -> f64 {
    model
        .skin
        .triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| xyz_f64(&positions[i as usize]));
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}

/// The measures of one frame from its relaxed `positions` and world-space `anchors` (welded
/// order, `w` ignored); `volume_change` is 0 when `rest_volume` is 0.
pub fn frame_stats(
    model: &Model,
    rest_volume: f64,
    positions: &[[f32; 4]],
    anchors: &[[f32; 4]],
) -> FrameStats {
    let vol = volume(model, positions);
    let (mut sum, mut max, mut count) = (0.0f64, 0.0f64, 0usize);
    for i in 0..model.vertex_count() {
        for e in model.skin.ring(i) {
            let j = model.skin.neighbours[e] as usize;
            let r = model.skin.rest_lengths[e] as f64;
            if j > i && r > 0.0 {
                let s =
                    ((xyz_f64(&positions[i]) - xyz_f64(&positions[j])).length() / r - 1.0).abs();
                sum += s;
                max = max.max(s);
                count += 1;
            }
        }
    }
    let max_anchor_distance = positions
        .iter()
        .zip(anchors)
        .map(|(p, a)| (xyz_f64(p) - xyz_f64(a)).length())
        .fold(0.0, f64::max);
    FrameStats {
        volume: vol,
        volume_change: if rest_volume != 0.0 {
            (vol - rest_volume) / rest_volume
        } else {
            0.0
        },
        edge_strain_mean: if count > 0 { sum / count as f64 } else { 0.0 },
        edge_strain_max: max,
        max_anchor_distance,
    }
}
