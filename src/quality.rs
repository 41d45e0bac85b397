//! Mesh quality measures for comparing deformers: self-intersections of a triangle mesh, as
//! intersecting triangle pairs and as edge–triangle crossings beyond those of the bind pose.
//!
//! Two triangles that share no vertex intersect when an edge of one crosses the other. An
//! edge *properly crosses* a triangle when its two ends lie strictly on opposite sides of the
//! triangle's plane and it meets the plane strictly inside the triangle; touching, grazing and
//! coplanar contact do not count. Candidates are found through a uniform grid of triangle
//! bounding boxes (cells about the mean box's diagonal), then tested exactly in f64, and the
//! results are sorted, so every count and list is the same in any order and on any number of
//! threads.
//!
//! A bought mesh may cross itself already at bind (the human has 152 edge–triangle crossings:
//! eyelids, teeth, clothing). Those are the modeller's, not the deformer's; a deformer is
//! charged with the crossings *beyond the bind pose*: the (edge, triangle) pairs that cross in
//! the frame and did not at bind ([`crossings_beyond`]).

use std::collections::HashMap;

use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// A mesh edge (its two vertices, lower first) and a triangle (its index) it crosses.
pub type Crossing = ((u32, u32), u32);

/// Does the segment `p q` cross the triangle `a b c` (proper crossing, f64)?
fn segment_crosses_triangle(p: DVec3, q: DVec3, a: DVec3, b: DVec3, c: DVec3) -> bool {
    let n = (b - a).cross(c - a);
    let dp = n.dot(p - a);
    let dq = n.dot(q - a);
    if dp * dq >= 0.0 {
        return false; // both ends on one side (or touching the plane): no proper crossing
    }
    let t = dp / (dp - dq);
    let x = p + (q - p) * t;
    // Inside test by the signs of the sub-triangle normals.
    let s1 = (b - a).cross(x - a).dot(n);
    let s2 = (c - b).cross(x - b).dot(n);
    let s3 = (a - c).cross(x - c).dot(n);
    (s1 > 0.0 && s2 > 0.0 && s3 > 0.0) || (s1 < 0.0 && s2 < 0.0 && s3 < 0.0)
}

fn triangles_intersect(t: [DVec3; 3], u: [DVec3; 3]) -> bool {
    (0..3).any(|e| segment_crosses_triangle(t[e], t[(e + 1) % 3], u[0], u[1], u[2]))
        || (0..3).any(|e| segment_crosses_triangle(u[e], u[(e + 1) % 3], t[0], t[1], t[2]))
}

type Cell = (i64, i64, i64);

/// A box spanning more cells than this (a triangle thrown far away, a non-finite corner) is
/// not put in the grid: it is a candidate for every query instead.
const MAX_CELLS_PER_BOX: f64 = 4096.0;

/// Triangle bounding boxes binned in a uniform grid.
pub(crate) struct TriangleGrid {
    boxes: Vec<(DVec3, DVec3)>,
    cell: f64,
    cells: HashMap<Cell, Vec<u32>>,
    /// Triangles whose box spans too many cells to bin.
    big: Vec<u32>,
}

fn overlap(a: (DVec3, DVec3), b: (DVec3, DVec3)) -> bool {
    !(a.1.cmplt(b.0).any() || b.1.cmplt(a.0).any())
}

