//! Reading a glTF rig for anatomy: which skin each joint moves, which joints are left/right
//! twins, which child continues a chain, and the axis a joint's bone lies along.
//!
//! - **Weights.** A joint's *dominated* vertices are those whose largest skinning weight is
//!   its own: the skin that moves mostly with it. A joint with no weight at all moves no skin
//!   (the armature node, IK pole targets); it stays a segment but gets no component.
//! - **Twins.** Two joints are mirror twins when their rest positions mirror through the skin's
//!   plane of symmetry. The plane is `x = const` or `z = const` through the skin's box center,
//!   whichever pairs more joints (glTF is +Y up, so the creature faces along Z or along X).
//! - **Chains.** The child that *continues* a joint's chain is the one carrying the most skin
//!   below it, among children that are not a twin of a sibling (legs and ears branch off a
//!   chain, they do not continue it). A child may sit on the joint itself (the fox's armature,
//!   root and hips are stacked at one point; the horse's tail root starts exactly at the
//!   hips): the chain goes through it, and the bone aims at the first joint down the chain
//!   that is somewhere else. The spine is the chain from the heaviest root.
//! - **Detached continuations.** An IK rig often parents a foot to the armature instead of to
//!   the leg (the horse's `IKBackLeg.L` carries the fetlock and hoof, while the leg chain stops
//!   at `BackLowerLeg.L`). A chain-end joint is continued by such a joint when that joint hangs
//!   off the trunk above it (its parent is an ancestor of the chain end) and its head lies
//!   near the far end of the chain end's bone: the bone then aims at it and the limb goes on
//!   through it, muscles included.
//! - **Axes.** A joint's bone runs from the joint to the joint that continues its chain (a
//!   detached one included: `sinew fit` aims a chain end at it). A chain's last joint (a hoof,
//!   the head, a tail tip) has no such child: its bone runs from the joint toward the middle of its dominated skin, to 85% of that skin's reach, or, when
//!   that skin sits around the joint itself, along the skin's principal axis. A chain end that
//!   dominates almost no skin (an ear tip sharing its skin with the joint before it) uses the
//!   skin it carries a quarter or more of instead.

use glam::{Affine3A, DMat3, DVec3, Vec3};

use crate::body::Skeleton;
use crate::import::GltfAsset;

/// Fewest dominated vertices that define an axis or a principal frame.
pub const MIN_DOMINATED: usize = 3;

/// The weight on a joint that makes a vertex part of the skin it moves, for a chain end with
/// too little skin of its own.
pub const INFLUENCED_WEIGHT: f32 = 0.25;

/// How far toward the far end of a chain-end joint's skin its bone reaches.
const CHAIN_END_REACH: f32 = 0.85;

/// How near (in lengths of a chain end's bone) the end of that bone a detached joint's head
/// must lie to continue the chain.
pub const DETACHED_REACH: f32 = 0.5;

/// A joint's bone axis at rest, in world space.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// Where the bone starts: the joint's head, except for a chain end laid along its skin's
    /// principal axis.
    pub start: Vec3,
    /// Where it ends: the head of the joint the chain continues to, or a point inside a chain
    /// end's skin.
    pub end: Vec3,
}

impl Axis {
    /// Distance from `start` to `end`, skin units.
    pub fn length(&self) -> f32 {
        (self.end - self.start).length()
    }
    /// Unit direction from `start` to `end`; zero for a zero-length axis.
    pub fn dir(&self) -> Vec3 {
        (self.end - self.start).normalize_or_zero()
    }
    /// The point at parameter `u` along the axis: `start` at 0, `end` at 1, unclamped.
    pub fn at(&self, u: f32) -> Vec3 {
        self.start + (self.end - self.start) * u
    }
    /// Distance from `p` to the nearest point of the axis segment.
    pub fn distance_to(&self, p: Vec3) -> f32 {
        (p - self.at(self.param_of(p).clamp(0.0, 1.0))).length()
    }
    /// Parameter of the point of the axis line nearest to `p`.
    pub fn param_of(&self, p: Vec3) -> f32 {
        let d = self.end - self.start;
        (p - self.start).dot(d) / d.length_squared().max(f32::MIN_POSITIVE)
    }
}

