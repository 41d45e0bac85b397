//! The nearest point on an ellipsoid's surface, after Eberly, "Distance from a Point to an
//! Ellipse, an Ellipsoid, or a Hyperellipsoid" (Geometric Tools).
//!
//! In the ellipsoid's own frame (center at the origin, axes along X, Y, Z, radii `e`) the
//! nearest surface point `x` to `y` sees `y - x` along the surface normal, which for
//! `Σ (x_i / e_i)² = 1` gives `x_i = e_i² y_i / (λ + e_i²)` for a Lagrange parameter `λ`.
//! Substituting into the surface equation leaves one equation in `λ`,
//!
//! ```text
//! F(λ) = Σ_i (e_i y_i / (λ + e_i²))² - 1 = 0,
//! ```
//!
//! which is convex and strictly decreasing to the right of its last pole, with exactly one root
//! there when `y` is off every coordinate plane. The method sorts the axes (largest radius
//! first), reflects `y` into the first octant (the answer is reflected back), and splits off the
//! cases where `y` lies on a coordinate plane — there the root can sit on a pole and the nearest
//! point either stays in the plane (a 2D ellipse problem) or leaves it (points inside, near the
//! center of a flat ellipsoid). The root itself is found by Newton's method kept inside a
//! bracket that shrinks every step, with bisection whenever Newton would leave the bracket or
//! stall (`rtsafe`): quadratic where Newton behaves, never worse than bisection.
//!
//! Everything runs in f64: very flat ellipsoids (radii 1 : 0.01) square their radius ratios.
//! The unknown is shifted to `w = λ/e_min² + 1`, which puts the last pole at `w = 0` and keeps
//! full relative precision when the root is near it (points just off the plane of the two
//! largest axes, inside the ellipsoid).

use glam::{Affine3A, DAffine3, DVec3, Vec3};

use crate::body::Ellipsoid;

/// An f32 affine map widened to f64, exactly.
pub fn to_f64(a: &Affine3A) -> DAffine3 {
    DAffine3::from_mat3_translation(
        glam::Mat3::from(a.matrix3).as_dmat3(),
        a.translation.as_dvec3(),
    )
}

/// An ellipsoid placed in world space by a rigid segment transform, ready for queries in f64.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlacedEllipsoid {
    /// World -> the ellipsoid's own axis-aligned frame (rigid), and back.
    pub to_local: DAffine3,
    /// The ellipsoid's own frame -> world: segment world * (rotation, center) of the ellipsoid.
    pub to_world: DAffine3,
    /// Semi-axis lengths along its own X, Y, Z, in skin units (positive).
    pub radii: DVec3,
}

impl PlacedEllipsoid {
    /// `segment_world` must be rigid (rotation + translation), as FK produces.
    pub fn new(segment_world: &Affine3A, e: &Ellipsoid) -> PlacedEllipsoid {
        let to_world = to_f64(segment_world)
            * DAffine3::from_rotation_translation(e.rotation.as_dquat(), e.center.as_dvec3());
        PlacedEllipsoid {
            to_local: to_world.inverse(),
            to_world,
            radii: e.radii.as_dvec3(),
        }
    }

    /// The exact world axis-aligned box: half extent along world axis i is
    /// `sqrt(Σ_j (R_ij r_j)²)` for the rotation R to world.
    pub fn world_bounds(&self) -> (DVec3, DVec3) {
        let m = self.to_world.matrix3;
        let r = self.radii;
        let half = DVec3::new(
            ((m.x_axis.x * r.x).powi(2) + (m.y_axis.x * r.y).powi(2) + (m.z_axis.x * r.z).powi(2))
                .sqrt(),
            ((m.x_axis.y * r.x).powi(2) + (m.y_axis.y * r.y).powi(2) + (m.z_axis.y * r.z).powi(2))
                .sqrt(),
            ((m.x_axis.z * r.x).powi(2) + (m.y_axis.z * r.y).powi(2) + (m.z_axis.z * r.z).powi(2))
                .sqrt(),
        );
        let c = self.to_world.translation;
        (c - half, c + half)
    }

