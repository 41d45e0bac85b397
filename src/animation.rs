//! Keyframe animation of the skeleton's joints (SPEC §6, §7).
//!
//! A key gives, at one time, every segment's joint angles (radians, X Y Z) and translation
//! offset; a segment a key does not name is at rest (zero) in it. Between keys each channel is
//! interpolated on its own, in angle space, which is the natural space of the 3-DOF revolute
//! joints and of their per-DOF limits:
//!
//! - `Linear`: straight lines between keys (kinks at the keys).
//! - `Smooth`: Catmull-Rom, a cubic Hermite spline through the keys whose velocity at key i is
//!   the finite difference `(p[i+1] - p[i-1]) / (t[i+1] - t[i-1])` of its neighbours, so the
//!   curve passes through every key with a continuous velocity (C1), also for uneven key
//!   spacing. At the ends of a non-looping animation the velocity is the one-sided difference.
//!
//! Before the first key the first key holds, after the last key the last. A looping animation
//! repeats the stretch from the first to the last key: its last key should repeat the first
//! pose (the closing key), and a smooth loop takes its velocity across the seam from the keys
//! on both sides of it, so a closed loop is C1 all the way round.
//!
//! Frames: frame k is the pose at time k / fps, and an animation has the frames 0 to the last
//! key's time (SPEC §7). Joint limits are not applied here: FK clamps and reports
//! (`Skeleton::clamp_pose`).

use glam::Vec3;

use crate::body::Pose;

/// How poses are interpolated between keys.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Straight lines between keys, per angle and offset component (rig file: `"linear"`).
    #[default]
    Linear,
    /// Catmull-Rom (cubic Hermite with finite-difference velocities).
    Smooth,
}

/// A pose at a time. `angles` and `translations` are indexed by segment; missing entries (a
/// shorter vector) are zero.
#[derive(Clone, Debug, PartialEq)]
pub struct Key {
    /// When this pose is reached, seconds (frame k is at k / fps).
    pub time: f32,
    /// Joint angles per segment, radians, intrinsic X then Y then Z (rig file: `angles_deg`).
    pub angles: Vec<Vec3>,
    /// Translation offsets per segment, skin units, in the segment's rest frame.
    pub translations: Vec<Vec3>,
}

/// Keys in strictly increasing time order (the rig loader checks this).
#[derive(Clone, Debug, PartialEq)]
pub struct Animation {
    /// Frames per second: frame k is at time k / fps (24 by default).
    pub fps: f32,
    /// How poses between keys are interpolated.
    pub interpolation: Interpolation,
    /// Whether times outside the first-to-last-key stretch wrap into it (else they clamp).
    pub looping: bool,
    /// The keys, strictly increasing in time; empty means the rest pose throughout.
    pub keys: Vec<Key>,
}

impl Default for Animation {
    /// No keys: the rest pose, one frame.
    fn default() -> Self {
        Animation {
            fps: 24.0,
            interpolation: Interpolation::Linear,
            looping: false,
            keys: Vec::new(),
        }
    }
}

/// Which of a key's two channels.
#[derive(Clone, Copy)]
enum Channel {
    Angles,
    Translations,
}

impl Key {
    fn value(&self, channel: Channel, segment: usize) -> Vec3 {
        let v = match channel {
            Channel::Angles => &self.angles,
            Channel::Translations => &self.translations,
        };
        v.get(segment).copied().unwrap_or(Vec3::ZERO)
    }
}

impl Animation {
    /// Number of frames: 0 to the last key's time at `fps` (one, the rest pose, without keys).
    pub fn frame_count(&self) -> usize {
        match self.keys.last() {
            None => 1,
            // The small slack keeps a last key at exactly k / fps from losing frame k to rounding.
            Some(last) => {
                ((last.time.max(0.0) as f64 * self.fps as f64 + 1e-4).floor() as usize) + 1
            }
        }
    }

    /// Time of frame `k`.
    pub fn frame_time(&self, k: usize) -> f32 {
        (k as f64 / self.fps as f64) as f32
    }

    /// The pose at `time` (seconds) for a skeleton of `segment_count` segments.
    pub fn sample(&self, segment_count: usize, time: f32) -> Pose {
        let mut pose = Pose::rest(segment_count);
        let Some(span) = self.locate(time) else {
            return pose;
        };
        for s in 0..segment_count {
            pose.angles[s] = self.eval(&span, Channel::Angles, s);
            pose.translations[s] = self.eval(&span, Channel::Translations, s);
        }
        pose
    }

