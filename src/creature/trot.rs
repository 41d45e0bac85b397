//! A trot in place: the two-beat gait in which diagonal legs move together.
//!
//! One stride lasts `STRIDE_FRAMES` frames at 24 fps (about 0.83 s). Each leg follows the same
//! curves of its own phase `ψ`: the shoulder or hip swings as `cos 2πψ` (positive swings the
//! hoof backward), so from `ψ = 0` to `½` the leg travels forward (swing, hoof in the air, joints
//! folded by `lift(ψ)`), and from `½` to `1` it pushes back (stance, the fetlock sinking a little
//! under the load). Left-front and right-hind have `ψ = φ`, right-front and left-hind
//! `ψ = φ + ½`. Twice per stride one diagonal pair is at mid-stance: there the body is lowest,
//! so the root bobs at twice the stride frequency, and so do the neck and head, a little. The
//! tail and trunk sway once per stride, each tail segment a little later than the one before.
//!
//! The curves are sampled into `KEYS_PER_STRIDE` keys plus a closing key equal to the first,
//! interpolated with Catmull-Rom (`Interpolation::Smooth`) and looped. Every amplitude sits
//! well inside the joint limits of `anatomy`, with room for the spline's small overshoot.

use std::f32::consts::TAU;

use glam::Vec3;

use super::anatomy::{front_leg_segments, hind_leg_segments, Side, TAIL_SEGMENTS};
use crate::animation::{Animation, Interpolation, Key};
use crate::body::Skeleton;
use crate::math::radians;

/// Frames per second of the trot.
pub const FPS: f32 = 24.0;
/// Frames per stride (the loop length).
pub const STRIDE_FRAMES: usize = 20;
/// Keys per stride, evenly spaced (plus the closing key).
pub const KEYS_PER_STRIDE: usize = 10;

/// Amplitudes, degrees.
mod amp {
    /// Shoulder and hip swing: ± about the rest angle.
    pub const SHOULDER_SWING: f32 = 20.0;
    /// Hip swing: ± about the rest angle.
    pub const HIP_SWING: f32 = 18.0;
    /// Peak elbow flexion during swing (signs follow each joint's flexing direction).
    pub const ELBOW_FLEX: f32 = -45.0;
    /// Peak knee (carpus) flexion during swing.
    pub const KNEE_FLEX: f32 = 60.0;
    /// Peak stifle flexion during swing.
    pub const STIFLE_FLEX: f32 = 35.0;
    /// Peak hock flexion during swing.
    pub const HOCK_FLEX: f32 = -35.0;
    /// Peak fetlock flexion during swing.
    pub const FETLOCK_FLEX: f32 = 50.0;
    /// Fetlock sinking (dorsiflexion) at mid-stance.
    pub const FETLOCK_SINK: f32 = -15.0;
    /// Neck pitch bob (twice per stride).
    pub const NECK_BOB: f32 = 4.0;
    /// Head pitch bob (twice per stride; its sign opposite the neck's).
    pub const HEAD_BOB: f32 = -3.0;
    /// Neck yaw (once per stride).
    pub const NECK_YAW: f32 = 3.0;
    /// Tail yaw per tail segment, growing toward the tip.
    pub const TAIL_YAW: [f32; 3] = [8.0, 10.0, 12.0];
    /// Tail pitch bob.
    pub const TAIL_PITCH: f32 = 3.0;
    /// Trunk sway: pelvis roll.
    pub const PELVIS_ROLL: f32 = 2.0;
    /// Trunk sway: pelvis yaw.
    pub const PELVIS_YAW: f32 = 1.5;
    /// Trunk sway: yaw of each spine segment.
    pub const SPINE_YAW: f32 = 1.5;
}

/// Vertical bob of the root, skin units (twice per stride).
const ROOT_BOB: f32 = 0.012;

/// How far the joints fold at leg phase `ψ`: `sin²(2πψ)` while the leg swings forward
/// (`ψ` in `[0, ½)`), zero in stance. It is C1 and peaks at ¼, mid-swing.
pub fn lift(psi: f32) -> f32 {
    let s = (TAU * psi).sin();
    if psi.rem_euclid(1.0) < 0.5 {
        s * s
    } else {
        0.0
    }
}