    /// The nearest point of the solid to world point `x` and the distance: `x` itself and 0
    /// inside, else the nearest surface point.
    pub fn nearest_on_solid(&self, x: DVec3) -> (DVec3, f64) {
        let y = self.to_local.transform_point3(x);
        if (y / self.radii).length_squared() <= 1.0 {
            return (x, 0.0);
        }
        let p = nearest_on_axis_aligned(self.radii, y);
        (self.to_world.transform_point3(p), (p - y).length())
    }

    /// The nearest surface point to world point `x` (inside or out) and the distance.
    pub fn nearest_on_surface(&self, x: DVec3) -> (DVec3, f64) {
        let y = self.to_local.transform_point3(x);
        let p = nearest_on_axis_aligned(self.radii, y);
        (self.to_world.transform_point3(p), (p - y).length())
    }
}

/// The nearest point of an ellipsoid's surface to a query point, in the frame of the query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// The nearest surface point, in the query's frame (the segment's, for `nearest_point`).
    pub point: Vec3,
    /// Distance from the query to `point` (to the surface, positive inside and outside).
    pub distance: f32,
    /// Whether the query is inside the solid (or on its surface).
    pub inside: bool,
}

/// The nearest point on the surface `Σ (x_i / radii_i)² = 1` to `y`, both in the ellipsoid's
/// own axis-aligned frame. Radii must be positive and finite; the result is then finite.
/// For a query on a symmetry axis with several nearest points, one of them is returned.
pub fn nearest_on_axis_aligned(radii: DVec3, y: DVec3) -> DVec3 {
    // Sort axes by radius, largest first (stable, so equal radii keep their order).
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| {
        radii[b]
            .partial_cmp(&radii[a])
            .unwrap_or(std::cmp::Ordering::Equal)
    });
    let e = order.map(|i| radii[i]);
    let q = order.map(|i| y[i].abs());
    let x = first_octant_3(e, q);
    let mut out = DVec3::ZERO;
    for (slot, &axis) in order.iter().enumerate() {
        // Reflect back out of the first octant; a query on a plane keeps the + side.
        out[axis] = if y[axis] < 0.0 { -x[slot] } else { x[slot] };
    }
    out
}

/// Nearest surface point of `e` to `p`, both in the segment frame.
pub fn nearest_point(e: &Ellipsoid, p: Vec3) -> SurfacePoint {
    let local = e.rotation.inverse().as_dquat() * (p.as_dvec3() - e.center.as_dvec3());
    let radii = e.radii.as_dvec3();
    let x = nearest_on_axis_aligned(radii, local);
    let world = e.center.as_dvec3() + e.rotation.as_dquat() * x;
    SurfacePoint {
        point: world.as_vec3(),
        distance: (x - local).length() as f32,
        inside: (local / radii).length_squared() <= 1.0,
    }
}

/// Distance from `p` (segment frame) to the solid ellipsoid: 0 inside or on it, otherwise the
/// distance to the nearest surface point.
pub fn distance_to_solid(e: &Ellipsoid, p: Vec3) -> f32 {
    let local = e.rotation.inverse().as_dquat() * (p.as_dvec3() - e.center.as_dvec3());
    distance_to_solid_local(e.radii.as_dvec3(), local) as f32
}

/// `distance_to_solid` in the ellipsoid's own frame: no root finding for points inside.
#[inline]
pub fn distance_to_solid_local(radii: DVec3, y: DVec3) -> f64 {
    if (y / radii).length_squared() <= 1.0 {
        return 0.0;
    }
    (nearest_on_axis_aligned(radii, y) - y).length()
}

