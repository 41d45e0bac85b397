//! Sizing components to the skin around them, and keeping them inside it.
//!
//! Everything is placed in world space at the rest pose, where the skin is, and moved into its
//! segment's frame at the end. Each kind has its own rule for how much of the room it takes:
//!
//! - **Bones** lie along their joint's axis; their cross radius is [`BONE_FRACTION`] of the
//!   skin's smallest distance from the axis, so a bone stays well inside even where the limb
//!   is thinnest.
//! - **Stuffing** is centered in the skin around a spine joint's dominated vertices and
//!   aligned with their principal axes; along each axis it takes [`STUFFING_FRACTION`] of the
//!   skin's half-chord, but never reaches past the dominated skin itself (so the slabs of
//!   consecutive spine joints overlap without each spanning the whole trunk).
//! - **Muscles** are inflated toward the overlying skin, the automation that Schneider &
//!   Wilhelms list as future work: every interior slice casts rays along its own X and Y
//!   directions, and the belly grows until the slice reaches [`MUSCLE_REACH`] of the skin's
//!   distance in each (the belly width sets the narrowest slice; per-slice scales let the
//!   others swell to their own room), and no slice grows wider than [`MAX_BELLY_RADIUS`] of
//!   the muscle's length.
//!
//! Then the check that nothing sticks out: an ellipsoid's surface is sampled
//! ([`ELLIPSOID_SAMPLES`] points), a muscle's drawn mesh is taken vertex by vertex, and every
//! point must be inside the skin by at least the margin (winding number, `fit::surface`). A
//! component that fails shrinks about its center by [`SHRINK`] and is tried again, at most
//! [`MAX_SHRINKS`] times.

use glam::{Affine3A, Mat3, Quat, Vec3};

use super::joints::{principal_frame, Axis, Joints};
use super::surface::{sphere_points, SkinSurface};
use crate::anchor::rest_slice_frames;
use crate::body::muscle::drawn_mesh;
use crate::body::{Body, Ellipsoid, Muscle, MuscleRest};
use crate::math::{euler_deg_from_quat, quat_from_euler_deg};
use crate::model::PackedMuscles;

/// A bone's cross radius as a fraction of the skin's smallest distance from its axis.
pub const BONE_FRACTION: f32 = 0.35;
/// Stuffing radii as a fraction of the skin's half-chord along each principal axis.
pub const STUFFING_FRACTION: f32 = 0.75;
/// How close to the skin a muscle slice may reach, as a fraction of the skin's distance from
/// the slice center along the slice's X and Y.
pub const MUSCLE_REACH: f32 = 0.8;
/// A muscle slice's radii stay below this fraction of the muscle's length: a muscle is a
/// spindle, not a ball, however much room a short one has around it.
pub const MAX_BELLY_RADIUS: f32 = 0.3;
/// The most a muscle slice's per-slice scale inflates it past the fusiform profile.
pub const MAX_SLICE_SCALE: f32 = 3.0;
/// Points sampled on an ellipsoid's surface for the inside test.
pub const ELLIPSOID_SAMPLES: usize = 256;
/// Factor a component shrinks by when it does not fit, and how often it may.
pub const SHRINK: f32 = 0.85;
/// Most shrinks before a component is given up (14 leave `0.85^14`, about 10 % of its size).
pub const MAX_SHRINKS: usize = 14;
/// Fewest dominated vertices a stuffing ellipsoid is fitted to.
pub const MIN_STUFFING_VERTICES: usize = 8;

/// What fitting needs to know about the skin and the rig.
pub struct Fitter<'a> {
    /// The rest skin for inside tests and clearances (winding number, distance).
    pub surface: &'a SkinSurface,
    /// Welded rest skin vertices, world space; joints' dominated lists index them.
    pub positions: &'a [Vec3],
    /// The glTF joints with their skin weights, axes and twins.
    pub joints: &'a Joints,
    /// Every tested point must be at least this far inside the skin.
    pub margin: f32,
    /// Points on the unit sphere mapped onto each ellipsoid for its inside test
    /// ([`ELLIPSOID_SAMPLES`] of them from `default_samples`).
    pub unit_sphere: Vec<Vec3>,
}