    /// The pose of frame `k`.
    pub fn sample_frame(&self, segment_count: usize, k: usize) -> Pose {
        self.sample(segment_count, self.frame_time(k))
    }

    /// Time from the first key to the last.
    fn period(&self) -> f32 {
        match (self.keys.first(), self.keys.last()) {
            (Some(a), Some(b)) => b.time - a.time,
            _ => 0.0,
        }
    }

    /// Finds the key interval holding `time`, after wrapping (looping) or clamping it.
    fn locate(&self, time: f32) -> Option<Span> {
        let (first, last) = (self.keys.first()?, self.keys.last()?);
        let n = self.keys.len();
        let period = self.period();
        if n == 1 || period <= 0.0 {
            return Some(Span { i: 0, s: 0.0 });
        }
        let t = if self.looping {
            first.time + (time - first.time).rem_euclid(period)
        } else {
            time.clamp(first.time, last.time)
        };
        // Interval i: keys[i].time <= t < keys[i+1].time (the last interval also holds t = last).
        let i = self.keys.partition_point(|k| k.time <= t).clamp(1, n - 1) - 1;
        let h = self.keys[i + 1].time - self.keys[i].time;
        Some(Span {
            i,
            s: ((t - self.keys[i].time) / h).clamp(0.0, 1.0),
        })
    }

    fn eval(&self, span: &Span, channel: Channel, segment: usize) -> Vec3 {
        let i = span.i;
        let p0 = self.keys[i].value(channel, segment);
        if self.keys.len() == 1 {
            return p0;
        }
        let p1 = self.keys[i + 1].value(channel, segment);
        let s = span.s;
        match self.interpolation {
            Interpolation::Linear => p0 + (p1 - p0) * s,
            Interpolation::Smooth => {
                let h = self.keys[i + 1].time - self.keys[i].time;
                // Cubic Hermite basis on s in [0, 1], with the velocities (per second) times
                // the interval's length h.
                let (m0, m1) = (
                    self.velocity_over(i, h, channel, segment),
                    self.velocity_over(i + 1, h, channel, segment),
                );
                let (s2, s3) = (s * s, s * s * s);
                let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
                let h10 = s3 - 2.0 * s2 + s;
                let h01 = -2.0 * s3 + 3.0 * s2;
                let h11 = s3 - s2;
                p0 * h00 + m0 * h10 + p1 * h01 + m1 * h11
            }
        }
    }

    /// Catmull-Rom velocity at key `i` as the difference of its neighbours and their time
    /// distance `(dp, dt)`. Across a loop's seam the neighbours are taken from the other end
    /// (shifted by one period, skipping the closing key, which repeats the first).
    fn velocity_step(&self, i: usize, channel: Channel, segment: usize) -> (Vec3, f32) {
        let n = self.keys.len();
        let key = |j: usize| (self.keys[j].time, self.keys[j].value(channel, segment));
        let period = self.period();
        let (prev, next) = if i == 0 || i == n - 1 {
            if self.looping && n >= 3 {
                let (tp, pp) = key(n - 2);
                let (tn, pn) = key(1);
                // Seen from key 0 the previous key lies one period earlier; from the last key,
                // the next one lies one period later. Both give the same velocity.
                if i == 0 {
                    ((tp - period, pp), (tn, pn))
                } else {
                    ((tp, pp), (tn + period, pn))
                }
            } else if i == 0 {
                (key(0), key(1))
            } else {
                (key(n - 2), key(n - 1))
            }
        } else {
            (key(i - 1), key(i + 1))
        };
        (next.1 - prev.1, next.0 - prev.0)
    }

    /// The velocity at key `i` times `h`, a length no longer than the neighbours' time distance
    /// (an interval next to the key): `dp (h / dt)`, so that keys a hair apart (1e-40 s) give a
    /// bounded tangent instead of an infinite velocity times a tiny interval.
    fn velocity_over(&self, i: usize, h: f32, channel: Channel, segment: usize) -> Vec3 {
        let (dp, dt) = self.velocity_step(i, channel, segment);
        if dt > 0.0 {
            dp * (h / dt)
        } else {
            Vec3::ZERO
        }
    }
}