/// Eberly's case analysis for sorted radii `e0 >= e1 >= e2 > 0` and `y >= 0` componentwise.
fn first_octant_3(e: [f64; 3], y: [f64; 3]) -> [f64; 3] {
    if y[2] > 0.0 {
        if y[1] > 0.0 {
            if y[0] > 0.0 {
                let z = [y[0] / e[0], y[1] / e[1], y[2] / e[2]];
                let g = z[0] * z[0] + z[1] * z[1] + z[2] * z[2] - 1.0;
                if g == 0.0 {
                    return y; // on the surface
                }
                // r_i = (e_i/e2)², kept as d_i = r_i - 1 computed without cancellation.
                let d = [shifted_ratio(e[0], e[2]), shifted_ratio(e[1], e[2]), 0.0];
                let w = root(d, z, g);
                [
                    (d[0] + 1.0) * y[0] / (w + d[0]),
                    (d[1] + 1.0) * y[1] / (w + d[1]),
                    y[2] / w,
                ]
            } else {
                let [x1, x2] = first_octant_2([e[1], e[2]], [y[1], y[2]]);
                [0.0, x1, x2]
            }
        } else if y[0] > 0.0 {
            let [x0, x2] = first_octant_2([e[0], e[2]], [y[0], y[2]]);
            [x0, 0.0, x2]
        } else {
            [0.0, 0.0, e[2]] // on the smallest axis: straight across
        }
    } else {
        // On the plane of the two largest axes. Inside and close enough to the center, the
        // nearest point leaves the plane (the root sits on the pole of the smallest axis):
        // x_i = e_i² y_i / (e_i² - e2²) for the in-plane axes, x2 from the surface equation.
        let (d0, d1) = (e[0] * e[0] - e[2] * e[2], e[1] * e[1] - e[2] * e[2]);
        let (n0, n1) = (e[0] * y[0], e[1] * y[1]);
        if n0 < d0 && n1 < d1 {
            let (a, b) = (n0 / d0, n1 / d1);
            let discr = 1.0 - a * a - b * b;
            if discr > 0.0 {
                return [e[0] * a, e[1] * b, e[2] * discr.sqrt()];
            }
        }
        let [x0, x1] = first_octant_2([e[0], e[1]], [y[0], y[1]]);
        [x0, x1, 0.0]
    }
}

/// The ellipse case, `e0 >= e1 > 0`, `y >= 0`.
fn first_octant_2(e: [f64; 2], y: [f64; 2]) -> [f64; 2] {
    if y[1] > 0.0 {
        if y[0] > 0.0 {
            let z = [y[0] / e[0], y[1] / e[1]];
            let g = z[0] * z[0] + z[1] * z[1] - 1.0;
            if g == 0.0 {
                return y;
            }
            let d = [shifted_ratio(e[0], e[1]), 0.0];
            let w = root(d, z, g);
            [(d[0] + 1.0) * y[0] / (w + d[0]), y[1] / w]
        } else {
            [0.0, e[1]]
        }
    } else {
        let d0 = e[0] * e[0] - e[1] * e[1];
        let n0 = e[0] * y[0];
        if n0 < d0 {
            let a = n0 / d0;
            [e[0] * a, e[1] * (1.0 - a * a).max(0.0).sqrt()]
        } else {
            [e[0], 0.0]
        }
    }
}

/// `(a/b)² - 1` for `a >= b > 0`, without the cancellation of forming `(a/b)²` first.
#[inline]
fn shifted_ratio(a: f64, b: f64) -> f64 {
    ((a - b) / b) * ((a + b) / b)
}

