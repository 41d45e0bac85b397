//! Small math shared by the CPU reference and the GPU mirror structs.
//!
//! Affine maps cross to the GPU as three row vectors (`Affine34`): `p' = (dot(r0, [p,1]),
//! dot(r1, [p,1]), dot(r2, [p,1]))`. The CPU reference evaluates them with exactly that
//! formula, so both sides round the same way up to FMA contraction.

pub(crate) mod vec3;

use bytemuck::{Pod, Zeroable};
use glam::{Affine3A, EulerRot, Mat3, Quat, Vec3};

/// An affine map as three rows of a 3x4 matrix. WGSL twin: `struct Affine34` in `common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Pod, Zeroable)]
pub struct Affine34 {
    /// Row `i` is `[m_i0, m_i1, m_i2, t_i]`: the linear part's row, then the translation.
    pub rows: [[f32; 4]; 3],
}
const _: () = assert!(std::mem::size_of::<Affine34>() == 48);

impl Affine34 {
    /// The identity map: `point(p) == p`.
    pub const IDENTITY: Affine34 = Affine34 {
        rows: [
            [1.0, 0.0, 0.0, 0.0],
            [0.0, 1.0, 0.0, 0.0],
            [0.0, 0.0, 1.0, 0.0],
        ],
    };

    /// The rows of glam's column-major `Affine3A` (exact: only copies, no arithmetic).
    pub fn from_affine(a: &Affine3A) -> Self {
        let m = a.matrix3;
        let t = a.translation;
        Affine34 {
            rows: [
                [m.x_axis.x, m.y_axis.x, m.z_axis.x, t.x],
                [m.x_axis.y, m.y_axis.y, m.z_axis.y, t.y],
                [m.x_axis.z, m.y_axis.z, m.z_axis.z, t.z],
            ],
        }
    }

    /// Back to glam's `Affine3A`, the exact inverse of `from_affine`.
    pub fn to_affine(&self) -> Affine3A {
        let r = &self.rows;
        Affine3A::from_mat3_translation(
            Mat3::from_cols(
                Vec3::new(r[0][0], r[1][0], r[2][0]),
                Vec3::new(r[0][1], r[1][1], r[2][1]),
                Vec3::new(r[0][2], r[1][2], r[2][2]),
            ),
            Vec3::new(r[0][3], r[1][3], r[2][3]),
        )
    }

    /// `dot(row, vec4(p, 1))` per row, the same expression as `affine_point` in WGSL.
    #[inline]
    pub fn point(&self, p: [f32; 3]) -> [f32; 3] {
        let r = &self.rows;
        [
            r[0][0] * p[0] + r[0][1] * p[1] + r[0][2] * p[2] + r[0][3],
            r[1][0] * p[0] + r[1][1] * p[1] + r[1][2] * p[2] + r[1][3],
            r[2][0] * p[0] + r[2][1] * p[1] + r[2][2] * p[2] + r[2][3],
        ]
    }

    /// Column `c` (0..3) of the linear part: the image of a local axis.
    #[inline]
    pub fn axis(&self, c: usize) -> [f32; 3] {
        [self.rows[0][c], self.rows[1][c], self.rows[2][c]]
    }
}

/// Three angles in degrees (a rig file's Euler angles and joint limits) in radians.
pub fn radians(deg: [f32; 3]) -> Vec3 {
    Vec3::from(deg) * (std::f32::consts::PI / 180.0)
}

/// `Rx(a) * Ry(b) * Rz(c)` from degrees (SPEC §1; glam's `EulerRot::XYZ`).
pub fn quat_from_euler_deg(deg: [f32; 3]) -> Quat {
    quat_from_euler_rad(radians(deg))
}

/// `Rx(a) * Ry(b) * Rz(c)` from radians.
pub fn quat_from_euler_rad(r: Vec3) -> Quat {
    Quat::from_euler(EulerRot::XYZ, r.x, r.y, r.z)
}

/// Degrees of a quaternion as intrinsic XYZ Euler angles (inverse of `quat_from_euler_deg`).
pub fn euler_deg_from_quat(q: Quat) -> [f32; 3] {
    let (a, b, c) = q.to_euler(EulerRot::XYZ);
    [a.to_degrees(), b.to_degrees(), c.to_degrees()]
}

/// A `[x, y, z]` array (the rig file's and the GPU structs' form) as a glam `Vec3`.
#[inline]
pub fn v3(a: [f32; 3]) -> Vec3 {
    Vec3::from(a)
}

/// `[p.x, p.y, p.z, w]`: a point or vector packed with a fourth value for a GPU `vec4`.
#[inline]
pub fn v4(p: Vec3, w: f32) -> [f32; 4] {
    [p.x, p.y, p.z, w]
}

/// A tiny deterministic PRNG (SplitMix64) so seeded test bodies need no extra dependency and
/// come out the same on every machine.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// Advances the state (the tuple's `u64`) and returns the next 64 uniform bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f32(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }
    /// Uniform in [lo, hi).
    pub fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next_f32()
    }
    /// Uniform integer in [0, n).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
    /// A point uniformly inside the unit ball.
    pub fn in_unit_ball(&mut self) -> Vec3 {
        loop {
            let p = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            if p.length_squared() <= 1.0 {
                return p;
            }
        }
    }
    /// A uniformly random unit vector.
    pub fn unit_vector(&mut self) -> Vec3 {
        loop {
            let p = self.in_unit_ball();
            let l = p.length();
            if l > 1e-3 {
                return p / l;
            }
        }
    }
}