impl TriangleGrid {
    pub(crate) fn new(p: &[DVec3], triangles: &[[u32; 3]]) -> TriangleGrid {
        let boxes: Vec<(DVec3, DVec3)> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|k| p[k as usize]);
                (a.min(b).min(c), a.max(b).max(c))
            })
            .collect();
        // Cell size: about the mean (finite) triangle box diagonal.
        let sizes: Vec<f64> = boxes
            .iter()
            .map(|(lo, hi)| (*hi - *lo).length())
            .filter(|d| d.is_finite())
            .collect();
        let mean = sizes.iter().sum::<f64>() / sizes.len().max(1) as f64;
        let mut grid = TriangleGrid {
            boxes,
            cell: mean.max(1e-12),
            cells: HashMap::new(),
            big: Vec::new(),
        };
        for i in 0..grid.boxes.len() {
            let (lo, hi) = grid.boxes[i];
            match grid.span(lo, hi) {
                Some((a, b)) => {
                    for x in a.0..=b.0 {
                        for y in a.1..=b.1 {
                            for z in a.2..=b.2 {
                                grid.cells.entry((x, y, z)).or_default().push(i as u32);
                            }
                        }
                    }
                }
                None => grid.big.push(i as u32),
            }
        }
        grid
    }

    /// The first and last cell of the box `[lo, hi]`, or `None` when it spans too many cells
    /// (or a corner is not finite).
    fn span(&self, lo: DVec3, hi: DVec3) -> Option<(Cell, Cell)> {
        let (a, b) = ((lo / self.cell).floor(), (hi / self.cell).floor());
        let count = (b - a + DVec3::ONE).max(DVec3::ZERO);
        if !(a.is_finite() && b.is_finite()) || count.x * count.y * count.z > MAX_CELLS_PER_BOX {
            return None;
        }
        let key = |v: DVec3| (v.x as i64, v.y as i64, v.z as i64);
        Some((key(a), key(b)))
    }

    /// The triangles whose boxes overlap `[lo, hi]`, ascending, each once.
    pub(crate) fn candidates(&self, lo: DVec3, hi: DVec3) -> Vec<u32> {
        let mut out = self.big.clone();
        match self.span(lo, hi) {
            Some((a, b)) => {
                for x in a.0..=b.0 {
                    for y in a.1..=b.1 {
                        for z in a.2..=b.2 {
                            if let Some(list) = self.cells.get(&(x, y, z)) {
                                out.extend_from_slice(list);
                            }
                        }
                    }
                }
            }
            None => out.extend(0..self.boxes.len() as u32),
        }
        out.sort_unstable();
        out.dedup();
        out.retain(|&t| overlap(self.boxes[t as usize], (lo, hi)));
        out
    }
}

/// Number of pairs of triangles, sharing no vertex, that intersect.
pub fn self_intersecting_pairs(positions: &[Vec3], triangles: &[[u32; 3]]) -> usize {
    intersecting_pairs(positions, triangles).len()
}

/// The pairs of triangles (by index, lower first, ascending) that share no vertex and intersect.
pub fn intersecting_pairs(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let p: Vec<DVec3> = positions.iter().map(|v| v.as_dvec3()).collect();
    let tri = |i: u32| triangles[i as usize].map(|k| p[k as usize]);
    let grid = TriangleGrid::new(&p, triangles);
    (0..triangles.len() as u32)
        .into_par_iter()
        .flat_map_iter(|i| {
            let (lo, hi) = grid.boxes[i as usize];
            let ti = triangles[i as usize];
            grid.candidates(lo, hi)
                .into_iter()
                .filter(move |&j| j > i)
                .filter(move |&j| !triangles[j as usize].iter().any(|v| ti.contains(v)))
                .filter(move |&j| triangles_intersect(tri(i), tri(j)))
                .map(move |j| (i, j))
        })
        .collect::<Vec<_>>()
        .sorted()
}

/// The mesh's edges (each once, lower vertex first, ascending).
pub fn edges(triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    let mut e: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    e.sort_unstable();
    e.dedup();
    e
}