/// The root `w > 0` of `F(w) = Σ_i ((d_i + 1) z_i / (w + d_i))² - 1`, where `d` is sorted
/// descending with `d_last = 0`, all `z_i > 0`, and `g = F(1) = Σ z_i² - 1 != 0`.
///
/// `F` is convex and strictly decreasing on `w > 0`. Brackets: inside (`g < 0`) the root lies
/// in `[z_last, 1]`, since the last term alone is 1 at `w = z_last`; outside (`g > 0`) it lies in
/// `[1, |n|]` with `n_i = (d_i + 1) z_i`, since every denominator is then at least `|n|`.
fn root<const N: usize>(d: [f64; N], z: [f64; N], g: f64) -> f64 {
    let n: [f64; N] = std::array::from_fn(|i| (d[i] + 1.0) * z[i]);
    let f_df = |w: f64| {
        let (mut f, mut df) = (-1.0, 0.0);
        for i in 0..N {
            let r = n[i] / (w + d[i]);
            f += r * r;
            df -= 2.0 * r * r / (w + d[i]);
        }
        (f, df)
    };
    let (mut lo, mut hi) = if g < 0.0 {
        (z[N - 1], 1.0)
    } else {
        (1.0, robust_length(&n))
    };
    // Start where F is known (F(1) = g): Newton from the left of a convex decreasing function
    // climbs monotonically to the root; from the right it lands left of it, then climbs.
    let mut w = 1.0f64;
    let (mut f, mut df) = (g, f_df(1.0).1);
    let mut dx_old = hi - lo;
    let mut dx = dx_old;
    for _ in 0..256 {
        if f == 0.0 {
            break;
        }
        if f > 0.0 {
            lo = w;
        } else {
            hi = w;
        }
        let newton = w - f / df;
        // rtsafe: bisect when Newton leaves the bracket or does not at least halve the step.
        let stalled = (2.0 * f).abs() > (dx_old * df).abs();
        dx_old = dx;
        let next = if df < 0.0 && newton > lo && newton < hi && !stalled {
            dx = newton - w;
            newton
        } else {
            dx = 0.5 * (hi - lo);
            lo + dx
        };
        if next == w || next <= lo || next >= hi || dx.abs() <= 2.0 * f64::EPSILON * next.abs() {
            w = next.clamp(lo, hi);
            break;
        }
        w = next;
        (f, df) = f_df(w);
    }
    w
}

