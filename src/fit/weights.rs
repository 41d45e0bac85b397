//! Sizing the anatomy so that skin anchors where the glTF's weights say it moves.
//!
//! Anchoring (SPEC §4) gives every skin vertex to its *nearest* component, and the vertex then
//! moves rigidly with that component's segment (a muscle: between its two bones). The glTF's
//! skinning weights say which segments a vertex really moves with. Where the two disagree, say
//! flank skin that the weights give to the trunk lies nearer a thigh muscle, or ear skin that
//! moves with the ear's base lies nearer the next ear bone, neighbouring vertices follow
//! segments that move apart and the skin folds through itself.
//!
//! So after fitting, the anatomy is refined: a vertex is *misplaced* when the segments of its
//! nearest component carry less than [`WEIGHT_SHARE`] of its largest joint weight, and every
//! component holding a misplaced vertex shrinks about its center by [`SHRINK`], so that the
//! next-nearest (better weighted) component takes the vertex; repeated for at most
//! [`MAX_ROUNDS`] rounds. Shrinking only moves surfaces inward, so nothing that was inside the
//! skin leaves it; muscle ends keep their world points (their bone parameters are rescaled).

use glam::Vec3;

use crate::anchor::{anchor_skin, rest_slice_frames};
use crate::body::{Body, RigidShape};
use crate::error::Result;
use crate::import::GltfAsset;
use crate::model::PackedMuscles;

/// A vertex's nearest component must carry at least this share of its largest joint weight.
pub const WEIGHT_SHARE: f32 = 0.5;
/// How much an offending component shrinks per round, and the most rounds.
pub const SHRINK: f32 = 0.9;
pub const MAX_ROUNDS: usize = 12;
/// A component never shrinks below this fraction of its fitted size.
pub const MIN_SIZE: f32 = 0.3;

/// Per welded skin vertex, its (segment, weight) pairs from the glTF.
pub fn vertex_weights(asset: &GltfAsset, vertices: usize) -> Vec<Vec<(usize, f32)>> {
    (0..vertices)
        .map(|v| {
            asset
                .influences
                .of(v)
                .filter(|&(_, w)| w > 0.0)
                .filter_map(|(k, w)| asset.skin_joints.get(k as usize).map(|&j| (j, w)))
                .collect()
        })
        .collect()
}

/// The segments a component moves with: a rigid's own, a muscle's two bones'.
fn segments_of(body: &Body, c: usize) -> [usize; 2] {
    let nr = body.rigids.len();
    if c < nr {
        [body.rigids[c].segment; 2]
    } else {
        let m = &body.muscles[c - nr];
        [m.origins[0].segment, m.insertions[0].segment]
    }
}

/// How many vertices of `positions` are misplaced (see the module docs), and per component
/// whether it holds one.
pub fn misplaced(
    body: &Body,
    positions: &[Vec3],
    weights: &[Vec<(usize, f32)>],
) -> Result<(usize, Vec<bool>)> {
    let packed = PackedMuscles::new(body);
    let frames = rest_slice_frames(body, &packed);
    let anchoring = anchor_skin(body, &packed, &frames, positions)?;
    let mut offends = vec![false; body.component_count()];
    let mut count = 0;
    for (v, &c) in anchoring.component.iter().enumerate() {
        let c = c as usize;
        let segs = segments_of(body, c);
        let largest = weights[v].iter().map(|w| w.1).fold(0.0f32, f32::max);
        let carried: f32 = weights[v]
            .iter()
            .filter(|(s, _)| segs[0] == *s || segs[1] == *s)
            .map(|w| w.1)
            .sum();
        let share: f32 = std::env::var("WS").ok().and_then(|x| x.parse().ok()).unwrap_or(WEIGHT_SHARE);
        if carried < share * largest {
            offends[c] = true;
            count += 1;
        }
    }
    Ok((count, offends))
}

/// Shrinks the components of `body` that hold misplaced vertices (see the module docs);
/// returns the number of misplaced vertices before and after.
pub fn refine(
    body: &mut Body,
    positions: &[Vec3],
    weights: &[Vec<(usize, f32)>],
) -> Result<(usize, usize)> {
    let mut size = vec![1.0f32; body.component_count()];
    let (first, mut offends) = misplaced(body, positions, weights)?;
    let mut now = first;
    for _ in 0..MAX_ROUNDS {
        if now == 0 {
            break;
        }
        let nr = body.rigids.len();
        let mut changed = false;
        for c in 0..offends.len() {
            let kinds = std::env::var("WK").unwrap_or("bsm".into());
            let kind = if c < body.bone_count { 'b' } else if c < nr { 's' } else { 'm' };
            if !kinds.contains(kind) { continue; }
            let min_size: f32 = std::env::var("WM").ok().and_then(|x| x.parse().ok()).unwrap_or(MIN_SIZE);
            if !offends[c] || size[c] * SHRINK < min_size {
                continue;
            }
            size[c] *= SHRINK;
            changed = true;
            if c < nr {
                let RigidShape::Ellipsoid(e) = &mut body.rigids[c].shape else {
                    continue;
                };
                // A bone shortens along its axis (its Z), which pulls its ends back from the
                // neighbouring joints' skin; stuffing shrinks whole.
                let factor = if c < body.bone_count {
                    Vec3::new(1.0, 1.0, SHRINK)
                } else {
                    Vec3::splat(SHRINK)
                };
                e.radii *= factor;
                // Muscle ends on this component stay where they are in the world.
                for m in &mut body.muscles {
                    for a in m.origins.iter_mut().chain(m.insertions.iter_mut()) {
                        if a.bone == c {
                            a.at /= factor;
                        }
                    }
                }
            } else {
                let m = &mut body.muscles[c - nr];
                let n = m.slices;
                for s in &mut m.scale[1..n - 1] {
                    s[0] *= SHRINK;
                    s[1] *= SHRINK;
                }
            }
        }
        if !changed {
            break;
        }
        (now, offends) = misplaced(body, positions, weights)?;
    }
    if std::env::var("WV").is_ok() { eprintln!("misplaced {first} -> {now}; sizes {:?}", size.iter().enumerate().filter(|x| *x.1 < 1.0).map(|(c, s)| (body.component_name(c).to_string(), *s)).collect::<Vec<_>>()); }
    Ok((first, now))
}
