//! Mesh quality measures for comparing deformers: self-intersections of a triangle mesh.
//!
//! Two triangles that share no vertex intersect when an edge of one crosses the other. Pairs
//! are found through a uniform grid of triangle bounding boxes, then tested exactly (in f64) by
//! segment–triangle intersection, so the count is the same in any order.

use std::collections::HashMap;

use glam::{DVec3, Vec3};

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

/// Number of pairs of triangles, sharing no vertex, that intersect.
pub fn self_intersecting_pairs(positions: &[Vec3], triangles: &[[u32; 3]]) -> usize {
    intersecting_pairs(positions, triangles).len()
}

/// The pairs of triangles (by index, lower first, ascending) that share no vertex and intersect.
pub fn intersecting_pairs(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<(u32, u32)> {
    if triangles.is_empty() {
        return Vec::new();
    }
    let p: Vec<DVec3> = positions.iter().map(|v| v.as_dvec3()).collect();
    let tri = |i: usize| triangles[i].map(|k| p[k as usize]);
    let boxes: Vec<(DVec3, DVec3)> = (0..triangles.len())
        .map(|i| {
            let [a, b, c] = tri(i);
            (a.min(b).min(c), a.max(b).max(c))
        })
        .collect();
    // Cell size: about the mean triangle box diagonal.
    let mean = boxes
        .iter()
        .map(|(lo, hi)| (*hi - *lo).length())
        .sum::<f64>()
        / boxes.len() as f64;
    let cell = mean.max(1e-12);
    let key = |v: DVec3| {
        (
            (v.x / cell).floor() as i64,
            (v.y / cell).floor() as i64,
            (v.z / cell).floor() as i64,
        )
    };
    let mut grid: HashMap<(i64, i64, i64), Vec<u32>> = HashMap::new();
    for (i, (lo, hi)) in boxes.iter().enumerate() {
        let (a, b) = (key(*lo), key(*hi));
        for x in a.0..=b.0 {
            for y in a.1..=b.1 {
                for z in a.2..=b.2 {
                    grid.entry((x, y, z)).or_default().push(i as u32);
                }
            }
        }
    }
    let mut pairs = std::collections::HashSet::new();
    for list in grid.values() {
        for (n, &i) in list.iter().enumerate() {
            for &j in &list[n + 1..] {
                let (i, j) = (i.min(j), i.max(j));
                let (ti, tj) = (triangles[i as usize], triangles[j as usize]);
                if ti.iter().any(|v| tj.contains(v)) {
                    continue;
                }
                let (bi, bj) = (boxes[i as usize], boxes[j as usize]);
                if bi.1.cmplt(bj.0).any() || bj.1.cmplt(bi.0).any() {
                    continue;
                }
                if pairs.contains(&(i, j)) {
                    continue;
                }
                if triangles_intersect(tri(i as usize), tri(j as usize)) {
                    pairs.insert((i, j));
                }
            }
        }
    }
    let mut pairs: Vec<(u32, u32)> = pairs.into_iter().collect();
    pairs.sort_unstable();
    pairs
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
}
