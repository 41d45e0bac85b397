//! The segment hierarchy and forward kinematics (SPEC §2.1).
//!
//! Each segment sits at a fixed `rest` transform in its parent's frame and turns about a joint
//! with three revolute degrees of freedom (intrinsic X, then Y, then Z). A pose gives every
//! segment its angles and an optional translation offset; angles past the joint limits are
//! clamped and every clamp is reported, never applied silently.

use glam::{Affine3A, Quat, Vec3};

use crate::math::quat_from_euler_rad;

/// One rigid part of the body: a node of the hierarchy with a 3-DOF joint to its parent.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// The segment's name from the rig file (for glTF rigs, the joint name clips match).
    pub name: String,
    /// Index of the parent segment; parents always come before their children.
    pub parent: Option<usize>,
    /// Rest position of the joint in the parent frame (world for a root), skin units.
    pub rest_translation: Vec3,
    /// Rest rotation in the parent frame.
    pub rest_rotation: Quat,
    /// Joint limits, radians, per DOF (X, Y, Z).
    pub limits_min: Vec3,
    /// Upper joint limits, radians, per DOF; `+inf` when the rig file gives no `limits_deg`.
    pub limits_max: Vec3,
}

/// The whole hierarchy, in an order where every parent precedes its children.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Skeleton {
    /// Segments in body order; indices here are the segment numbers used everywhere.
    pub segments: Vec<Segment>,
}

/// Joint angles (radians, XYZ) and translation offsets for every segment, by segment index.
#[derive(Clone, Debug, PartialEq)]
pub struct Pose {
    /// Joint angles per segment, radians, intrinsic X then Y then Z; clamped to limits in FK.
    pub angles: Vec<Vec3>,
    /// Offsets per segment, skin units, in its rest frame (after `rest_rotation`, before the
    /// angles); zero at rest.
    pub translations: Vec<Vec3>,
}

impl Pose {
    /// The rest pose: all angles and offsets zero.
    pub fn rest(segment_count: usize) -> Pose {
        Pose {
            angles: vec![Vec3::ZERO; segment_count],
            translations: vec![Vec3::ZERO; segment_count],
        }
    }
}

/// One joint angle that was outside its limits and was clamped.
#[derive(Clone, Debug, PartialEq)]
pub struct Clamp {
    /// Index in `Skeleton::segments` of the segment whose joint was clamped.
    pub segment: usize,
    /// 0, 1, 2 for the X, Y, Z degree of freedom.
    pub dof: usize,
    /// The requested angle and the angle used, radians.
    pub requested: f32,
    /// The angle FK used instead: `requested` clamped to `[limits_min, limits_max]`, radians.
    pub applied: f32,
}

impl Skeleton {
    /// Number of segments (the length every `Pose` vector should have).
    pub fn len(&self) -> usize {
        self.segments.len()
    }

    /// Whether the skeleton has no segments (an empty `Body::default()`).
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// Index of the first segment named `name`, or `None` when no segment has that name.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.segments.iter().position(|s| s.name == name)
    }

    /// Clamps a pose's angles to the joint limits and lists every clamp applied.
    pub fn clamp_pose(&self, pose: &Pose) -> (Vec<Vec3>, Vec<Clamp>) {
        let mut clamps = Vec::new();
        let angles = self
            .segments
            .iter()
            .enumerate()
            .map(|(i, seg)| {
                let requested = pose.angles.get(i).copied().unwrap_or(Vec3::ZERO);
                let mut applied = requested;
                for dof in 0..3 {
                    let v = requested[dof].clamp(seg.limits_min[dof], seg.limits_max[dof]);
                    if v != requested[dof] {
                        clamps.push(Clamp {
                            segment: i,
                            dof,
                            requested: requested[dof],
                            applied: v,
                        });
                    }
                    applied[dof] = v;
                }
                applied
            })
            .collect();
        (angles, clamps)
    }

    /// World transform of every segment:
    /// `world(s) = world(parent) * T(rest.t) * R(rest.r) * T(pose.t) * R_xyz(clamp(angles))`.
    pub fn forward_kinematics(&self, pose: &Pose) -> (Vec<Affine3A>, Vec<Clamp>) {
        let (angles, clamps) = self.clamp_pose(pose);
        let mut world: Vec<Affine3A> = Vec::with_capacity(self.segments.len());
        for (i, seg) in self.segments.iter().enumerate() {
            let offset = pose.translations.get(i).copied().unwrap_or(Vec3::ZERO);
            let local =
                Affine3A::from_rotation_translation(seg.rest_rotation, seg.rest_translation)
                    * Affine3A::from_rotation_translation(quat_from_euler_rad(angles[i]), offset);
            let w = match seg.parent {
                Some(p) => world[p] * local,
                None => local,
            };
            world.push(w);
        }
        (world, clamps)
    }

    /// World transforms at the rest pose.
    pub fn rest_world(&self) -> Vec<Affine3A> {
        self.forward_kinematics(&Pose::rest(self.len())).0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn chain() -> Skeleton {
        let seg = |name: &str, parent, t: Vec3| Segment {
            name: name.into(),
            parent,
            rest_translation: t,
            rest_rotation: Quat::IDENTITY,
            limits_min: Vec3::splat(-1.0),
            limits_max: Vec3::splat(1.0),
        };
        Skeleton {
            segments: vec![
                seg("root", None, Vec3::new(0.0, 1.0, 0.0)),
                seg("child", Some(0), Vec3::new(1.0, 0.0, 0.0)),
            ],
        }
    }

    #[test]
    fn fk_composes_parent_then_child() {
        let s = chain();
        let mut pose = Pose::rest(2);
        pose.angles[0] = Vec3::new(0.0, 0.0, std::f32::consts::FRAC_PI_2 * 0.5);
        let (w, clamps) = s.forward_kinematics(&pose);
        assert!(clamps.is_empty());
        // child origin: root at (0,1,0) rotated 45 deg about Z, then 1 along the rotated X.
        let p = w[1].transform_point3(Vec3::ZERO);
        let h = std::f32::consts::FRAC_1_SQRT_2;
        assert!((p - Vec3::new(h, 1.0 + h, 0.0)).length() < 1e-6, "{p}");
    }

    #[test]
    fn limits_clamp_and_are_counted() {
        let s = chain();
        let mut pose = Pose::rest(2);
        pose.angles[1] = Vec3::new(2.0, -3.0, 0.5);
        let (angles, clamps) = s.clamp_pose(&pose);
        assert_eq!(angles[1], Vec3::new(1.0, -1.0, 0.5));
        assert_eq!(clamps.len(), 2);
        assert_eq!(
            (clamps[0].segment, clamps[0].dof, clamps[0].applied),
            (1, 0, 1.0)
        );
        assert_eq!(
            (clamps[1].segment, clamps[1].dof, clamps[1].applied),
            (1, 1, -1.0)
        );
        // The clamped pose is what FK uses.
        let (w_req, n) = s.forward_kinematics(&pose);
        let mut clamped_pose = pose.clone();
        clamped_pose.angles[1] = angles[1];
        let (w_cl, n2) = s.forward_kinematics(&clamped_pose);
        assert_eq!(n.len(), 2);
        assert!(n2.is_empty());
        assert_eq!(w_req[1], w_cl[1]);
    }
}