/// The joint hierarchy of a glTF rig with what the skin says about it, at the bind pose.
pub struct Joints {
    /// glTF joint names, indexed like the skeleton's segments (every vector here is).
    pub names: Vec<String>,
    /// Parent joint index, `None` for a root; parents come before children.
    pub parent: Vec<Option<usize>>,
    /// Child joint indices of each joint, in ascending order.
    pub children: Vec<Vec<usize>>,
    /// Rest (bind) world transform and position of every joint.
    pub world: Vec<Affine3A>,
    /// The joint's bind-pose world position (the translation of `world`).
    pub head: Vec<Vec3>,
    /// Sum of the skinning weights on the joint, and on its whole subtree.
    pub weight: Vec<f32>,
    /// `weight` summed over the joint and all its descendants: the skin it carries.
    pub subtree_weight: Vec<f32>,
    /// Welded skin vertices whose largest weight is this joint's.
    pub dominated: Vec<Vec<u32>>,
    /// Welded skin vertices carrying at least [`INFLUENCED_WEIGHT`] of this joint.
    pub influenced: Vec<Vec<u32>>,
    /// The joint's mirror twin, if any.
    pub twin: Vec<Option<usize>>,
    /// Unit normal of the plane of symmetry (world X or Z).
    pub lateral: Vec3,
    /// Skin's box center (a point of the plane of symmetry).
    pub mid: Vec3,
    /// Lengths below this are "the same place" (1e-3 of the skin's extent).
    pub tolerance: f32,
}

impl Joints {
    /// Reads the joints of `skeleton` (the asset's bind pose) with the asset's skin weights over
    /// the welded skin `positions`; `extent` is the skin's box diagonal and sets `tolerance`.
    pub fn new(asset: &GltfAsset, skeleton: &Skeleton, positions: &[Vec3], extent: f32) -> Joints {
        let n = skeleton.len();
        let world = skeleton.rest_world();
        let head: Vec<Vec3> = world.iter().map(|w| w.translation.into()).collect();
        let parent: Vec<Option<usize>> = skeleton.segments.iter().map(|s| s.parent).collect();
        let mut children = vec![Vec::new(); n];
        for (i, p) in parent.iter().enumerate() {
            if let Some(p) = *p {
                children[p].push(i);
            }
        }

        let mut weight = vec![0.0f32; n];
        let mut dominated = vec![Vec::new(); n];
        let mut influenced = vec![Vec::new(); n];
        for v in 0..positions.len() {
            let mut best: Option<(usize, f32)> = None;
            for (k, w) in asset.influences.of(v) {
                let Some(&j) = asset.skin_joints.get(k as usize) else {
                    continue;
                };
                if w >= INFLUENCED_WEIGHT && influenced[j].last() != Some(&(v as u32)) {
                    influenced[j].push(v as u32);
                }
                if w > 0.0 {
                    weight[j] += w;
                    // Ties go to the lower joint index, so the split is deterministic.
                    if best.is_none_or(|(bj, bw)| w > bw || (w == bw && j < bj)) {
                        best = Some((j, w));
                    }
                }
            }
            if let Some((j, _)) = best {
                dominated[j].push(v as u32);
            }
        }
        // Parents come before children: accumulate subtree weights backwards.
        let mut subtree_weight = weight.clone();
        for i in (0..n).rev() {
            if let Some(p) = parent[i] {
                subtree_weight[p] += subtree_weight[i];
            }
        }

        let tolerance = 1e-3 * extent.max(f32::MIN_POSITIVE);
        let (lo, hi) = crate::skin::bounding_box(positions).unwrap_or((Vec3::ZERO, Vec3::ZERO));
        let mid = (lo + hi) * 0.5;
        let twins_across = |normal: Vec3| -> Vec<Option<usize>> {
            let mirror = |p: Vec3| p - normal * (2.0 * (p - mid).dot(normal));
            (0..n)
                .map(|i| {
                    if ((head[i] - mid).dot(normal)).abs() <= 10.0 * tolerance {
                        return None; // on the plane: its own mirror image
                    }
                    let m = mirror(head[i]);
                    (0..n).find(|&k| k != i && (head[k] - m).length() <= tolerance)
                })
                .collect()
        };
        let (tx, tz) = (twins_across(Vec3::X), twins_across(Vec3::Z));
        let count = |t: &[Option<usize>]| t.iter().filter(|x| x.is_some()).count();
        let (twin, lateral) = if count(&tz) > count(&tx) {
            (tz, Vec3::Z)
        } else {
            (tx, Vec3::X)
        };

        Joints {
            names: skeleton.segments.iter().map(|s| s.name.clone()).collect(),
            parent,
            children,
            world,
            head,
            weight,
            subtree_weight,
            dominated,
            influenced,
            twin,
            lateral,
            mid,
            tolerance,
        }
    }

