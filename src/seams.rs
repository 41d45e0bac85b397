//! Softer attachment near seams (a per-vertex extension of SPEC §5, off unless asked for).
//!
//! Neighbouring skin vertices anchored to different components — trunk stuffing and a leg
//! muscle, say — are carried apart when the joint between them bends. With every vertex held to
//! its anchor with the same stiffness, the springs can only spread that shear over a ring or two
//! and the skin creases along the seam. Studios paint lower attachment weights there; this does
//! it automatically: a vertex at (geodesic) distance `d` from the nearest seam edge gets its
//! anchor stiffness multiplied by `floor + (1 - floor) smoothstep(0, band, d)`, so the springs
//! spread the shear over a band of width `band` on each side.
//!
//! The multipliers ride to the GPU in the `.w` of the world-space anchors that `forward_map`
//! writes, so `relax` reads them at no extra cost.

use std::collections::BinaryHeap;

use crate::layout::{SliceGpu, VertexAnchor};
use crate::skin::Skin;

/// Which component holds an anchor: rigid components by index, muscles after them (a muscle
/// anchor names a slice; `slices` says whose).
fn holder(a: &VertexAnchor, slices: &[SliceGpu], rigid_count: usize) -> usize {
    if a.is_muscle() {
        rigid_count + slices[a.index() as usize].muscle as usize
    } else {
        a.index() as usize
    }
}

use crate::math::Nearest as Item;

/// Per welded vertex, its anchor-stiffness multiplier. `band <= 0` gives all ones.
pub fn seam_weights(
    skin: &Skin,
    anchors: &[VertexAnchor],
    slices: &[SliceGpu],
    rigid_count: usize,
    band: f32,
    floor: f32,
) -> Vec<f32> {
    let n = skin.vertex_count();
    if band <= 0.0 || n == 0 {
        return vec![1.0; n];
    }
    // Seeds: both ends of every seam edge, at half the edge's length from the seam.
    let mut dist = vec![f32::INFINITY; n];
    let mut heap = BinaryHeap::new();
    for i in 0..n {
        let hi = holder(&anchors[i], slices, rigid_count);
        for e in skin.ring(i) {
            let j = skin.neighbours[e] as usize;
            if holder(&anchors[j], slices, rigid_count) != hi {
                let d = 0.5 * skin.rest_lengths[e];
                if d < dist[i] {
                    dist[i] = d;
                }
            }
        }
        if dist[i].is_finite() {
            heap.push(Item(dist[i], i as u32));
        }
    }
    // Dijkstra over rest edge lengths, stopping at the band.
    while let Some(Item(d, i)) = heap.pop() {
        let i = i as usize;
        if d > dist[i] || d >= band {
            continue;
        }
        for e in skin.ring(i) {
            let j = skin.neighbours[e] as usize;
            let nd = d + skin.rest_lengths[e];
            if nd < dist[j] {
                dist[j] = nd;
                heap.push(Item(nd, j as u32));
            }
        }
    }
    dist.iter()
        .map(|&d| {
            let t = (d / band).clamp(0.0, 1.0);
            floor + (1.0 - floor) * t * t * (3.0 - 2.0 * t)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// A strip of quads along X, left half on component 0 and right half on component 1: the
    /// weights depend on the distance to the middle and reach 1 a band away.
    #[test]
    fn weights_ramp_with_distance_from_the_seam() {
        let (nx, ny) = (21usize, 3usize);
        let mut p = Vec::new();
        for y in 0..ny {
            for x in 0..nx {
                p.push(Vec3::new(x as f32, y as f32, 0.0));
            }
        }
        let mut t = Vec::new();
        for y in 0..ny - 1 {
            for x in 0..nx - 1 {
                let i = (y * nx + x) as u32;
                t.push([i, i + 1, i + nx as u32 + 1]);
                t.push([i, i + nx as u32 + 1, i + nx as u32]);
            }
        }
        let skin = Skin::new(&p, &t);
        let anchors: Vec<VertexAnchor> = (0..p.len())
            .map(|i| VertexAnchor::rigid(if i % nx <= 10 { 0 } else { 1 }, [0.0; 3]))
            .collect();
        let w = seam_weights(&skin, &anchors, &[], 2, 4.0, 0.1);
        for y in 0..ny {
            for x in 0..nx {
                let d = if x <= 10 {
                    10.5 - x as f32
                } else {
                    x as f32 - 10.5
                };
                let t = (d / 4.0).clamp(0.0, 1.0);
                let expect = 0.1 + 0.9 * t * t * (3.0 - 2.0 * t);
                assert!(
                    (w[y * nx + x] - expect).abs() < 1e-5,
                    "x={x} y={y}: {} vs {expect}",
                    w[y * nx + x]
                );
            }
        }
        assert_eq!(
            seam_weights(&skin, &anchors, &[], 2, 0.0, 0.1),
            vec![1.0; p.len()]
        );
    }
}