/// An ellipsoid in world space at rest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WorldEllipsoid {
    /// Centre, world space at the rest (bind) pose, skin units.
    pub center: Vec3,
    /// World orientation of its axes; for a bone, local Z runs along the bone.
    pub rotation: Quat,
    /// Semi-axis lengths along the rotated X, Y, Z, skin units.
    pub radii: Vec3,
}

impl WorldEllipsoid {
    /// Unit sphere to world: `T(center) R(rotation) S(radii)`.
    pub fn transform(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.radii, self.rotation, self.center)
    }

    /// The ellipsoid in the frame of a segment whose rest world transform is `segment`, its
    /// rotation rounded through XYZ degrees as the rig file stores it (so the fitted body and
    /// the body loaded back from the file are the same).
    pub fn to_local(&self, segment: &Affine3A) -> Ellipsoid {
        let inv = segment.inverse();
        let q = (Quat::from_mat3a(&inv.matrix3) * self.rotation).normalize();
        Ellipsoid {
            center: inv.transform_point3(self.center),
            rotation: quat_from_euler_deg(euler_deg_from_quat(q)),
            radii: self.radii,
        }
    }

    /// The cross radius of a bone (Z is its axis).
    pub fn cross_radius(&self) -> f32 {
        self.radii.x.min(self.radii.y)
    }
}

/// The rotation whose Z axis is `z` and whose X axis is `lateral` made perpendicular to it
/// (world up where `z` runs along `lateral`); Y = Z × X.
pub fn frame_along(z: Vec3, lateral: Vec3) -> Quat {
    let z = z.normalize();
    let mut x = lateral - z * lateral.dot(z);
    if x.length() < 0.3 {
        x = Vec3::Y - z * z.y;
    }
    let x = x.normalize();
    Quat::from_mat3(&Mat3::from_cols(x, z.cross(x), z)).normalize()
}