/// The load on a leg at phase `ψ`: `sin²(2πψ)` in stance (`ψ` in `[½, 1)`), zero in swing.
pub fn load(psi: f32) -> f32 {
    let s = (TAU * psi).sin();
    if psi.rem_euclid(1.0) >= 0.5 {
        s * s
    } else {
        0.0
    }
}

/// The pose of the trot at stride phase `phi` in `[0, 1)`: per-segment angles (radians) and
/// translations, indexed as in `skeleton`.
pub fn pose_at(skeleton: &Skeleton, phi: f32) -> (Vec<Vec3>, Vec<Vec3>) {
    let n = skeleton.len();
    let mut angles = vec![Vec3::ZERO; n];
    let mut translations = vec![Vec3::ZERO; n];
    let mut set = |name: &str, a: [f32; 3]| {
        if let Some(i) = skeleton.index_of(name) {
            angles[i] = radians(a);
        }
    };
    let stride = (TAU * phi).sin();
    let bob = (2.0 * TAU * phi).cos();

    for (side, front_phase, hind_phase) in [(Side::Left, 0.0, 0.5), (Side::Right, 0.5, 0.0)] {
        let psi = phi + front_phase;
        let [shoulder, elbow, knee, fetlock] = front_leg_segments(side);
        set(
            &shoulder,
            [amp::SHOULDER_SWING * (TAU * psi).cos(), 0.0, 0.0],
        );
        set(&elbow, [amp::ELBOW_FLEX * lift(psi), 0.0, 0.0]);
        set(&knee, [amp::KNEE_FLEX * lift(psi), 0.0, 0.0]);
        set(
            &fetlock,
            [
                amp::FETLOCK_FLEX * lift(psi) + amp::FETLOCK_SINK * load(psi),
                0.0,
                0.0,
            ],
        );

        let psi = phi + hind_phase;
        let [hip, stifle, hock, fetlock] = hind_leg_segments(side);
        set(&hip, [amp::HIP_SWING * (TAU * psi).cos(), 0.0, 0.0]);
        set(&stifle, [amp::STIFLE_FLEX * lift(psi), 0.0, 0.0]);
        set(&hock, [amp::HOCK_FLEX * lift(psi), 0.0, 0.0]);
        set(
            &fetlock,
            [
                amp::FETLOCK_FLEX * lift(psi) + amp::FETLOCK_SINK * load(psi),
                0.0,
                0.0,
            ],
        );
    }

    set(
        "pelvis",
        [0.0, amp::PELVIS_YAW * stride, amp::PELVIS_ROLL * stride],
    );
    set("spine_1", [0.0, amp::SPINE_YAW * stride, 0.0]);
    set("spine_2", [0.0, amp::SPINE_YAW * stride, 0.0]);
    set("neck_1", [amp::NECK_BOB * bob, amp::NECK_YAW * stride, 0.0]);
    set(
        "neck_2",
        [amp::NECK_BOB * (2.0 * TAU * phi + 0.5).cos(), 0.0, 0.0],
    );
    set("head", [amp::HEAD_BOB * bob, 0.0, 0.0]);
    for (k, name) in TAIL_SEGMENTS.iter().enumerate() {
        // Each tail segment lags the one before: the sway travels down the tail.
        let lag = 0.6 * k as f32;
        set(
            name,
            [
                amp::TAIL_PITCH * (2.0 * TAU * phi - lag).cos(),
                amp::TAIL_YAW[k] * (TAU * phi - lag).sin(),
                0.0,
            ],
        );
    }
    if let Some(root) = skeleton.index_of("pelvis") {
        translations[root] = Vec3::new(0.0, ROOT_BOB * bob, 0.0);
    }
    (angles, translations)
}

/// One stride of the trot as a looping keyframe animation.
pub fn trot(skeleton: &Skeleton) -> Animation {
    let duration = STRIDE_FRAMES as f32 / FPS;
    let keys = (0..=KEYS_PER_STRIDE)
        .map(|k| {
            // The closing key takes phase 0 exactly, so it repeats the first key bit for bit.
            let phi = (k % KEYS_PER_STRIDE) as f32 / KEYS_PER_STRIDE as f32;
            let (angles, translations) = pose_at(skeleton, phi);
            Key {
                time: duration * k as f32 / KEYS_PER_STRIDE as f32,
                angles,
                translations,
            }
        })
        .collect();
    Animation {
        fps: FPS,
        interpolation: Interpolation::Smooth,
        looping: true,
        keys,
    }
}