/// A `BinaryHeap` entry that pops the smallest distance first, then the smallest index, so
/// that a Dijkstra search settles vertices in one deterministic order (`seams`,
/// `skin::clearance`) and a best-first walk opens the nearest box first (`crate::bvh`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Nearest(pub f32, pub u32);

impl Eq for Nearest {}

impl Ord for Nearest {
    fn cmp(&self, o: &Self) -> std::cmp::Ordering {
        o.0.total_cmp(&self.0).then(o.1.cmp(&self.1))
    }
}

impl PartialOrd for Nearest {
    fn partial_cmp(&self, o: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(o))
    }
}

/// Distance from `p` to the triangle `(a, b, c)` (its closest point by Voronoi region, as in
/// Ericson, *Real-Time Collision Detection* §5.1.5), in the order of operations of
/// `point_triangle_distance` in `common.wgsl`. A degenerate triangle gives the
/// distance to its nearest edge or corner.
pub fn point_triangle_distance(p: [f32; 3], a: [f32; 3], b: [f32; 3], c: [f32; 3]) -> f32 {
    use vec3::{add, dot, scale, sub};
    let len = |u: [f32; 3]| dot(u, u).sqrt();
    let along = |o: [f32; 3], e: [f32; 3], t: f32| add(o, scale(e, t));
    let ab = sub(b, a);
    let ac = sub(c, a);
    let ap = sub(p, a);
    let d1 = dot(ab, ap);
    let d2 = dot(ac, ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return len(ap);
    }
    let bp = sub(p, b);
    let d3 = dot(ab, bp);
    let d4 = dot(ac, bp);
    if d3 >= 0.0 && d4 <= d3 {
        return len(bp);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return len(sub(p, along(a, ab, d1 / (d1 - d3))));
    }
    let cp = sub(p, c);
    let d5 = dot(ab, cp);
    let d6 = dot(ac, cp);
    if d6 >= 0.0 && d5 <= d6 {
        return len(cp);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return len(sub(p, along(a, ac, d2 / (d2 - d6))));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return len(sub(
            p,
            along(b, sub(c, b), (d4 - d3) / ((d4 - d3) + (d5 - d6))),
        ));
    }
    let denom = va + vb + vc;
    if denom.is_nan() || denom <= 0.0 {
        // Degenerate (zero area): the nearest of its corners.
        return len(ap).min(len(bp)).min(len(cp));
    }
    let v = vb / denom;
    let w = vc / denom;
    len(sub(p, along(along(a, ab, v), ac, w)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_xyz_is_rx_ry_rz() {
        let (a, b, c) = (0.3f32, -0.7f32, 1.1f32);
        let q = quat_from_euler_rad(Vec3::new(a, b, c));
        let m = Mat3::from_rotation_x(a) * Mat3::from_rotation_y(b) * Mat3::from_rotation_z(c);
        let d = (Mat3::from_quat(q) - m).to_cols_array();
        assert!(d.iter().all(|x| x.abs() < 1e-6), "{d:?}");
        let back = euler_deg_from_quat(q);
        assert!((back[0] - a.to_degrees()).abs() < 1e-3);
        assert!((back[1] - b.to_degrees()).abs() < 1e-3);
        assert!((back[2] - c.to_degrees()).abs() < 1e-3);
    }

    #[test]
    fn affine34_round_trip_and_point() {
        let a = Affine3A::from_scale_rotation_translation(
            Vec3::new(1.0, 2.0, 0.5),
            Quat::from_rotation_y(0.4),
            Vec3::new(3.0, -1.0, 2.0),
        );
        let m = Affine34::from_affine(&a);
        let p = Vec3::new(0.2, -0.5, 1.5);
        let q = Vec3::from(m.point(p.into()));
        assert!((q - a.transform_point3(p)).length() < 1e-5);
        assert_eq!(m.to_affine(), a);
    }

    /// Against brute force: the smallest distance to a fine sampling of the triangle.
    #[test]
    fn point_triangle_distance_matches_sampling() {
        let mut rng = SplitMix64(9);
        for _ in 0..200 {
            let mut r = || {
                [
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ]
            };
            let (p, a, b, c) = (r(), r(), r(), r());
            let mut best = f32::MAX;
            let n = 200;
            for i in 0..=n {
                for j in 0..=(n - i) {
                    let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                    let q = [0, 1, 2].map(|k| a[k] + (b[k] - a[k]) * u + (c[k] - a[k]) * v);
                    let d = [0, 1, 2].map(|k| p[k] - q[k]);
                    best = best.min((d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt());
                }
            }
            let exact = point_triangle_distance(p, a, b, c);
            assert!(exact <= best + 1e-5, "{exact} > sampled {best}");
            assert!(best - exact < 0.02, "{exact} vs sampled {best}");
        }
    }
}
