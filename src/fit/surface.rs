//! The skin as a closed surface: what is inside it, how far a point is from it, and where a ray
//! leaves it.
//!
//! **Inside** is decided by the *generalized winding number* (Jacobson et al. 2013): the solid
//! angle the surface subtends at a point, summed over its triangles, divided by 4π. For a
//! closed, consistently oriented mesh it is ±1 inside and 0 outside, with no special cases for
//! rays grazing edges or vertices (the trouble spot of ray parity); for a mesh with small holes
//! it degrades gracefully, so `|w| > 1/2` still reads "inside". Each triangle's solid angle is
//! Van Oosterom & Strackee's closed form,
//!
//! ```text
//! tan(Ω/2) = a·(b×c) / (|a||b||c| + (a·b)|c| + (a·c)|b| + (b·c)|a|),   a, b, c = corners - p,
//! ```
//!
//! evaluated in f64 with `atan2`, so it is exact to rounding at any distance. The cost is one
//! pass over the triangles per point, so [`SkinSurface::min_clearance`], which tests whole
//! sampled surfaces, decides most of its points from their neighbours' distance to the skin
//! instead (a ball that holds no skin is all on one side of it).
//!
//! **Distance** to the skin (unsigned) comes from a triangle BVH (`crate::bvh`); the
//! *clearance* of a point is that distance, positive inside and negative outside.
//!
//! **Rays** (Möller–Trumbore, f64, every triangle) measure how far the skin is from a point in a
//! given direction: the fitter's "fraction of the skin cross-section".

use glam::{DVec3, Vec3};

use crate::bvh::TriangleBvh;

/// A closed triangle mesh (the rest skin) to test points against.
pub struct SkinSurface {
    vertices: Vec<DVec3>,
    triangles: Vec<[u32; 3]>,
    bvh: TriangleBvh,
}

impl SkinSurface {
    /// The surface of `triangles` over `positions` (indices must be in range, as `Skin`
    /// guarantees).
    pub fn new(positions: &[Vec3], triangles: &[[u32; 3]]) -> SkinSurface {
        SkinSurface {
            vertices: positions.iter().map(|p| p.as_dvec3()).collect(),
            triangles: triangles.to_vec(),
            bvh: TriangleBvh::new(positions, triangles),
        }
    }

    /// The generalized winding number at `p`: ±1 inside a closed surface, 0 outside.
    pub fn winding_number(&self, p: DVec3) -> f64 {
        // Corner vectors and their lengths once per vertex, not three times per triangle.
        let rel: Vec<(DVec3, f64)> = self
            .vertices
            .iter()
            .map(|&v| {
                let a = v - p;
                (a, a.length())
            })
            .collect();
        let mut sum = 0.0;
        for t in &self.triangles {
            let (a, la) = rel[t[0] as usize];
            let (b, lb) = rel[t[1] as usize];
            let (c, lc) = rel[t[2] as usize];
            let num = a.dot(b.cross(c));
            let den = la * lb * lc + a.dot(b) * lc + a.dot(c) * lb + b.dot(c) * la;
            sum += 2.0 * num.atan2(den);
        }
        sum / (4.0 * std::f64::consts::PI)
    }

    /// Whether `p` is inside the skin (`|winding number| > 1/2`).
    pub fn contains(&self, p: Vec3) -> bool {
        self.winding_number(p.as_dvec3()).abs() > 0.5
    }

