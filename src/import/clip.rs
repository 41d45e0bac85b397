//! Animation clips: keyframed local transforms of nodes, sampled at any time.
//!
//! A clip is a set of channels; each channel keys one property (translation, rotation or scale)
//! of one node at increasing times, with one of glTF's three interpolations:
//!
//! - `STEP`: the value of the last key at or before `t`;
//! - `LINEAR`: vectors are lerped, rotations *slerped* (constant angular speed along the great
//!   arc; a normalized lerp bends the timing and would not match a reference that slerps);
//! - `CUBICSPLINE`: a cubic Hermite spline per segment, with the in- and out-tangents stored
//!   beside each key (glTF 2.0 spec, Appendix C); rotations are normalized afterwards.
//!
//! Times outside a channel's keys clamp to its first or last key. Sampling runs in f64 and the
//! result is rounded once to f32, so the interpolation itself adds no visible error.

use glam::{Affine3A, DQuat, DVec3, DVec4, Quat, Vec3, Vec4};

/// A node's local transform in glTF's order: `T(translation) * R(rotation) * S(scale)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LocalTrs {
    /// The node's `translation`, in its parent's frame (glTF units, metres by convention).
    pub translation: Vec3,
    /// The node's `rotation`, a unit quaternion (glTF stores it `xyzw`).
    pub rotation: Quat,
    /// The node's `scale` per local axis; `(1, 1, 1)` when the file gives none.
    pub scale: Vec3,
}

impl LocalTrs {
    /// No translation, no rotation, unit scale: glTF's default for a node without TRS.
    pub const IDENTITY: LocalTrs = LocalTrs {
        translation: Vec3::ZERO,
        rotation: Quat::IDENTITY,
        scale: Vec3::ONE,
    };

    /// `T * R * S` in f32.
    pub fn to_affine(&self) -> Affine3A {
        Affine3A::from_scale_rotation_translation(self.scale, self.rotation, self.translation)
    }

    /// `T * R * S` in f64 (for accumulating long chains of transforms).
    pub fn to_daffine(&self) -> glam::DAffine3 {
        glam::DAffine3::from_scale_rotation_translation(
            self.scale.as_dvec3(),
            self.rotation.as_dquat(),
            self.translation.as_dvec3(),
        )
    }
}

/// How a channel interpolates between keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// glTF `STEP`: holds the last key at or before `t`.
    Step,
    /// glTF `LINEAR`: lerp for vectors, slerp for rotations.
    Linear,
    /// glTF `CUBICSPLINE`: Hermite spline through the keys with stored in/out tangents.
    CubicSpline,
}

/// The node property a channel animates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ChannelTarget {
    /// glTF target path `translation`: values are `xyz` (`w` unused).
    Translation,
    /// glTF target path `rotation`: values are unit quaternions `xyzw`.
    Rotation,
    /// glTF target path `scale`: values are `xyz` (`w` unused).
    Scale,
}

/// One keyed property of one joint node.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// Index into the asset's joint hierarchy (`GltfAsset::joints`).
    pub joint: usize,
    /// Which of the joint's translation, rotation or scale the values replace.
    pub target: ChannelTarget,
    /// The glTF sampler's interpolation between keys.
    pub interpolation: Interpolation,
    /// Key times in seconds, strictly increasing.
    pub times: Vec<f32>,
    /// One value per key (`xyz` for vectors, `xyzw` for unit quaternions); for CUBICSPLINE three
    /// per key, in the file's order: in-tangent, value, out-tangent.
    pub values: Vec<Vec4>,
}

impl Channel {
    /// The value at key `k` (skipping the tangents of a cubic spline).
    fn key(&self, k: usize) -> DVec4 {
        match self.interpolation {
            Interpolation::CubicSpline => self.values[3 * k + 1].as_dvec4(),
            _ => self.values[k].as_dvec4(),
        }
    }