/// Every (mesh edge, triangle) pair, the edge sharing no vertex with the triangle, where the
/// edge properly crosses the triangle; sorted by edge, then triangle.
pub fn edge_triangle_crossings(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Crossing> {
    let p: Vec<DVec3> = positions.iter().map(|v| v.as_dvec3()).collect();
    let grid = TriangleGrid::new(&p, triangles);
    edges(triangles)
        .into_par_iter()
        .flat_map_iter(|(u, v)| {
            let (a, b) = (p[u as usize], p[v as usize]);
            let (grid, triangles, p) = (&grid, triangles, &p);
            grid.candidates(a.min(b), a.max(b))
                .into_iter()
                .filter(move |&t| !triangles[t as usize].iter().any(|&k| k == u || k == v))
                .filter(move |&t| {
                    let [x, y, z] = triangles[t as usize].map(|k| p[k as usize]);
                    segment_crosses_triangle(a, b, x, y, z)
                })
                .map(move |t| ((u, v), t))
        })
        .collect::<Vec<_>>()
        .sorted()
}

/// Sorting at the end keeps the lists ascending whatever order the threads delivered them in.
trait Sorted {
    fn sorted(self) -> Self;
}

impl<T: Ord> Sorted for Vec<T> {
    fn sorted(mut self) -> Self {
        self.sort_unstable();
        self
    }
}

/// The edge–triangle crossings of `positions` that are not among `rest` (the bind pose's, as
/// [`edge_triangle_crossings`] lists them: sorted).
pub fn crossings_beyond(rest: &[Crossing], positions: &[Vec3], triangles: &[[u32; 3]]) -> usize {
    debug_assert!(
        rest.windows(2).all(|w| w[0] <= w[1]),
        "rest crossings must be sorted"
    );
    edge_triangle_crossings(positions, triangles)
        .iter()
        .filter(|c| rest.binary_search(c).is_err())
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crossing_triangles_are_counted_and_neighbours_are_not() {
        // Two triangles piercing each other, and one sharing a vertex with the first.
        let p = [
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(2.0, 0.0, 0.0),
            Vec3::new(0.0, 2.0, 0.0),
            Vec3::new(0.5, 0.5, -1.0),
            Vec3::new(0.5, 0.5, 1.0),
            Vec3::new(1.5, 1.5, 1.0),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        let t = [[0, 1, 2], [3, 4, 5], [0, 4, 6]];
        assert_eq!(self_intersecting_pairs(&p, &t), 1);
        // Moved apart: none.
        let q: Vec<Vec3> = p
            .iter()
            .enumerate()
            .map(|(i, v)| {
                if (3..6).contains(&i) {
                    *v + Vec3::new(5.0, 0.0, 0.0)
                } else {
                    *v
                }
            })
            .collect();
        assert_eq!(self_intersecting_pairs(&q, &t), 0);
    }

    /// Two large triangles in the plane z = 0 (0: at the origin, 1: off to +X), each pierced
    /// by thin vertical "needles" `(x, y, -1), (x, y, 1), (x + 0.1, y, 1)`: a needle's two edges
    /// from its lower end cross the plane at (x, y) and (x + 0.05, y); its top edge does not.
    /// Plus one fan triangle on triangle 0's corner 0 whose far edge pierces triangle 0 at
    /// (1, 1) while its other two edges share that corner (not counted).
    fn pierced(needles: &[(f32, f32)]) -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let mut p = vec![
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(4.0, 0.0, 0.0),
            Vec3::new(0.0, 4.0, 0.0),
            Vec3::new(10.0, 0.0, 0.0),
            Vec3::new(14.0, 0.0, 0.0),
            Vec3::new(10.0, 4.0, 0.0),
            Vec3::new(1.0, 1.0, -1.0),
            Vec3::new(1.0, 1.0, 1.0),
        ];
        let mut t = vec![[0, 1, 2], [3, 4, 5], [0, 6, 7]];
        for &(x, y) in needles {
            let b = p.len() as u32;
            p.extend([
                Vec3::new(x, y, -1.0),
                Vec3::new(x, y, 1.0),
                Vec3::new(x + 0.1, y, 1.0),
            ]);
            t.push([b, b + 1, b + 2]);
        }
        (p, t)
    }

    #[test]
    fn edge_crossings_are_the_constructed_ones() {
        // Two needles in triangle 0, one in triangle 1, one piercing nothing (between them).
        let (p, t) = pierced(&[(0.5, 2.0), (2.0, 0.5), (11.0, 1.0), (7.0, 1.0)]);
        let needle = |k: u32| 8 + 3 * k;
        let mut expected = vec![((6, 7), 0)];
        for (k, tri) in [(0, 0), (1, 0), (2, 1)] {
            let b = needle(k);
            expected.push(((b, b + 1), tri));
            expected.push(((b, b + 2), tri));
        }
        expected.sort_unstable();
        assert_eq!(edge_triangle_crossings(&p, &t), expected);
        // The triangle pairs: the fan and the three pierced needles against their triangles.
        assert_eq!(intersecting_pairs(&p, &t), vec![(0, 3), (0, 4), (1, 5)]);
    }

    #[test]
    fn a_closed_sphere_crosses_nothing_and_two_overlapping_ones_agree_with_the_pairs() {
        let (p, t) = crate::render::uv_sphere(24, 32);
        assert_eq!(edges(&t).len(), 3 * t.len() / 2);
        assert!(edge_triangle_crossings(&p, &t).is_empty());
        assert_eq!(self_intersecting_pairs(&p, &t), 0);
        // A second sphere, turned a little (no coincident planes) and moved by its radius:
        // they cut each other along a circle.
        let r = glam::Quat::from_euler(glam::EulerRot::XYZ, 0.1, 0.2, 0.3);
        let n = p.len() as u32;
        let mut both = p.clone();
        both.extend(p.iter().map(|v| r * *v + Vec3::new(1.0, 0.1, 0.05)));
        let mut tris = t.clone();
        tris.extend(t.iter().map(|k| k.map(|i| i + n)));
        let crossings = edge_triangle_crossings(&both, &tris);
        assert!(crossings.len() > 32, "{}", crossings.len());
        // Every crossing is between the spheres, and the triangle pairs follow from the
        // crossings: edge e of triangle u crossing triangle t makes (u, t) a pair, unless u's
        // third corner is one of t's.
        assert!(crossings
            .iter()
            .all(|((a, _), t)| (*a < n) != (tris[*t as usize][0] < n)));
        let mut from_crossings = Vec::new();
        for &((a, b), t) in &crossings {
            for (u, tu) in tris.iter().enumerate() {
                if tu.contains(&a)
                    && tu.contains(&b)
                    && !tu.iter().any(|v| tris[t as usize].contains(v))
                {
                    from_crossings.push((t.min(u as u32), t.max(u as u32)));
                }
            }
        }
        from_crossings.sort_unstable();
        from_crossings.dedup();
        assert_eq!(intersecting_pairs(&both, &tris), from_crossings);
    }

    #[test]
    fn bind_pose_crossings_are_not_counted() {
        // At bind, needle 0 already pierces triangle 0 (2 crossings, plus the fan's 1).
        let (rest_p, t) = pierced(&[(0.5, 2.0), (7.0, 1.0)]);
        let rest = edge_triangle_crossings(&rest_p, &t);
        assert_eq!(rest.len(), 3);
        assert_eq!(crossings_beyond(&rest, &rest_p, &t), 0);
        // Needle 1 moved into triangle 1: its 2 crossings are new; needle 0's are not.
        let mut p = rest_p.clone();
        for v in &mut p[11..14] {
            *v += Vec3::new(4.0, 0.0, 0.0);
        }
        assert_eq!(edge_triangle_crossings(&p, &t).len(), 5);
        assert_eq!(crossings_beyond(&rest, &p, &t), 2);
        // Needle 0 moved out as well: still 2 new ones, none lost counted.
        for v in &mut p[8..11] {
            *v += Vec3::new(0.0, 0.0, 5.0);
        }
        assert_eq!(crossings_beyond(&rest, &p, &t), 2);
    }

    #[test]
    fn non_finite_and_far_vertices_are_counted_without_hanging() {
        let (mut p, t) = pierced(&[(0.5, 2.0), (11.0, 1.0)]);
        p[12] = Vec3::new(f32::NAN, 0.0, 0.0);
        p[13] = Vec3::new(1e30, -1e30, 1e30);
        // Needle 1 is broken: it crosses nothing; needle 0 and the fan still do.
        assert_eq!(edge_triangle_crossings(&p, &t).len(), 3);
        p[12] = Vec3::new(f32::INFINITY, 0.0, 0.0);
        assert_eq!(edge_triangle_crossings(&p, &t).len(), 3);
    }
}