    /// Unsigned distance from `p` to the nearest point of the skin.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.bvh.nearest(p).map_or(f32::INFINITY, |h| h.distance)
    }

    /// Distance to the skin, positive inside and negative outside.
    pub fn clearance(&self, p: Vec3) -> f32 {
        let d = self.distance(p);
        if self.contains(p) {
            d
        } else {
            -d
        }
    }

    /// The smallest clearance over `points` (`f32::INFINITY` for none). With a finite `stop`,
    /// a point nearer to the skin than `stop` ends the search at once and its clearance (below
    /// `stop`, not necessarily the smallest) is returned: enough for a caller that only asks
    /// whether every point clears a margin. When every point is at least `stop` from the skin
    /// the answer is exact.
    ///
    /// Sampled surfaces are dense compared with their distance to the skin, so most points
    /// need no winding number of their own: a point `p` at distance `d` from the skin sees no
    /// skin within the ball of radius `d` around it, so any point in that ball is on the same
    /// side as `p`. Points are decided farthest first, and each decided point lends its ball
    /// to the rest.
    pub fn min_clearance(&self, points: &[Vec3], stop: f32) -> f32 {
        use rayon::prelude::*;
        let mut by_distance: Vec<(f32, Vec3)> =
            points.par_iter().map(|&p| (self.distance(p), p)).collect();
        by_distance.sort_by(|a, b| b.0.total_cmp(&a.0));
        if let Some(&(d, p)) = by_distance.last() {
            if d < stop {
                return if self.contains(p) { d } else { -d };
            }
        }
        // (center, radius, inside) of the balls known to hold no skin.
        let mut balls: Vec<(Vec3, f32, bool)> = Vec::new();
        let mut least = f32::INFINITY;
        for &(d, p) in &by_distance {
            // The distance is rounded f32: trust a ball only to just inside its radius.
            let known = balls
                .iter()
                .find(|(c, r, _)| (p - *c).length() < r * (1.0 - 1e-4))
                .map(|b| b.2);
            let inside = known.unwrap_or_else(|| self.contains(p));
            if known.is_none() && d > 0.0 {
                balls.push((p, d, inside));
            }
            least = least.min(if inside { d } else { -d });
        }
        least
    }

    /// Distance from `origin` along the unit direction `dir` to the nearest crossing of the
    /// skin, `None` when the ray leaves without crossing it (the origin is outside, or the
    /// surface has a hole there).
    pub fn ray_distance(&self, origin: Vec3, dir: Vec3) -> Option<f32> {
        let o = origin.as_dvec3();
        let d = dir.as_dvec3();
        let mut best = f64::INFINITY;
        for t in &self.triangles {
            let [a, b, c] = t.map(|i| self.vertices[i as usize]);
            if let Some(s) = ray_triangle(o, d, a, b, c) {
                best = best.min(s);
            }
        }
        best.is_finite().then_some(best as f32)
    }
}

/// Möller–Trumbore: the ray parameter `s > 0` where `o + s d` meets triangle `abc`.
fn ray_triangle(o: DVec3, d: DVec3, a: DVec3, b: DVec3, c: DVec3) -> Option<f64> {
    let e1 = b - a;
    let e2 = c - a;
    let h = d.cross(e2);
    let det = e1.dot(h);
    if det.abs() < 1e-300 {
        return None;
    }
    let inv = 1.0 / det;
    let s = o - a;
    // A hair of slack on the edges: a ray through an edge or a vertex then hits both (or
    // all) triangles there instead of slipping between them by rounding; the nearest
    // crossing is all that is asked for, so the duplicates do no harm.
    const SLACK: f64 = 1e-9;
    let u = s.dot(h) * inv;
    if !(-SLACK..=1.0 + SLACK).contains(&u) {
        return None;
    }
    let q = s.cross(e1);
    let v = d.dot(q) * inv;
    if v < -SLACK || u + v > 1.0 + SLACK {
        return None;
    }
    let t = e2.dot(q) * inv;
    (t > 1e-12).then_some(t)
}