    /// The channel's value at time `t` (f64; quaternions `xyzw`, unit length).
    pub fn sample(&self, t: f32) -> DVec4 {
        let n = self.times.len();
        let last = n - 1;
        let v = if t <= self.times[0] {
            self.key(0)
        } else if t >= self.times[last] {
            self.key(last)
        } else {
            // times[k] <= t < times[k+1]; the two guards above make 0 <= k < last.
            let k = self.times.partition_point(|&x| x <= t) - 1;
            let (t0, t1) = (self.times[k] as f64, self.times[k + 1] as f64);
            let dt = t1 - t0;
            let u = (t as f64 - t0) / dt;
            match self.interpolation {
                Interpolation::Step => self.key(k),
                Interpolation::Linear => match self.target {
                    ChannelTarget::Rotation => slerp(self.key(k), self.key(k + 1), u),
                    _ => self.key(k).lerp(self.key(k + 1), u),
                },
                Interpolation::CubicSpline => {
                    let p0 = self.values[3 * k + 1].as_dvec4();
                    let m0 = self.values[3 * k + 2].as_dvec4() * dt; // out-tangent of key k
                    let p1 = self.values[3 * (k + 1) + 1].as_dvec4();
                    let m1 = self.values[3 * (k + 1)].as_dvec4() * dt; // in-tangent of key k+1
                    let (u2, u3) = (u * u, u * u * u);
                    p0 * (2.0 * u3 - 3.0 * u2 + 1.0)
                        + m0 * (u3 - 2.0 * u2 + u)
                        + p1 * (-2.0 * u3 + 3.0 * u2)
                        + m1 * (u3 - u2)
                }
            }
        };
        match self.target {
            ChannelTarget::Rotation => normalize_quat(v),
            _ => v,
        }
    }
}

/// `a` to `b` along the shorter great arc, at constant angular speed.
fn slerp(a: DVec4, b: DVec4, u: f64) -> DVec4 {
    // q and -q are the same rotation: take the nearer sign so the arc is the short one.
    let b = if a.dot(b) < 0.0 { -b } else { b };
    // Half the angle between them, from chord lengths: accurate for tiny and large angles alike,
    // where acos(dot) loses digits near 1.
    let theta = 2.0 * (a - b).length().atan2((a + b).length());
    let s = theta.sin();
    if s < 1e-12 {
        return normalize_quat(a.lerp(b, u));
    }
    normalize_quat(a * (((1.0 - u) * theta).sin() / s) + b * ((u * theta).sin() / s))
}

fn normalize_quat(q: DVec4) -> DVec4 {
    let l = q.length();
    if l > 0.0 && l.is_finite() {
        q / l
    } else {
        DVec4::new(0.0, 0.0, 0.0, 1.0)
    }
}

/// A named animation: channels over the joint hierarchy.
#[derive(Clone, Debug, PartialEq)]
pub struct Clip {
    /// The glTF animation's name (`animation<a>` when unnamed, `#<a>` added to a repeat).
    pub name: String,
    /// Its joint channels; morph-weight channels are dropped at load.
    pub channels: Vec<Channel>,
    /// Earliest and latest key time over all channels, seconds.
    pub start: f32,
    /// Latest key time over all channels, seconds; also the clip's `duration`.
    pub end: f32,
}

impl Clip {
    /// The clip's length as players report it: its last key time (clips start at 0 or later).
    pub fn duration(&self) -> f32 {
        self.end
    }