    /// Number of joints (every per-joint vector has this length).
    pub fn len(&self) -> usize {
        self.names.len()
    }

    /// Whether the rig has no joints.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }

    /// Whether `c` and its twin are both children of the same joint (a left/right branch).
    pub fn is_branch(&self, c: usize) -> bool {
        self.twin[c].is_some_and(|t| self.parent[t] == self.parent[c])
    }

    /// The child that continues `j`'s chain (see the module docs).
    pub fn continuation(&self, j: usize) -> Option<usize> {
        self.children[j]
            .iter()
            .copied()
            .filter(|&c| self.subtree_weight[c] > 0.0 && !self.is_branch(c))
            // max_by keeps the last of equals; iterate so that the lower index wins ties.
            .rev()
            .max_by(|&a, &b| self.subtree_weight[a].total_cmp(&self.subtree_weight[b]))
    }

    /// The first joint down `j`'s chain that does not sit on `j` itself: where `j`'s bone
    /// points. Rigs often stack joints at one point (an armature, a root and the hips of the
    /// fox; a tail root on the horse's hips); such a stack is one place, and the bone of its
    /// top joint runs on to the next joint that is somewhere else.
    pub fn continuation_away(&self, j: usize) -> Option<usize> {
        let mut c = self.continuation(j)?;
        while (self.head[c] - self.head[j]).length() <= self.tolerance {
            c = self.continuation(c)?;
        }
        Some(c)
    }

    /// `j` and the joints that continue its chain, in order.
    pub fn chain_from(&self, j: usize) -> Vec<usize> {
        let mut chain = vec![j];
        while let Some(c) = self.continuation(*chain.last().expect("non-empty")) {
            chain.push(c);
        }
        chain
    }

    /// The spine: the chain from the root carrying the most skin.
    pub fn spine(&self) -> Vec<usize> {
        let root = (0..self.len())
            .filter(|&i| self.parent[i].is_none())
            .rev()
            .max_by(|&a, &b| self.subtree_weight[a].total_cmp(&self.subtree_weight[b]));
        root.map(|r| self.chain_from(r)).unwrap_or_default()
    }

    /// Whether `a` is `j` or one of its ancestors.
    pub fn is_ancestor_or_self(&self, a: usize, mut j: usize) -> bool {
        loop {
            if j == a {
                return true;
            }
            match self.parent[j] {
                Some(p) => j = p,
                None => return false,
            }
        }
    }

    /// The joint that continues chain-end `j` from elsewhere in the hierarchy, given `j`'s own
    /// bone axis (see the module docs): the nearest joint carrying skin whose parent is an
    /// ancestor of `j`, that is not itself on `j`'s path from the root, whose head lies within
    /// [`DETACHED_REACH`] of the axis' length from the axis' end and beyond its middle.
    pub fn detached_continuation(&self, j: usize, axis: &Axis) -> Option<usize> {
        if self.continuation(j).is_some() {
            return None;
        }
        let reach = DETACHED_REACH * axis.length();
        (0..self.len())
            .filter(|&k| {
                self.subtree_weight[k] > 0.0
                    && !self.is_ancestor_or_self(k, j)
                    && !self.is_ancestor_or_self(j, k)
                    && self.parent[k].is_some_and(|p| self.is_ancestor_or_self(p, j))
                    && (self.head[k] - axis.end).length() <= reach
                    && axis.param_of(self.head[k]) > 0.5
            })
            .min_by(|&a, &b| {
                (self.head[a] - axis.end)
                    .length()
                    .total_cmp(&(self.head[b] - axis.end).length())
            })
    }