impl Fitter<'_> {
    /// The smallest clearance of `e`'s sampled surface (stops early below the margin).
    fn ellipsoid_clearance(&self, e: &WorldEllipsoid, stop: f32) -> f32 {
        let t = e.transform();
        let pts: Vec<Vec3> = self
            .unit_sphere
            .iter()
            .map(|&u| t.transform_point3(u))
            .collect();
        self.surface.min_clearance(&pts, stop)
    }

    /// Shrinks `e` about its center until its whole surface clears the margin; returns it with
    /// its clearance and the number of shrinks.
    pub fn shrink_inside(
        &self,
        mut e: WorldEllipsoid,
    ) -> Result<(WorldEllipsoid, f32, usize), String> {
        if !self.surface.contains(e.center) {
            return Err(format!("its center {} is outside the skin", e.center));
        }
        for shrinks in 0..=MAX_SHRINKS {
            // Exact whenever it clears the margin (see `SkinSurface::min_clearance`).
            let c = self.ellipsoid_clearance(&e, self.margin);
            if c >= self.margin {
                return Ok((e, c, shrinks));
            }
            e.radii *= SHRINK;
        }
        Err(format!(
            "still reaches within {} of the skin after shrinking to {:.0}% of its size",
            self.margin,
            100.0 * SHRINK.powi(MAX_SHRINKS as i32)
        ))
    }

    /// A bone along `axis`: covering 5%..95% of it, cross radius [`BONE_FRACTION`] of the
    /// skin's smallest distance from the axis.
    pub fn bone(&self, axis: &Axis) -> Result<(WorldEllipsoid, f32), String> {
        let length = axis.length();
        if length <= self.joints.tolerance {
            return Err("its axis has no length".into());
        }
        let nearest_skin = (0..=8)
            .map(|i| self.surface.distance(axis.at(0.15 + 0.7 * i as f32 / 8.0)))
            .fold(f32::INFINITY, f32::min);
        let half = 0.45 * length;
        let r = (BONE_FRACTION * nearest_skin).min(half);
        let e = WorldEllipsoid {
            center: axis.at(0.5),
            rotation: frame_along(axis.dir(), self.joints.lateral),
            radii: Vec3::new(r, r, half),
        };
        let (e, clearance, _) = self.shrink_inside(e)?;
        Ok((e, clearance))
    }

    /// Stuffing fitted to the skin that joint `j` dominates (see the module docs).
    pub fn stuffing(&self, j: usize) -> Result<(WorldEllipsoid, f32), String> {
        let d = &self.joints.dominated[j];
        if d.len() < MIN_STUFFING_VERTICES {
            return Err(format!(
                "dominates {} skin vertices; stuffing needs at least {MIN_STUFFING_VERTICES}",
                d.len()
            ));
        }
        let pts: Vec<Vec3> = d.iter().map(|&v| self.positions[v as usize]).collect();
        let frame = principal_frame(&pts);
        // Along each principal axis: the skin's distance either way, and how far the
        // dominated skin itself reaches from `c`.
        let chords = |c: Vec3| -> Result<[(f32, f32, f32); 3], String> {
            let mut out = [(0.0, 0.0, 0.0); 3];
            for (i, &e) in frame.axes.iter().enumerate() {
                let reach = pts
                    .iter()
                    .map(|&p| (p - c).dot(e).abs())
                    .fold(0.0f32, f32::max);
                match (
                    self.surface.ray_distance(c, e),
                    self.surface.ray_distance(c, -e),
                ) {
                    (Some(a), Some(b)) => out[i] = (a, b, reach),
                    _ => return Err(format!("a ray from {c} along {e} does not cross the skin")),
                }
            }
            Ok(out)
        };
        if !self.surface.contains(frame.center) {
            return Err(format!(
                "the middle of its skin, {}, is outside the skin",
                frame.center
            ));
        }
        // Center it in the skin's chord along each principal axis, but not beyond its own
        // skin: along a neck the chord runs on into the head and the chest.
        let mut center = frame.center;
        for (i, &(plus, minus, reach)) in chords(frame.center)?.iter().enumerate() {
            center += frame.axes[i] * (0.5 * (plus - minus)).clamp(-0.5 * reach, 0.5 * reach);
        }
        if !self.surface.contains(center) {
            center = frame.center;
        }
        let mut radii = [0.0f32; 3];
        for (i, &(plus, minus, reach)) in chords(center)?.iter().enumerate() {
            radii[i] = (STUFFING_FRACTION * plus.min(minus)).min(reach);
        }
        if radii.iter().any(|&r| r <= self.joints.tolerance) {
            return Err("its skin is flat: no room along one of its principal axes".into());
        }
        let e = WorldEllipsoid {
            center,
            rotation: Quat::from_mat3(&Mat3::from_cols(
                frame.axes[0],
                frame.axes[1],
                frame.axes[2],
            ))
            .normalize(),
            radii: Vec3::from(radii),
        };
        let (e, clearance, _) = self.shrink_inside(e)?;
        Ok((e, clearance))
    }

    /// Inflates `muscle` (ends already attached; its belly width and scales are replaced)
    /// toward the skin inside `body` (its bones), and checks its drawn mesh clears the margin.
    pub fn inflate(&self, body: &Body, mut muscle: Muscle) -> Result<(Muscle, f32), String> {
        let n = muscle.slices;
        if n < 3 {
            return Err(format!("{n} slices leave no belly to inflate"));
        }
        let frames = muscle_rest_frames(body, &muscle);
        let length = frames[0].y_axis[3];
        // Room per interior slice along its X and Y.
        let mut reach = vec![(0.0f32, 0.0f32); n];
        for (k, f) in frames.iter().enumerate().take(n - 1).skip(1) {
            let c = Vec3::new(f.center[0], f.center[1], f.center[2]);
            let x = Vec3::new(f.x_axis[0], f.x_axis[1], f.x_axis[2]);
            let y = Vec3::new(f.y_axis[0], f.y_axis[1], f.y_axis[2]);
            if !self.surface.contains(c) {
                return Err(format!("its axis leaves the skin (slice {k} at {c})"));
            }
            let room = |d: Vec3| match (
                self.surface.ray_distance(c, d),
                self.surface.ray_distance(c, -d),
            ) {
                (Some(a), Some(b)) => Ok(a.min(b)),
                _ => Err(format!("slice {k} at {c} has no skin around it")),
            };
            let cap = MAX_BELLY_RADIUS * length;
            let (rx, ry) = (room(x)?, room(y)?);
            if !(rx > 0.0 && ry > 0.0) {
                return Err(format!("slice {k} at {c} touches the skin"));
            }
            reach[k] = ((MUSCLE_REACH * rx).min(cap), (MUSCLE_REACH * ry).min(cap));
        }
        let interior = 1..n - 1;
        // Thickness follows the skin's cross-section around the belly.
        let mut ratios: Vec<f32> = interior.clone().map(|k| reach[k].1 / reach[k].0).collect();
        ratios.sort_by(f32::total_cmp);
        muscle.thickness_ratio = ratios[ratios.len() / 2].clamp(0.3, 1.0);
        // The widest belly for which every interior slice stays within reach (the fusiform
        // radius a_k is linear in the width w: a_k = base_k (1 - sin) + w/2 sin).
        let world =
            |a: &crate::body::Attachment| self.joints.world[a.segment].transform_point3(a.local);
        let e0 = (world(&muscle.origins[1]) - world(&muscle.origins[0])).length() * 0.5;
        let e1 = (world(&muscle.insertions[1]) - world(&muscle.insertions[0])).length() * 0.5;
        let mut width = f32::INFINITY;
        for k in interior.clone() {
            let u = muscle.u(k);
            let s = (std::f32::consts::PI * u).sin();
            let base = (e0 + (e1 - e0) * u) * (1.0 - s);
            let (ax, ay) = reach[k];
            width = width
                .min(2.0 * (ax - base) / s)
                .min(2.0 * (ay / muscle.thickness_ratio - base) / s);
        }
        if width.is_nan() || width <= 0.0 {
            return Err("no room: the skin is nearer than the muscle's ends are wide".into());
        }
        muscle.belly_width = width;
        muscle.scale.clear();
        let o = [world(&muscle.origins[0]), world(&muscle.origins[1])];
        let i = [world(&muscle.insertions[0]), world(&muscle.insertions[1])];
        let rest = MuscleRest::compute(&muscle, o[0], o[1], i[0], i[1]);
        let mut scale: Vec<[f32; 2]> = (0..n)
            .map(|k| {
                if interior.contains(&k) {
                    let (ax, ay) = reach[k];
                    [
                        (ax / rest.a0[k]).clamp(1.0, MAX_SLICE_SCALE),
                        (ay / rest.b0[k]).clamp(1.0, MAX_SLICE_SCALE),
                    ]
                } else {
                    [1.0, 1.0]
                }
            })
            .collect();
        for _ in 0..=MAX_SHRINKS {
            muscle.scale = scale.clone();
            let vertices = drawn_vertices(body, &muscle);
            let c = self.surface.min_clearance(&vertices, self.margin);
            if c >= self.margin {
                return Ok((muscle, c));
            }
            for s in &mut scale[1..n - 1] {
                s[0] *= SHRINK;
                s[1] *= SHRINK;
            }
        }
        Err(format!(
            "its belly still reaches within {} of the skin after shrinking",
            self.margin
        ))
    }
}

/// The rest slice frames of `muscle` on `body`'s skeleton.
pub fn muscle_rest_frames(body: &Body, muscle: &Muscle) -> Vec<crate::layout::SliceFrame> {
    let one = Body {
        skeleton: body.skeleton.clone(),
        rigids: body.rigids.clone(),
        bone_count: body.bone_count,
        muscles: vec![muscle.clone()],
    };
    rest_slice_frames(&one, &PackedMuscles::new(&one))
}

/// The vertices of `muscle`'s drawn mesh at rest on `body`'s skeleton.
pub fn drawn_vertices(body: &Body, muscle: &Muscle) -> Vec<Vec3> {
    drawn_mesh(&muscle_rest_frames(body, muscle), muscle.ring).0
}

/// `unit_sphere` points for a fitter: [`ELLIPSOID_SAMPLES`] of them.
pub fn default_samples() -> Vec<Vec3> {
    sphere_points(ELLIPSOID_SAMPLES)
}