/// A position on the key timeline: interval `i` (keys i and i+1) at fraction `s`.
struct Span {
    i: usize,
    s: f32,
}

#[cfg(test)]
mod tests {
    use super::*;

    fn key(time: f32, a: [f32; 3], t: [f32; 3]) -> Key {
        Key {
            time,
            angles: vec![Vec3::from(a), Vec3::new(0.5, 0.0, 0.0)],
            translations: vec![Vec3::from(t)],
        }
    }

    fn anim(interpolation: Interpolation, looping: bool) -> Animation {
        Animation {
            fps: 10.0,
            interpolation,
            looping,
            keys: vec![
                key(0.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
                key(0.5, [1.0, -0.5, 0.25], [0.0, 2.0, 0.0]),
                key(1.25, [0.2, 0.3, -1.0], [1.0, 0.0, -1.0]),
                key(2.0, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]),
            ],
        }
    }

    fn close(a: Vec3, b: Vec3, tol: f32) -> bool {
        (a - b).abs().max_element() <= tol
    }

    #[test]
    fn linear_hits_keys_and_midpoints() {
        let a = anim(Interpolation::Linear, false);
        for k in &a.keys {
            let p = a.sample(3, k.time);
            assert_eq!(p.angles[0], k.angles[0], "at key {}", k.time);
            assert_eq!(p.translations[0], k.translations[0]);
            // Segment 1 is 0.5 in every key; segment 2 is in none (rest).
            assert_eq!(p.angles[1], Vec3::new(0.5, 0.0, 0.0));
            assert_eq!(p.angles[2], Vec3::ZERO);
            assert_eq!(p.translations[2], Vec3::ZERO);
        }
        // Midpoint of keys 1 and 2 (t = 0.875): the average.
        let p = a.sample(1, 0.875);
        assert!(
            close(p.angles[0], Vec3::new(0.6, -0.1, -0.375), 1e-6),
            "{}",
            p.angles[0]
        );
        assert!(close(p.translations[0], Vec3::new(0.5, 1.0, -0.5), 1e-6));
        // A quarter into the first interval (t = 0.125).
        let p = a.sample(1, 0.125);
        assert!(
            close(p.angles[0], Vec3::new(0.25, -0.125, 0.0625), 1e-6),
            "{}",
            p.angles[0]
        );
        // Clamped outside the keys.
        assert_eq!(a.sample(1, -1.0).angles[0], Vec3::ZERO);
        assert_eq!(a.sample(1, 5.0).translations[0], Vec3::ZERO);
    }

    #[test]
    fn smooth_passes_through_keys_and_is_c1() {
        let a = anim(Interpolation::Smooth, false);
        for k in &a.keys {
            let p = a.sample(1, k.time);
            assert!(
                close(p.angles[0], k.angles[0], 1e-6),
                "at key {}: {}",
                k.time,
                p.angles[0]
            );
            assert!(close(p.translations[0], k.translations[0], 1e-6));
        }
        // At the interior keys the velocity from the left and from the right both equal the
        // Catmull-Rom velocity (p[i+1] - p[i-1]) / (t[i+1] - t[i-1]). Second-order one-sided
        // differences stay inside one cubic piece each (the second derivative jumps at keys).
        let eps = 1e-3;
        let f = |t: f32| a.sample(1, t).angles[0];
        for i in 1..a.keys.len() - 1 {
            let t = a.keys[i].time;
            let left = (f(t) * 3.0 - f(t - eps) * 4.0 + f(t - 2.0 * eps)) / (2.0 * eps);
            let right = (f(t) * -3.0 + f(t + eps) * 4.0 - f(t + 2.0 * eps)) / (2.0 * eps);
            let expected = (a.keys[i + 1].angles[0] - a.keys[i - 1].angles[0])
                / (a.keys[i + 1].time - a.keys[i - 1].time);
            assert!(
                close(left, expected, 1e-3),
                "key {i}: left {left} vs {expected}"
            );
            assert!(
                close(right, expected, 1e-3),
                "key {i}: right {right} vs {expected}"
            );
        }
        // The same measurement tells a kink: linear interpolation is not C1 at key 1.
        let l = anim(Interpolation::Linear, false);
        let g = |t: f32| l.sample(1, t).angles[0];
        let t = l.keys[1].time;
        let left = (g(t) * 3.0 - g(t - eps) * 4.0 + g(t - 2.0 * eps)) / (2.0 * eps);
        let right = (g(t) * -3.0 + g(t + eps) * 4.0 - g(t + 2.0 * eps)) / (2.0 * eps);
        assert!(
            (left - right).abs().max_element() > 1.0,
            "linear: left {left}, right {right}"
        );
    }