    /// The axis of `j`'s bone at rest, or `None` when there is nothing to aim it at.
    pub fn axis(&self, j: usize, positions: &[Vec3]) -> Option<Axis> {
        let start = self.head[j];
        if let Some(c) = self.continuation_away(j) {
            return Some(Axis {
                start,
                end: self.head[c],
            });
        }
        // Too little skin of its own (an ear tip shares its skin with the joint before it):
        // the skin it carries a good share of instead.
        let d = if self.dominated[j].len() >= MIN_DOMINATED {
            &self.dominated[j]
        } else {
            &self.influenced[j]
        };
        if d.len() < MIN_DOMINATED {
            return None;
        }
        let pts: Vec<Vec3> = d.iter().map(|&v| positions[v as usize]).collect();
        let frame = principal_frame(&pts);
        let toward = frame.center - start;
        if toward.length() > 0.25 * frame.rms_radius {
            let dir = toward.normalize();
            let reach = pts
                .iter()
                .map(|&p| (p - start).dot(dir))
                .fold(0.0f32, f32::max);
            (reach > self.tolerance).then(|| Axis {
                start,
                end: start + dir * (CHAIN_END_REACH * reach),
            })
        } else {
            // The skin sits around the joint: lay the bone along its longest direction.
            let e = frame.axes[0];
            let (lo, hi) = pts.iter().fold((f32::MAX, f32::MIN), |(lo, hi), &p| {
                let s = (p - frame.center).dot(e);
                (lo.min(s), hi.max(s))
            });
            let h = 0.5 * (hi - lo) * CHAIN_END_REACH;
            let c = frame.center + e * (0.5 * (hi + lo));
            (h > self.tolerance).then(|| Axis {
                start: c - e * h,
                end: c + e * h,
            })
        }
    }
}

/// Centroid, principal axes (longest first, right-handed) and spread of a point set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PrincipalFrame {
    /// Centroid of the points.
    pub center: Vec3,
    /// Unit principal axes, by decreasing variance; `axes[2] = axes[0] × axes[1]`.
    pub axes: [Vec3; 3],
    /// Standard deviation along each axis.
    pub spread: [f32; 3],
    /// Root-mean-square distance of the points from the centroid.
    pub rms_radius: f32,
}

/// The principal frame of `points` (at least one), from the eigenvectors of their covariance.
pub fn principal_frame(points: &[Vec3]) -> PrincipalFrame {
    let n = points.len().max(1) as f64;
    let c = points.iter().map(|p| p.as_dvec3()).sum::<DVec3>() / n;
    let mut cov = DMat3::ZERO;
    for p in points {
        let d = p.as_dvec3() - c;
        cov += DMat3::from_cols(d * d.x, d * d.y, d * d.z);
    }
    cov *= 1.0 / n;
    let (values, vectors) = symmetric_eigen(cov);
    let mut axes = vectors.map(|v| v.as_vec3());
    // Right-handed, so that the frame is a rotation.
    axes[2] = axes[0].cross(axes[1]);
    PrincipalFrame {
        center: c.as_vec3(),
        axes,
        spread: values.map(|v| v.max(0.0).sqrt() as f32),
        rms_radius: (values.iter().sum::<f64>().max(0.0)).sqrt() as f32,
    }
}

