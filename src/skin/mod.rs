//! The skin: a triangle mesh given from outside (an OBJ or glTF bought or modelled elsewhere),
//! turned into a spring network.
//!
//! Vertices with identical positions are welded, so UV or normal seams do not cut the network;
//! `source_to_vertex` maps every input vertex to its welded vertex so outputs keep the input's
//! vertex order and count. Each welded vertex gets its 1-ring neighbours (ascending index: a
//! fixed order, so sums associate the same way on CPU and GPU), the rest length of every edge,
//! an edge weight `c_ij`, and the list of triangles around it for normals.

pub mod clearance;
pub mod contact;
pub mod implicit;
pub mod order;

use std::collections::HashMap;

use glam::Vec3;

/// How springs are weighted (SPEC §5); `"uniform"` or `"area"` in a rig file.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EdgeWeights {
    /// c_ij = 1.
    #[default]
    Uniform,
    /// c_ij ∝ (area of the edge's triangles) / rest_length², normalized to mean 1 (Van Gelder 1998).
    Area,
}

/// Problems found while building a skin that were handled rather than refused.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SkinWarnings {
    /// Triangles dropped because two corners welded together or the triangle has zero area.
    pub degenerate_triangles: usize,
    /// Triangles dropped because the same three vertices already formed a triangle.
    pub duplicate_triangles: usize,
    /// Input vertices merged into another with the same position.
    pub welded_vertices: usize,
    /// Welded vertices used by no triangle (they follow their anchor only).
    pub isolated_vertices: usize,
    /// Edges shared by more than two triangles.
    pub non_manifold_edges: usize,
    /// Edges used by exactly one triangle (the mesh has holes).
    pub boundary_edges: usize,
}

/// A welded skin with its spring network.
#[derive(Clone, Debug, PartialEq)]
pub struct Skin {
    /// Rest positions of the welded vertices.
    pub positions: Vec<Vec3>,
    /// Triangles over welded vertices (degenerate and duplicate ones removed).
    pub triangles: Vec<[u32; 3]>,
    /// For every input vertex, its welded vertex.
    pub source_to_vertex: Vec<u32>,
    /// CSR 1-ring: neighbours of i are `neighbours[neighbour_offsets[i]..neighbour_offsets[i+1]]`.
    pub neighbour_offsets: Vec<u32>,
    /// Welded vertex indices: each vertex's 1-ring (the other ends of its edges), one list per
    /// vertex; the order the springs and `rest_lengths` follow.
    pub neighbours: Vec<u32>,
    /// |rest_i - rest_j| per entry of `neighbours`.
    pub rest_lengths: Vec<f32>,
    /// CSR of the triangles around each vertex, in ascending triangle order.
    pub triangle_offsets: Vec<u32>,
    /// Indices into `triangles` of each vertex's triangles, indexed by `triangle_offsets`.
    pub vertex_triangles: Vec<u32>,
    /// What building the skin dropped or merged rather than refused (welded vertices,
    /// degenerate triangles, boundary edges, …).
    pub warnings: SkinWarnings,
}

/// What a [`Skin`] is made of before its per-vertex triangle lists (`Skin::assemble`).
struct SkinParts {
    positions: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    source_to_vertex: Vec<u32>,
    neighbour_offsets: Vec<u32>,
    neighbours: Vec<u32>,
    rest_lengths: Vec<f32>,
    warnings: SkinWarnings,
}

/// Per-vertex lists flattened into a CSR index `(offsets, items)`: vertex `i`'s items are
/// `items[offsets[i]..offsets[i + 1]]`.
pub(crate) fn csr<T>(lists: Vec<Vec<T>>) -> (Vec<u32>, Vec<T>) {
    let mut offsets = Vec::with_capacity(lists.len() + 1);
    offsets.push(0u32);
    let mut items = Vec::new();
    for l in lists {
        items.extend(l);
        offsets.push(items.len() as u32);
    }
    (offsets, items)
}

