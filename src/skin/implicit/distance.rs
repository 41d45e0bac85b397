//! Signed distances (negative inside) to the pieces the generated creatures are built from, and
//! their smooth union: spheres, capsules, round cones, ellipsoids and tori. Exact distances are
//! 1-Lipschitz, which lets `polygonize` skip the blocks the surface cannot reach.

use glam::{Quat, Vec3};

/// Polynomial smooth minimum (smooth union of two signed distances): equal to `min(a, b)` when
/// they differ by more than `k`, and rounds the crease within `k` of it, never above `min(a, b)`.
/// The result is as Lipschitz as its arguments (its weights on `a` and `b` sum to one).
#[inline]
pub fn smooth_min(a: f32, b: f32, k: f32) -> f32 {
    if k.is_nan() || k <= 0.0 {
        return a.min(b);
    }
    let h = (k - (a - b).abs()).max(0.0) / k;
    a.min(b) - h * h * k * 0.25
}

/// Signed distance to a sphere.
#[inline]
pub fn sphere(p: Vec3, center: Vec3, radius: f32) -> f32 {
    (p - center).length() - radius
}

/// Signed distance to a capsule: the points within `radius` of the segment `a`–`b`.
#[inline]
pub fn capsule(p: Vec3, a: Vec3, b: Vec3, radius: f32) -> f32 {
    let ab = b - a;
    let l2 = ab.length_squared();
    let t = if l2 > 0.0 {
        ((p - a).dot(ab) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).length() - radius
}

/// Exact signed distance to a tapered capsule ("round cone"): the convex hull of the sphere of
/// radius `ra` at `a` and of radius `rb` at `b`. When one sphere holds the other it is the
/// larger sphere.
pub fn round_cone(p: Vec3, a: Vec3, b: Vec3, ra: f32, rb: f32) -> f32 {
    let ba = b - a;
    let l2 = ba.length_squared();
    let rr = ra - rb;
    let a2 = l2 - rr * rr;
    if a2.is_nan() || a2 <= 0.0 {
        return if ra >= rb {
            sphere(p, a, ra)
        } else {
            sphere(p, b, rb)
        };
    }
    // After Inigo Quilez: distances to the cone's side and to the two caps, one square root.
    let il2 = 1.0 / l2;
    let pa = p - a;
    let y = pa.dot(ba);
    let z = y - l2;
    let x2 = (pa * l2 - ba * y).length_squared();
    let y2 = y * y * l2;
    let z2 = z * z * l2;
    let k = rr.signum() * rr * rr * x2;
    if z.signum() * a2 * z2 > k {
        return (x2 + z2).sqrt() * il2 - rb;
    }
    if y.signum() * a2 * y2 < k {
        return (x2 + y2).sqrt() * il2 - ra;
    }
    ((x2 * a2 * il2).sqrt() + y * rr) * il2 - ra
}

/// Approximate signed distance to an ellipsoid (`center`, `rotation`, semi-axes `radii`): exact
/// on the surface and of the right sign everywhere; off the surface it errs by a factor up to
/// about the ratio of the largest to the smallest radius (after Inigo Quilez).
pub fn ellipsoid(p: Vec3, center: Vec3, rotation: Quat, radii: Vec3) -> f32 {
    let q = rotation.inverse() * (p - center);
    let k0 = (q / radii).length();
    let k1 = (q / (radii * radii)).length();
    if k1 > 0.0 {
        k0 * (k0 - 1.0) / k1
    } else {
        -radii.min_element()
    }
}

/// Signed distance to a torus around the axis `axis` (unit) through `center`: `major` from the
/// center to the tube's middle, `minor` the tube's radius.
pub fn torus(p: Vec3, center: Vec3, axis: Vec3, major: f32, minor: f32) -> f32 {
    let q = p - center;
    let h = q.dot(axis);
    let radial = (q - axis * h).length() - major;
    (radial * radial + h * h).sqrt() - minor
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smooth_min_is_min_far_apart_and_below_min_near() {
        assert_eq!(smooth_min(1.0, 3.0, 0.5), 1.0);
        assert_eq!(smooth_min(3.0, -1.0, 0.5), -1.0);
        // Equal arguments: min - k/4.
        assert!((smooth_min(2.0, 2.0, 0.4) - 1.9).abs() < 1e-6);
        assert_eq!(smooth_min(2.0, 2.0, 0.0), 2.0);
    }

    /// The round cone against brute force: the distance to the hull of the two spheres is the
    /// smallest, over points c(u) on the axis, of |p - c(u)| - r(u) (minimised densely).
    #[test]
    fn round_cone_matches_brute_force() {
        let (a, b, ra, rb) = (
            Vec3::new(0.1, -0.2, 0.3),
            Vec3::new(1.2, 0.5, -0.1),
            0.3f32,
            0.12f32,
        );
        let mut rng = crate::math::SplitMix64(7);
        for _ in 0..200 {
            let p = Vec3::new(
                rng.range(-1.0, 2.0),
                rng.range(-1.0, 1.5),
                rng.range(-1.0, 1.0),
            );
            let brute = (0..=20000)
                .map(|i| {
                    let u = i as f32 / 20000.0;
                    (p - a.lerp(b, u)).length() - (ra + (rb - ra) * u)
                })
                .fold(f32::MAX, f32::min);
            let d = round_cone(p, a, b, ra, rb);
            // The minimum over spheres is the true distance outside; inside it is also the signed
            // distance to the hull boundary for a convex hull of spheres.
            assert!((d - brute).abs() < 2e-4, "p {p}: {d} vs {brute}");
        }
    }
}