    /// Local transforms of every joint at time `t`: the rest transform, overwritten by every
    /// property this clip animates.
    pub fn sample(&self, rest: &[LocalTrs], t: f32) -> Vec<LocalTrs> {
        let mut locals = rest.to_vec();
        for ch in &self.channels {
            let v = ch.sample(t);
            let local = &mut locals[ch.joint];
            match ch.target {
                ChannelTarget::Translation => {
                    local.translation = DVec3::new(v.x, v.y, v.z).as_vec3();
                }
                ChannelTarget::Scale => local.scale = DVec3::new(v.x, v.y, v.z).as_vec3(),
                ChannelTarget::Rotation => {
                    local.rotation = DQuat::from_xyzw(v.x, v.y, v.z, v.w).as_quat();
                }
            }
        }
        locals
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn channel(
        target: ChannelTarget,
        interpolation: Interpolation,
        times: &[f32],
        values: &[Vec4],
    ) -> Channel {
        Channel {
            joint: 0,
            target,
            interpolation,
            times: times.to_vec(),
            values: values.to_vec(),
        }
    }

    #[test]
    fn linear_translation_lerps_and_clamps() {
        let c = channel(
            ChannelTarget::Translation,
            Interpolation::Linear,
            &[1.0, 3.0],
            &[
                Vec4::new(0.0, 0.0, 0.0, 0.0),
                Vec4::new(2.0, -4.0, 8.0, 0.0),
            ],
        );
        assert_eq!(c.sample(2.0).truncate(), DVec3::new(1.0, -2.0, 4.0));
        assert_eq!(c.sample(2.5).truncate(), DVec3::new(1.5, -3.0, 6.0));
        assert_eq!(c.sample(0.0).truncate(), DVec3::ZERO);
        assert_eq!(c.sample(9.0).truncate(), DVec3::new(2.0, -4.0, 8.0));
    }

    #[test]
    fn step_holds_the_previous_key() {
        let c = channel(
            ChannelTarget::Scale,
            Interpolation::Step,
            &[0.0, 1.0, 2.0],
            &[Vec4::splat(1.0), Vec4::splat(2.0), Vec4::splat(3.0)],
        );
        assert_eq!(c.sample(0.999).x, 1.0);
        assert_eq!(c.sample(1.0).x, 2.0);
        assert_eq!(c.sample(1.5).x, 2.0);
        assert_eq!(c.sample(2.5).x, 3.0);
    }

    #[test]
    fn linear_rotation_slerps_at_constant_angular_speed() {
        // 0 -> 170 degrees about Y: slerp gives exactly 170*u; nlerp would lag mid-way by degrees.
        let q1 = Quat::from_rotation_y(170f32.to_radians());
        let c = channel(
            ChannelTarget::Rotation,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[Vec4::W, Vec4::from(q1)],
        );
        for &u in &[0.1f32, 0.25, 0.5, 0.8] {
            let v = c.sample(u);
            let q = DQuat::from_xyzw(v.x, v.y, v.z, v.w);
            let expect = DQuat::from_rotation_y((170.0 * u as f64).to_radians());
            assert!(
                q.dot(expect).abs() > 1.0 - 1e-12,
                "u={u}: {q:?} vs {expect:?}"
            );
        }
        // The shorter arc: keys q and -q' interpolate as q and q'.
        let c2 = channel(
            ChannelTarget::Rotation,
            Interpolation::Linear,
            &[0.0, 1.0],
            &[Vec4::W, -Vec4::from(q1)],
        );
        let (a, b) = (c.sample(0.3), c2.sample(0.3));
        assert!(a.dot(b).abs() > 1.0 - 1e-12);
    }

    #[test]
    fn cubic_spline_is_the_hermite_curve() {
        // A cubic p(t) = t^3 on [0, 2] is reproduced exactly by Hermite with its true tangents.
        let p = |t: f32| t * t * t;
        let dp = |t: f32| 3.0 * t * t;
        let times = [0.0f32, 0.5, 2.0];
        let mut values = Vec::new();
        for &t in &times {
            values.push(Vec4::splat(dp(t))); // in-tangent
            values.push(Vec4::splat(p(t)));
            values.push(Vec4::splat(dp(t))); // out-tangent
        }
        let c = channel(
            ChannelTarget::Translation,
            Interpolation::CubicSpline,
            &times,
            &values,
        );
        for &t in &[0.1f32, 0.5, 0.7, 1.3, 1.99] {
            let got = c.sample(t).x;
            assert!((got - p(t) as f64).abs() < 1e-5, "t={t}: {got} vs {}", p(t));
        }
        assert_eq!(c.sample(5.0).x, 8.0);
    }
}