/// `n` points spread evenly over the unit sphere (a Fibonacci lattice): the sample pattern for
/// testing an ellipsoid's surface against the skin.
pub fn sphere_points(n: usize) -> Vec<Vec3> {
    let golden = std::f64::consts::PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - (2 * i + 1) as f64 / n as f64;
            let r = (1.0 - z * z).max(0.0).sqrt();
            let phi = golden * i as f64;
            DVec3::new(r * phi.cos(), r * phi.sin(), z).as_vec3()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed cube [-1, 1]^3 of 12 outward triangles.
    fn cube() -> SkinSurface {
        let v: Vec<Vec3> = (0..8)
            .map(|i| {
                Vec3::new(
                    if i & 1 == 0 { -1.0 } else { 1.0 },
                    if i & 2 == 0 { -1.0 } else { 1.0 },
                    if i & 4 == 0 { -1.0 } else { 1.0 },
                )
            })
            .collect();
        let quads = [
            [0, 2, 3, 1], // z = -1
            [4, 5, 7, 6], // z = +1
            [0, 1, 5, 4], // y = -1
            [2, 6, 7, 3], // y = +1
            [0, 4, 6, 2], // x = -1
            [1, 3, 7, 5], // x = +1
        ];
        let tris: Vec<[u32; 3]> = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        SkinSurface::new(&v, &tris)
    }

    #[test]
    fn winding_number_is_one_inside_zero_outside() {
        let s = cube();
        for p in [
            Vec3::ZERO,
            Vec3::new(0.9, -0.9, 0.5),
            Vec3::new(-0.99, 0.2, 0.99),
        ] {
            let w = s.winding_number(p.as_dvec3());
            assert!((w.abs() - 1.0).abs() < 1e-12, "{p}: {w}");
            assert!(s.contains(p));
        }
        // Outside, including on the extension of a face's plane and of an edge, where ray
        // parity would have to break ties.
        for p in [
            Vec3::new(1.5, 0.0, 0.0),
            Vec3::new(1.0, 1.0, 3.0),
            Vec3::new(-1.0, 5.0, -1.0),
            Vec3::new(9.0, 9.0, 9.0),
        ] {
            let w = s.winding_number(p.as_dvec3());
            assert!(w.abs() < 1e-12, "{p}: {w}");
            assert!(!s.contains(p));
        }
    }

    #[test]
    fn clearance_and_rays_match_the_cube() {
        let s = cube();
        let p = Vec3::new(0.25, -0.5, 0.0);
        // Nearest face y = -1 at 0.5; inside, so positive.
        assert!((s.clearance(p) - 0.5).abs() < 1e-6);
        assert!((s.clearance(Vec3::new(0.0, 0.0, 1.25)) + 0.25).abs() < 1e-6);
        assert!((s.ray_distance(p, Vec3::X).unwrap() - 0.75).abs() < 1e-6);
        assert!((s.ray_distance(p, -Vec3::Y).unwrap() - 0.5).abs() < 1e-6);
        let diag = Vec3::new(1.0, 1.0, 0.0).normalize();
        // From (0.25, -0.5) along the diagonal the face x = 1 comes first, after 0.75 in x.
        assert!((s.ray_distance(p, diag).unwrap() - 0.75 * 2f32.sqrt()).abs() < 1e-5);
        assert!(s.ray_distance(Vec3::new(3.0, 0.0, 0.0), Vec3::X).is_none());
        assert_eq!(s.min_clearance(&[p, Vec3::ZERO], f32::NEG_INFINITY), 0.5);
    }

    #[test]
    fn min_clearance_agrees_with_each_point_tested_alone() {
        let s = cube();
        let mut rng = crate::math::SplitMix64(7);
        // Dense clusters (most points decided by a neighbour's ball), inside, outside and
        // straddling a face.
        for center in [
            Vec3::new(0.2, 0.1, -0.3),
            Vec3::new(1.6, 0.0, 0.2),
            Vec3::new(0.0, 0.95, 0.0),
        ] {
            let pts: Vec<Vec3> = (0..400)
                .map(|_| center + rng.in_unit_ball() * 0.3)
                .collect();
            let brute = pts
                .iter()
                .map(|&p| s.clearance(p))
                .fold(f32::INFINITY, f32::min);
            assert_eq!(s.min_clearance(&pts, f32::NEG_INFINITY), brute, "{center}");
        }
        // With a stop, a point nearer than it ends the search with a value below it.
        let pts = [Vec3::ZERO, Vec3::new(0.99, 0.0, 0.0)];
        assert!(s.min_clearance(&pts, 0.05) < 0.05);
        assert_eq!(
            s.min_clearance(&pts, 0.005),
            s.min_clearance(&pts, f32::NEG_INFINITY)
        );
    }

    #[test]
    fn sphere_points_are_unit_and_balanced() {
        let pts = sphere_points(500);
        assert!(pts.iter().all(|p| (p.length() - 1.0).abs() < 1e-6));
        // An even spread has its centroid at the center.
        let c = pts.iter().copied().sum::<Vec3>() / pts.len() as f32;
        assert!(c.length() < 1e-2, "{c}");
    }
}
