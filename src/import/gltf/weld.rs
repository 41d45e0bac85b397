//! Welding the merged primitives by exact position.
//!
//! glTF splits a vertex wherever an attribute differs (a UV seam, a primitive boundary), so one
//! point of the surface can appear several times. Sinew's skin needs each point once: vertices
//! at bit-identical positions become one, the first occurrence winning, by the same rule as
//! [`crate::skin::Skin::new`] for an OBJ, so the skin built from the result welds nothing
//! further and keeps this order. `source_to_vertex` remembers where every merged vertex went.

use std::collections::HashMap;

use glam::Vec3;

use super::primitives::Merged;
use super::Influences;

/// The merged primitives after welding.
pub(super) struct Welded {
    /// Positions of the welded vertices, first occurrence order.
    pub positions: Vec<Vec3>,
    /// Texture coordinates of each welded vertex's first occurrence.
    pub texcoords: Option<Vec<[f32; 2]>>,
    /// Influences of each welded vertex's first occurrence.
    pub influences: Influences,
    /// For every merged vertex, its welded vertex.
    pub source_to_vertex: Vec<u32>,
    /// Welded duplicates whose influences differ from the first occurrence's.
    pub disagreements: usize,
}

/// Welds by exact position, first occurrence first: the same rule as `Skin::new`, so the skin
/// built from these positions welds nothing further and keeps this order.
pub(super) fn weld(m: &Merged) -> Welded {
    let k = m.influences.per_vertex;
    let mut by_bits: HashMap<[u32; 3], u32> = HashMap::with_capacity(m.positions.len());
    let mut first: Vec<usize> = Vec::new();
    let mut disagreements = 0;
    let source_to_vertex = m
        .positions
        .iter()
        .enumerate()
        .map(|(i, p)| {
            // +0.0 and -0.0 are the same place.
            let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
            *by_bits
                .entry(key)
                .and_modify(|&mut w| {
                    if influence_set(&m.influences, first[w as usize])
                        != influence_set(&m.influences, i)
                    {
                        disagreements += 1;
                    }
                })
                .or_insert_with(|| {
                    first.push(i);
                    (first.len() - 1) as u32
                })
        })
        .collect();
    let pick = |v: &[f32]| {
        first
            .iter()
            .flat_map(|&i| v[i * k..(i + 1) * k].iter().copied())
            .collect()
    };
    Welded {
        positions: first.iter().map(|&i| m.positions[i]).collect(),
        texcoords: m
            .texcoords
            .as_ref()
            .map(|uv| first.iter().map(|&i| uv[i]).collect()),
        influences: Influences {
            per_vertex: k,
            joints: first
                .iter()
                .flat_map(|&i| m.influences.joints[i * k..(i + 1) * k].iter().copied())
                .collect(),
            weights: pick(&m.influences.weights),
        },
        source_to_vertex,
        disagreements,
    }
}

/// A vertex's influences as a set: nonzero (joint, weight bits) pairs, sorted, so the same
/// influences stored in another slot order compare equal.
fn influence_set(inf: &Influences, v: usize) -> Vec<(u16, u32)> {
    let mut s: Vec<(u16, u32)> = inf
        .of(v)
        .filter(|&(_, w)| w > 0.0)
        .map(|(j, w)| (j, w.to_bits()))
        .collect();
    s.sort_unstable();
    s
}
