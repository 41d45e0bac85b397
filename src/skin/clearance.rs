//! Which other skin each vertex could fold against: the candidate triangles of the volume
//! term's clearance (`skin_params.volume_clearance`, `cpu::volume`).
//!
//! The volume a folding hip or shoulder loses has to come back somewhere; pushed out along the
//! normals where two sheets of skin already touch, it presses them through each other (on the
//! dev clips the plain projection added up to 30 edge–triangle crossings to what the springs
//! left). So each projection weighs a vertex by its *clearance*, the distance from it to the
//! nearest skin that is not its own neighbourhood, measured every projection on the current
//! positions. Which triangles count is decided once, at the rest pose:
//!
//! - a triangle is the vertex's own skin when one of its corners is within the geodesic
//!   distance `OWN_SKIN_RADII × clearance` of the vertex along the mesh edges (Dijkstra), so
//!   a fine mesh's near rings and a coarse mesh's first rings both count as "self";
//! - the other triangles within `REACH_RADII × clearance` of the vertex at rest are its
//!   candidates (at most `MAX_CANDIDATES`, the nearest first), in ascending triangle order.
//!
//! Skin that is farther than that at rest and meets only in a pose (a hand on a thigh) is not
//! seen; the lists are a CSR index like `vertex_triangles`.

use std::collections::{BinaryHeap, HashMap};

use glam::DVec3;
use rayon::prelude::*;

use super::Skin;
use crate::math::Nearest;
use crate::quality::TriangleGrid;

/// Geodesic radius, in clearances, of a vertex's own skin.
pub const OWN_SKIN_RADII: f32 = 2.0;
/// Rest distance, in clearances, within which other skin is a candidate.
pub const REACH_RADII: f32 = 4.0;
/// Largest skin whose clearance is searched: the search visits every triangle within the
/// reach of every vertex, which grows with the square of the resolution (1 ms on the dev
/// models' 290–1,100 vertices, 8 s at 20k, minutes beyond). Larger skins get no clearance
/// (`Model` leaves `volume_params.clearance` at 0); a per-frame spatial hash on the GPU would lift it.
pub const MAX_VERTICES: usize = 20_000;
/// Most candidates a vertex keeps (the nearest at rest). Measured on the dev clips and the
/// 20k creature (`examples/volume_cost.rs`, `examples/compare_all.rs`): 256 gave the wolf's
/// Gallop 94 crossings and cost a 20k-vertex GPU frame 3x; 64 gives 96 and +9 %; 32 gives 99.
pub const MAX_CANDIDATES: usize = 64;

/// Per vertex, the candidate triangles as a CSR index `(offsets, triangles)`.
pub fn candidates(skin: &Skin, clearance: f32) -> (Vec<u32>, Vec<u32>) {
    let p: Vec<DVec3> = skin.positions.iter().map(|v| v.as_dvec3()).collect();
    let grid = TriangleGrid::new(&p, &skin.triangles);
    let own = OWN_SKIN_RADII * clearance;
    let reach = f64::from(REACH_RADII * clearance);
    let lists: Vec<Vec<u32>> = (0..skin.vertex_count())
        .into_par_iter()
        .map(|v| {
            let near = geodesic_ball(skin, v, own);
            let x = p[v];
            let mut found: Vec<(f32, u32)> = grid
                .candidates(x - DVec3::splat(reach), x + DVec3::splat(reach))
                .into_iter()
                .filter(|&t| {
                    !skin.triangles[t as usize]
                        .iter()
                        .any(|k| near.contains_key(k))
                })
                .filter_map(|t| {
                    let [a, b, c] = skin.triangles[t as usize].map(|k| skin.positions[k as usize]);
                    let d = crate::math::point_triangle_distance(
                        x.as_vec3().to_array(),
                        a.to_array(),
                        b.to_array(),
                        c.to_array(),
                    );
                    (f64::from(d) < reach).then_some((d, t))
                })
                .collect();
            found.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
            found.truncate(MAX_CANDIDATES);
            let mut list: Vec<u32> = found.into_iter().map(|(_, t)| t).collect();
            list.sort_unstable();
            list
        })
        .collect();
    super::csr(lists)
}

/// The vertices within geodesic distance `radius` of `v` along the mesh edges (Dijkstra over
/// the spring network), with their distances; always `v` itself.
fn geodesic_ball(skin: &Skin, v: usize, radius: f32) -> HashMap<u32, f32> {
    let mut done: HashMap<u32, f32> = HashMap::new();
    let mut heap = BinaryHeap::new();
    heap.push(Nearest(0.0, v as u32));
    while let Some(Nearest(d, u)) = heap.pop() {
        if done.contains_key(&u) {
            continue;
        }
        done.insert(u, d);
        for e in skin.ring(u as usize) {
            let w = skin.neighbours[e];
            let nd = d + skin.rest_lengths[e];
            if nd < radius && !done.contains_key(&w) {
                heap.push(Nearest(nd, w));
            }
        }
    }
    done
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// Two parallel squares (two triangles each) 0.1 apart: each vertex's candidates are the
    /// other square's triangles, never its own; farther apart than the reach, none.
    #[test]
    fn the_other_sheet_is_a_candidate_and_the_own_sheet_is_not() {
        let sheet = |z: f32| {
            [
                Vec3::new(0.0, 0.0, z),
                Vec3::new(1.0, 0.0, z),
                Vec3::new(1.0, 1.0, z),
                Vec3::new(0.0, 1.0, z),
            ]
        };
        let mut positions = sheet(0.0).to_vec();
        positions.extend(sheet(0.1));
        let triangles = vec![[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]];
        let skin = Skin::new(&positions, &triangles);
        let (offsets, list) = candidates(&skin, 0.05);
        for v in 0..8 {
            let mine = &list[offsets[v] as usize..offsets[v + 1] as usize];
            // By brute force: the other sheet's triangles within the reach (4 x 0.05).
            let other: &[u32] = if v < 4 { &[2, 3] } else { &[0, 1] };
            let expected: Vec<u32> = other
                .iter()
                .copied()
                .filter(|&t| {
                    let [a, b, c] = triangles[t as usize].map(|k| positions[k as usize].to_array());
                    crate::math::point_triangle_distance(positions[v].to_array(), a, b, c) < 0.2
                })
                .collect();
            assert!(!expected.is_empty());
            assert_eq!(mine, &expected[..], "vertex {v}");
        }
        let (_, none) = candidates(&skin, 0.02);
        assert!(none.is_empty(), "0.1 apart is beyond 4 x 0.02");
    }
}