    #[test]
    fn smooth_midpoint_matches_hermite_by_hand() {
        // Uniform keys at times 0, 1, 2, 3 with values 0, 1, 0, 1: the velocity at key 1 is
        // (0 - 0) / 2 = 0 and at key 2 is (1 - 1) / 2 = 0, so the middle interval is the
        // smoothstep from 1 down to 0: 1 - (3 s^2 - 2 s^3).
        let keys = [0.0f32, 1.0, 0.0, 1.0]
            .iter()
            .enumerate()
            .map(|(i, &v)| Key {
                time: i as f32,
                angles: vec![Vec3::splat(v)],
                translations: vec![],
            })
            .collect();
        let a = Animation {
            fps: 1.0,
            interpolation: Interpolation::Smooth,
            looping: false,
            keys,
        };
        let s = 0.25f32;
        let got = a.sample(1, 1.0 + s).angles[0].x;
        assert!(
            (got - (1.0 - (3.0 * s * s - 2.0 * s * s * s))).abs() < 1e-6,
            "{got}"
        );
        // First interval: velocity at key 0 is one-sided (1 - 0) / 1 = 1, at key 1 it is 0.
        // Hermite at s: h10 * 1 + h01 * 1.
        let got = a.sample(1, s).angles[0].x;
        let want = (s * s * s - 2.0 * s * s + s) + (-2.0 * s * s * s + 3.0 * s * s);
        assert!((got - want).abs() < 1e-6, "{got} vs {want}");
    }

    #[test]
    fn looping_wraps_time() {
        for interp in [Interpolation::Linear, Interpolation::Smooth] {
            let a = anim(interp, true);
            for &t in &[0.1f32, 0.6, 1.3, 1.9] {
                let base = a.sample(2, t);
                for k in [1.0f32, 2.0, -1.0, 7.0] {
                    let wrapped = a.sample(2, t + 2.0 * k);
                    // One period is 2 s; f32 time arithmetic rounds a little.
                    assert!(
                        close(wrapped.angles[0], base.angles[0], 1e-4),
                        "{interp:?} t {t} + {k} periods"
                    );
                    assert!(close(wrapped.translations[0], base.translations[0], 1e-4));
                }
            }
            // Without looping, time past the end holds the last key instead.
            let mut once = anim(interp, false);
            once.keys[3].angles[0] = Vec3::ONE;
            assert_eq!(once.sample(1, 2.1).angles[0], Vec3::ONE);
        }
    }

    #[test]
    fn smooth_loop_is_c1_across_the_seam() {
        let a = anim(Interpolation::Smooth, true);
        let eps = 1e-3;
        let f = |t: f32| a.sample(1, t).angles[0];
        // Second-order one-sided differences on each side of the seam at t = 2 (= t = 0).
        let v_end = (f(2.0) * 3.0 - f(2.0 - eps) * 4.0 + f(2.0 - 2.0 * eps)) / (2.0 * eps);
        let v_start = (f(0.0) * -3.0 + f(eps) * 4.0 - f(2.0 * eps)) / (2.0 * eps);
        // Both sides tend to (p[1] - p[n-2]) / (t[1] + period - t[n-2]).
        let expected = (a.keys[1].angles[0] - a.keys[2].angles[0]) / (0.5 + 2.0 - 1.25);
        assert!(close(v_end, expected, 1e-3), "{v_end} vs {expected}");
        assert!(close(v_start, expected, 1e-3), "{v_start} vs {expected}");
    }

    #[test]
    fn frame_count_covers_zero_to_last_key() {
        let a = anim(Interpolation::Linear, false);
        // 2 s at 10 fps: frames 0..=20.
        assert_eq!(a.frame_count(), 21);
        assert_eq!(a.frame_time(20), 2.0);
        let mut b = a.clone();
        b.fps = 24.0;
        b.keys.last_mut().unwrap().time = 1.0 / 24.0 * 7.0;
        assert_eq!(b.frame_count(), 8);
        assert_eq!(Animation::default().frame_count(), 1);
        assert_eq!(Animation::default().sample(2, 3.0), Pose::rest(2));
    }
}