/// Eigenvalues (descending) and unit eigenvectors of a symmetric 3x3 matrix, by cyclic Jacobi
/// rotations: each rotation zeroes one off-diagonal entry, and the off-diagonal mass falls
/// quadratically once small. Robust for repeated eigenvalues (any orthonormal basis of the
/// eigenspace comes out).
#[expect(
    clippy::needless_range_loop,
    reason = "row and column rotations by index, as in the textbook algorithm"
)]
pub fn symmetric_eigen(m: DMat3) -> ([f64; 3], [DVec3; 3]) {
    let mut a = m.to_cols_array_2d(); // a[col][row]; symmetric, so a[i][j] = a[j][i]
    let mut v = DMat3::IDENTITY.to_cols_array_2d();
    for _sweep in 0..50 {
        let off = a[0][1].powi(2) + a[0][2].powi(2) + a[1][2].powi(2);
        let scale = a[0][0].powi(2) + a[1][1].powi(2) + a[2][2].powi(2);
        if off <= 1e-30 * scale.max(1e-300) {
            break;
        }
        for (p, q) in [(0, 1), (0, 2), (1, 2)] {
            if a[p][q].abs() < 1e-300 {
                continue;
            }
            // The rotation angle that zeroes a[p][q] (Golub & Van Loan, Algorithm 8.4.1).
            let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
            let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
            let t = if theta == 0.0 { 1.0 } else { t };
            let c = 1.0 / (t * t + 1.0).sqrt();
            let s = t * c;
            for k in 0..3 {
                let (akp, akq) = (a[k][p], a[k][q]);
                a[k][p] = c * akp - s * akq;
                a[k][q] = s * akp + c * akq;
            }
            for k in 0..3 {
                let (apk, aqk) = (a[p][k], a[q][k]);
                a[p][k] = c * apk - s * aqk;
                a[q][k] = s * apk + c * aqk;
            }
            for k in 0..3 {
                // v's columns are the eigenvectors: v = v * J.
                let (vkp, vkq) = (v[p][k], v[q][k]);
                v[p][k] = c * vkp - s * vkq;
                v[q][k] = s * vkp + c * vkq;
            }
        }
    }
    let mut pairs: Vec<(f64, DVec3)> = (0..3).map(|i| (a[i][i], DVec3::from_array(v[i]))).collect();
    pairs.sort_by(|x, y| y.0.total_cmp(&x.0));
    (
        [pairs[0].0, pairs[1].0, pairs[2].0],
        [
            pairs[0].1.normalize(),
            pairs[1].1.normalize(),
            pairs[2].1.normalize(),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigen_of_a_rotated_diagonal() {
        let r = DMat3::from_quat(glam::DQuat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 0.7));
        let d = DMat3::from_diagonal(DVec3::new(5.0, 2.0, 0.5));
        let m = r * d * r.transpose();
        let (values, vectors) = symmetric_eigen(m);
        for (got, want) in values.iter().zip([5.0, 2.0, 0.5]) {
            assert!((got - want).abs() < 1e-12, "{values:?}");
        }
        for (i, v) in vectors.iter().enumerate() {
            // M v = λ v, and v is column i of R up to sign.
            assert!((m * *v - *v * values[i]).length() < 1e-12);
            assert!((v.dot(r.col(i)).abs() - 1.0).abs() < 1e-12);
        }
    }

    #[test]
    fn principal_frame_of_a_box_of_points() {
        // A 4 x 2 x 1 grid, turned: the axes come out along the turned edges, longest first.
        let q = glam::Quat::from_rotation_y(0.4);
        let mut pts = Vec::new();
        for i in 0..9 {
            for j in 0..5 {
                for k in 0..3 {
                    let p = Vec3::new(
                        i as f32 * 0.5 - 2.0,
                        j as f32 * 0.5 - 1.0,
                        k as f32 * 0.5 - 0.5,
                    );
                    pts.push(q * p + Vec3::new(1.0, 2.0, 3.0));
                }
            }
        }
        let f = principal_frame(&pts);
        assert!((f.center - Vec3::new(1.0, 2.0, 3.0)).length() < 1e-5);
        assert!((f.axes[0].dot(q * Vec3::X)).abs() > 1.0 - 1e-5);
        assert!((f.axes[1].dot(q * Vec3::Y)).abs() > 1.0 - 1e-5);
        assert!(f.axes[0].cross(f.axes[1]).dot(f.axes[2]) > 0.999);
    }
}