impl Skin {
    /// Builds the spring network from input vertices and triangles (indices into `positions`).
    /// Indices must be in range (the loaders check this and name the line).
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> Skin {
        let mut warnings = SkinWarnings::default();

        // Weld by exact position: the first input vertex at a position becomes the welded one.
        let mut by_bits: HashMap<[u32; 3], u32> = HashMap::with_capacity(positions.len());
        let mut welded = Vec::with_capacity(positions.len());
        let source_to_vertex: Vec<u32> = positions
            .iter()
            .map(|p| {
                // +0.0 and -0.0 are the same place.
                let key = [p.x + 0.0, p.y + 0.0, p.z + 0.0].map(f32::to_bits);
                *by_bits.entry(key).or_insert_with(|| {
                    welded.push(*p);
                    (welded.len() - 1) as u32
                })
            })
            .collect();
        warnings.welded_vertices = positions.len() - welded.len();

        // Remap triangles; drop degenerate and duplicate ones.
        let mut seen = std::collections::HashSet::with_capacity(triangles.len());
        let mut tris = Vec::with_capacity(triangles.len());
        for t in triangles {
            let w = t.map(|i| source_to_vertex[i as usize]);
            let (a, b, c) = (
                welded[w[0] as usize],
                welded[w[1] as usize],
                welded[w[2] as usize],
            );
            if w[0] == w[1]
                || w[1] == w[2]
                || w[0] == w[2]
                || (b - a).cross(c - a).length_squared() == 0.0
            {
                warnings.degenerate_triangles += 1;
                continue;
            }
            let mut key = w;
            key.sort_unstable();
            if !seen.insert(key) {
                warnings.duplicate_triangles += 1;
                continue;
            }
            tris.push(w);
        }

        let n = welded.len();
        // Edges with their triangle counts, for the manifold check.
        let mut edge_use: HashMap<(u32, u32), u32> = HashMap::with_capacity(tris.len() * 3 / 2);
        for t in &tris {
            for e in 0..3 {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                *edge_use.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
        for &uses in edge_use.values() {
            match uses {
                1 => warnings.boundary_edges += 1,
                2 => {}
                _ => warnings.non_manifold_edges += 1,
            }
        }

        // 1-ring in ascending neighbour order.
        let mut ring: Vec<Vec<u32>> = vec![Vec::new(); n];
        for &(a, b) in edge_use.keys() {
            ring[a as usize].push(b);
            ring[b as usize].push(a);
        }
        let mut neighbour_offsets = Vec::with_capacity(n + 1);
        let mut neighbours = Vec::new();
        let mut rest_lengths = Vec::new();
        neighbour_offsets.push(0u32);
        for (i, r) in ring.iter_mut().enumerate() {
            r.sort_unstable();
            for &j in r.iter() {
                neighbours.push(j);
                rest_lengths.push((welded[i] - welded[j as usize]).length());
            }
            neighbour_offsets.push(neighbours.len() as u32);
        }

        let mut skin = Skin::assemble(SkinParts {
            positions: welded,
            triangles: tris,
            source_to_vertex,
            neighbour_offsets,
            neighbours,
            rest_lengths,
            warnings,
        });
        let offsets = &skin.triangle_offsets;
        skin.warnings.isolated_vertices = (0..n).filter(|&i| offsets[i] == offsets[i + 1]).count();
        skin
    }

    /// The skin of `parts`, with the triangle lists around each vertex derived from its
    /// triangles: where [`Skin::new`] and [`order::permute_skin`] put a skin together.
    fn assemble(parts: SkinParts) -> Skin {
        let (triangle_offsets, vertex_triangles) =
            vertex_triangle_lists(parts.positions.len(), &parts.triangles);
        Skin {
            positions: parts.positions,
            triangles: parts.triangles,
            source_to_vertex: parts.source_to_vertex,
            neighbour_offsets: parts.neighbour_offsets,
            neighbours: parts.neighbours,
            rest_lengths: parts.rest_lengths,
            triangle_offsets,
            vertex_triangles,
            warnings: parts.warnings,
        }
    }

    /// The number of welded vertices: what anchors, springs and the passes count (fewer than
    /// the input's where positions coincided).
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// The neighbour range of vertex i in `neighbours` / `rest_lengths`.
    pub fn ring(&self, i: usize) -> std::ops::Range<usize> {
        self.neighbour_offsets[i] as usize..self.neighbour_offsets[i + 1] as usize
    }

    /// Diagonal of the rest bounding box: the scale that tolerances are relative to.
    pub fn extent(&self) -> f32 {
        bounding_box(&self.positions)
            .map(|(lo, hi)| (hi - lo).length())
            .unwrap_or(0.0)
    }

    /// Mean rest length over undirected edges.
    pub fn mean_edge_length(&self) -> f32 {
        if self.rest_lengths.is_empty() {
            return 0.0;
        }
        (self.rest_lengths.iter().map(|&l| l as f64).sum::<f64>() / self.rest_lengths.len() as f64)
            as f32
    }

    /// c_ij per entry of `neighbours`.
    pub fn edge_weights(&self, kind: EdgeWeights) -> Vec<f32> {
        match kind {
            EdgeWeights::Uniform => vec![1.0; self.neighbours.len()],
            EdgeWeights::Area => {
                let mut area: HashMap<(u32, u32), f32> = HashMap::new();
                for t in &self.triangles {
                    let [a, b, c] = t.map(|i| self.positions[i as usize]);
                    let ar = 0.5 * (b - a).cross(c - a).length();
                    for e in 0..3 {
                        let (p, q) = (t[e], t[(e + 1) % 3]);
                        *area.entry((p.min(q), p.max(q))).or_insert(0.0) += ar;
                    }
                }
                let mut w = Vec::with_capacity(self.neighbours.len());
                for i in 0..self.vertex_count() {
                    for e in self.ring(i) {
                        let j = self.neighbours[e];
                        let key = ((i as u32).min(j), (i as u32).max(j));
                        let r = self.rest_lengths[e];
                        w.push(if r > 0.0 { area[&key] / (r * r) } else { 0.0 });
                    }
                }
                let mean = w.iter().map(|&x| x as f64).sum::<f64>() / w.len().max(1) as f64;
                if mean > 0.0 {
                    for x in &mut w {
                        *x = (*x as f64 / mean) as f32;
                    }
                }
                w
            }
        }
    }

    /// Enclosed volume of the skin with the given positions (welded order).
    pub fn volume(&self, positions: &[Vec3]) -> f64 {
        crate::body::muscle::enclosed_volume(positions, &self.triangles)
    }
}

/// CSR of the triangles around each of `n` vertices, in ascending triangle order:
/// vertex v's are `list[offsets[v]..offsets[v + 1]]`.
pub fn vertex_triangle_lists(n: usize, triangles: &[[u32; 3]]) -> (Vec<u32>, Vec<u32>) {
    let mut count = vec![0u32; n + 1];
    for t in triangles {
        for &v in t {
            count[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        count[i + 1] += count[i];
    }
    let offsets = count.clone();
    let mut fill = count;
    let mut list = vec![0u32; triangles.len() * 3];
    for (ti, t) in triangles.iter().enumerate() {
        for &v in t {
            list[fill[v as usize] as usize] = ti as u32;
            fill[v as usize] += 1;
        }
    }
    (offsets, list)
}

/// Axis-aligned bounds of a point set, `None` when empty.
pub fn bounding_box(points: &[Vec3]) -> Option<(Vec3, Vec3)> {
    let first = *points.first()?;
    Some(
        points
            .iter()
            .fold((first, first), |(lo, hi), p| (lo.min(*p), hi.max(*p))),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two triangles of a square given with a UV seam: the shared edge's vertices are repeated.
    #[test]
    fn seams_are_welded_and_rings_sorted() {
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 0.0), // duplicate of 0 (seam)
            Vec3::new(1.0, 1.0, 0.0), // duplicate of 2 (seam)
            Vec3::new(0.0, 1.0, 0.0),
        ];
        let skin = Skin::new(&p, &[[0, 1, 2], [3, 4, 5]]);
        assert_eq!(skin.vertex_count(), 4);
        assert_eq!(skin.source_to_vertex, vec![0, 1, 2, 0, 2, 3]);
        assert_eq!(skin.warnings.welded_vertices, 2);
        // vertex 0 touches 1, 2 (diagonal), 3.
        assert_eq!(&skin.neighbours[skin.ring(0)], &[1, 2, 3]);
        assert_eq!(skin.warnings.boundary_edges, 4);
        let diag = skin.ring(0).start + 1;
        assert!((skin.rest_lengths[diag] - 2f32.sqrt()).abs() < 1e-6);
        // area weights: the diagonal carries both triangles over length² 2, the sides one over 1.
        let w = skin.edge_weights(EdgeWeights::Area);
        let mean: f32 = w.iter().sum::<f32>() / w.len() as f32;
        assert!((mean - 1.0).abs() < 1e-5);
        assert!(
            (w[diag] / w[skin.ring(0).start] - 1.0).abs() < 1e-5,
            "diag (1.0/2) vs side (0.5/1)"
        );
    }

    #[test]
    fn degenerate_and_duplicate_triangles_dropped() {
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X];
        let skin = Skin::new(&p, &[[0, 1, 2], [0, 1, 3], [2, 1, 0]]);
        assert_eq!(skin.triangles.len(), 1);
        assert_eq!(skin.warnings.degenerate_triangles, 1);
        assert_eq!(skin.warnings.duplicate_triangles, 1);
    }
}