/// `|v|` without overflow for large components.
fn robust_length<const N: usize>(v: &[f64; N]) -> f64 {
    let m = v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    if m == 0.0 {
        return 0.0;
    }
    m * v.iter().map(|x| (x / m) * (x / m)).sum::<f64>().sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Distance from `y` to the surface by brute force: a 720 x 360 (θ, φ) grid over the
    /// parametric surface, then the 16 best cells refined by a 5 x 5 pattern search.
    fn brute_force_distance(r: DVec3, y: DVec3) -> f64 {
        let at = |th: f64, ph: f64| {
            DVec3::new(
                r.x * ph.sin() * th.cos(),
                r.y * ph.sin() * th.sin(),
                r.z * ph.cos(),
            )
        };
        let (nt, np) = (720usize, 360usize);
        let (ht, hp) = (
            std::f64::consts::TAU / nt as f64,
            std::f64::consts::PI / np as f64,
        );
        let mut cells: Vec<(f64, f64, f64)> = Vec::with_capacity(nt * (np + 1));
        for i in 0..nt {
            for j in 0..=np {
                let (th, ph) = (i as f64 * ht, j as f64 * hp);
                cells.push(((at(th, ph) - y).length(), th, ph));
            }
        }
        cells.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        let mut best = f64::INFINITY;
        for &(d0, th0, ph0) in cells.iter().take(16) {
            let (mut d, mut th, mut ph) = (d0, th0, ph0);
            // Pattern search: move while a neighbour improves, else halve the step. It follows
            // the narrow diagonal valleys of very flat ellipsoids.
            let (mut st, mut sp) = (ht, hp);
            for _ in 0..2000 {
                if st < 1e-16 {
                    break;
                }
                let (mut bt, mut bp) = (th, ph);
                for a in -2..=2 {
                    for b in -2..=2 {
                        let (t2, p2) = (th + a as f64 * st, ph + b as f64 * sp);
                        let d2 = (at(t2, p2) - y).length();
                        if d2 < d {
                            (d, bt, bp) = (d2, t2, p2);
                        }
                    }
                }
                if (bt, bp) == (th, ph) {
                    st *= 0.5;
                    sp *= 0.5;
                }
                (th, ph) = (bt, bp);
            }
            best = best.min(d);
        }
        best
    }

    fn check(r: DVec3, y: DVec3) {
        let scale = r.max_element();
        let p = nearest_on_axis_aligned(r, y);
        let d = (p - y).length();
        // On the surface.
        assert!(
            ((p / r).length_squared() - 1.0).abs() < 1e-12,
            "r {r} y {y}: p {p} off the surface"
        );
        // y - p along the surface normal at p (gradient of Σ (x/r)², i.e. p / r²): its
        // tangential part is rounding only, relative to d and to the coordinates' size.
        let n = (p / (r * r)).normalize();
        let tangential = (y - p).cross(n).length();
        assert!(
            tangential <= 1e-9 * d + 1e-14 * scale,
            "r {r} y {y}: y - p not along the normal ({tangential:e}, d {d:e})"
        );
        // Nearest: never beaten by any sampled surface point, and matches the refined search.
        let b = brute_force_distance(r, y);
        assert!(d <= b + 1e-12 * scale, "r {r} y {y}: {d} > brute force {b}");
        assert!(b - d < 1e-9 * scale, "r {r} y {y}: {d} vs brute force {b}");
        // Distance to the solid: 0 inside, the surface distance outside.
        let inside = (y / r).length_squared() <= 1.0;
        let solid = distance_to_solid_local(r, y);
        if inside {
            assert_eq!(solid, 0.0);
        } else {
            assert!(
                (solid - d).abs() <= 1e-15 * scale.max(d),
                "solid {solid} vs {d}"
            );
        }
    }

    #[test]
    fn nearest_point_matches_brute_force() {
        use crate::math::SplitMix64;
        let radii = [
            DVec3::new(3.0, 2.0, 1.0),
            DVec3::new(0.3, 2.0, 0.7),    // unsorted axes
            DVec3::new(1.0, 1.0, 1.0001), // near-sphere
            DVec3::new(1.0, 1.0001, 1.0),
            DVec3::new(1.0, 1.0, 0.01), // very flat
            DVec3::new(1.0, 0.01, 0.5),
            DVec3::splat(0.5), // sphere
        ];
        let mut rng = SplitMix64(7);
        for r in radii {
            let m = r.max_element();
            let mut points = Vec::new();
            // Random points inside and outside, and very close to the surface.
            for _ in 0..6 {
                let q = rng.in_unit_ball().as_dvec3();
                points.push(q * r * 0.999); // inside
                points.push(q.normalize() * r * (1.0 + rng.next_f32() as f64) + q * 0.1 * m); // outside
                points.push(q.normalize() * r * (1.0 + 1e-7)); // just outside
            }
            // On every axis and at the center: inside, on the surface, outside.
            for axis in 0..3 {
                for k in [0.0, 0.3, 0.99, 1.0, 1.5, -0.7, -2.0] {
                    let mut y = DVec3::ZERO;
                    y[axis] = k * r[axis];
                    points.push(y);
                }
            }
            // Just off the coordinate planes (the pole of the smallest axis), inside and out.
            points.push(DVec3::new(0.2 * r.x, 0.1 * r.y, 1e-13));
            points.push(DVec3::new(1e-13, 0.1 * r.y, 0.3 * r.z));
            points.push(DVec3::new(0.1 * r.x, 1e-13, -0.2 * r.z));
            points.push(DVec3::new(1.3 * r.x, 0.5 * r.y, 1e-13));
            use rayon::prelude::*;
            points.par_iter().for_each(|&y| check(r, y));
        }
    }

    #[test]
    fn placed_ellipsoid_matches_the_local_query() {
        use glam::Quat;
        let e = Ellipsoid {
            center: Vec3::new(0.1, -0.2, 0.3),
            rotation: Quat::from_euler(glam::EulerRot::XYZ, 0.3, -0.5, 1.1),
            radii: Vec3::new(0.4, 0.1, 0.25),
        };
        let seg = Affine3A::from_rotation_translation(
            Quat::from_rotation_y(0.7),
            Vec3::new(1.0, 2.0, -1.0),
        );
        let pe = PlacedEllipsoid::new(&seg, &e);
        let x_seg = Vec3::new(0.6, 0.1, -0.2);
        let x = seg.transform_point3(x_seg).as_dvec3();
        let (p, d) = pe.nearest_on_surface(x);
        let sp = nearest_point(&e, x_seg);
        assert!((p.as_vec3() - seg.transform_point3(sp.point)).length() < 1e-6);
        assert!((d as f32 - sp.distance).abs() < 1e-6);
        assert!(!sp.inside);
        assert_eq!(pe.nearest_on_solid(x).1, d);
        assert_eq!(distance_to_solid(&e, x_seg), sp.distance);
        // Inside: the solid's nearest point is the query itself.
        let inside = seg
            .transform_point3(e.center + Vec3::new(0.01, 0.0, 0.0))
            .as_dvec3();
        assert_eq!(pe.nearest_on_solid(inside), (inside, 0.0));
        // The world box is tight: every extreme is reached by some surface point.
        let (lo, hi) = pe.world_bounds();
        let mut seen_lo = DVec3::splat(f64::INFINITY);
        let mut seen_hi = DVec3::splat(f64::NEG_INFINITY);
        for i in 0..400 {
            for j in 0..=200 {
                let (th, ph) = (
                    i as f64 * std::f64::consts::TAU / 400.0,
                    j as f64 * std::f64::consts::PI / 200.0,
                );
                let local =
                    DVec3::new(ph.sin() * th.cos(), ph.sin() * th.sin(), ph.cos()) * pe.radii;
                let w = pe.to_world.transform_point3(local);
                seen_lo = seen_lo.min(w);
                seen_hi = seen_hi.max(w);
            }
        }
        assert!(seen_lo.cmpge(lo - 1e-12).all() && seen_hi.cmple(hi + 1e-12).all());
        assert!(
            (seen_lo - lo).abs().max_element() < 1e-3 && (seen_hi - hi).abs().max_element() < 1e-3
        );
    }

    #[test]
    fn sphere_is_radial() {
        let x = nearest_on_axis_aligned(DVec3::splat(2.0), DVec3::new(3.0, -4.0, 12.0));
        let expect = DVec3::new(3.0, -4.0, 12.0) * (2.0 / 13.0);
        assert!((x - expect).length() < 1e-14, "{x}");
    }

    #[test]
    fn axis_points_have_the_textbook_answers() {
        let r = DVec3::new(3.0, 2.0, 1.0);
        // Outside on the largest axis: the vertex of that axis.
        assert!(
            (nearest_on_axis_aligned(r, DVec3::new(5.0, 0.0, 0.0)) - DVec3::new(3.0, 0.0, 0.0))
                .length()
                < 1e-15
        );
        // The center: the end of the smallest axis, distance 1.
        let c = nearest_on_axis_aligned(r, DVec3::ZERO);
        assert!((c.length() - 1.0).abs() < 1e-15 && c.z.abs() == 1.0, "{c}");
        // Inside on the largest axis near the center: off the axis, at the evolute formula
        // x0 = e0² y0 / (e0² - e2²) = 9 * 0.4 / 8 = 0.45.
        let p = nearest_on_axis_aligned(r, DVec3::new(0.4, 0.0, 0.0));
        assert!((p.x - 0.45).abs() < 1e-14 && p.y.abs() < 1e-15, "{p}");
        assert!(((p / r).length_squared() - 1.0).abs() < 1e-14);
    }
}
