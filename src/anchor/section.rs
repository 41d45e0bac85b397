//! Locating a skin point in a muscle: which section holds it, and at which `(s, t, u)`
//! (SPEC §3–§4).
//!
//! Section `k` of a muscle maps `(s, t, u)` trilinearly between the corners of slices `k` and
//! `k+1` (`body::TriAffine`). A skin vertex anchored to the muscle keeps the parameters that
//! reproduce its rest position, `F_k(s, t, u) = x`, so that it follows the muscle's shape.
//! `TriAffine::inverse` solves that equation by Newton's method on the 3x3 system with the
//! analytic Jacobian (in f64, to a tolerance of 1e-7 of the muscle's rest length), here started
//! from the point's projection on the section's center line (`s = t = 0`).
//!
//! Every section's map is defined everywhere, so every section may give an answer; the right
//! one is the section whose `u` falls in `[0, 1]`, the one nearest the axis (smallest
//! `s² + t²`) when several do, as where a bent muscle's sections fan out.

use glam::Vec3;

use crate::body::muscle::{InverseResult, TriAffine};
use crate::layout::SliceFrame;

/// Where a point sits in a muscle: section `k` and its `(s, t, u)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionPoint {
    /// Section index within the muscle, `0..slices - 1` (between slices `k` and `k + 1`).
    pub section: usize,
    /// `(s, t, u)`: `s, t` across the slices (±1 at the corners), `u` along, 0 to 1 inside.
    pub stu: Vec3,
}

/// All sections of one muscle at one pose, ready to locate points.
#[derive(Clone, Debug)]
pub struct MuscleSections {
    /// Section `k`'s map `F_k`, from the frames of slices `k` and `k + 1`.
    pub sections: Vec<TriAffine>,
    /// Slice centers `C_k`: the center line that starting points are projected on.
    pub centers: Vec<Vec3>,
    /// Newton tolerance (absolute: 1e-7 of the rest length) and step limit.
    pub tolerance: f32,
    /// Newton steps allowed per section before it counts as not converged (20, SPEC §4).
    pub max_iterations: u32,
}

/// `u` within this of `[0, 1]` counts as inside the section: a point on a shared slice belongs
/// to both neighbours, and f32 rounding of `u` must not leave it in neither.
const U_SLACK: f32 = 1e-6;

impl MuscleSections {
    /// From one muscle's slice frames (at least two) and its rest axis length.
    pub fn new(frames: &[SliceFrame], rest_length: f32) -> MuscleSections {
        MuscleSections {
            sections: frames
                .windows(2)
                .map(|w| TriAffine::from_frames(&w[0], &w[1]))
                .collect(),
            centers: frames
                .iter()
                .map(|f| Vec3::new(f.center[0], f.center[1], f.center[2]))
                .collect(),
            tolerance: 1e-7 * rest_length,
            max_iterations: 20,
        }
    }

    /// The Newton start in section `k`: `s = t = 0`, `u` from the projection of `x` on the
    /// segment between the section's two slice centers.
    pub fn start(&self, k: usize, x: Vec3) -> Vec3 {
        let (a, b) = (self.centers[k].as_dvec3(), self.centers[k + 1].as_dvec3());
        let d = b - a;
        let l2 = d.length_squared();
        let u = if l2 > 0.0 {
            (x.as_dvec3() - a).dot(d) / l2
        } else {
            0.5
        };
        Vec3::new(0.0, 0.0, u as f32)
    }

    /// Solves `F_k(s, t, u) = x` from the default start.
    pub fn solve_in(&self, k: usize, x: Vec3) -> InverseResult {
        self.sections[k].inverse(x, self.start(k, x), self.tolerance, self.max_iterations)
    }

    /// Locates `x`: solves in every section and keeps the one whose `u` is in `[0, 1]` (several:
    /// the smallest `s² + t²`, then the lower section); none: the converged solution whose `u`
    /// is nearest to `[0, 1]` (for a point past an end of the muscle, the end section). `Err`
    /// carries the smallest residual reached when no section converged.
    pub fn locate(&self, x: Vec3) -> Result<SectionPoint, f32> {
        // Ranking key: (how far u is outside [0, 1], s² + t²), lexicographic.
        let mut best: Option<(f32, f32, SectionPoint)> = None;
        let mut smallest_error = f32::INFINITY;
        for k in 0..self.sections.len() {
            let r = self.solve_in(k, x);
            if !r.converged {
                smallest_error = smallest_error.min(r.error);
                continue;
            }
            let u = r.stu.z;
            let outside = (-u).max(u - 1.0).max(0.0);
            let outside = if outside <= U_SLACK { 0.0 } else { outside };
            let radial = r.stu.x * r.stu.x + r.stu.y * r.stu.y;
            let better = match &best {
                None => true,
                Some((o, q, _)) => outside < *o || (outside == *o && radial < *q),
            };
            if better {
                best = Some((
                    outside,
                    radial,
                    SectionPoint {
                        section: k,
                        stu: r.stu,
                    },
                ));
            }
        }
        match best {
            Some((_, _, p)) => Ok(p),
            None => Err(if smallest_error.is_finite() {
                smallest_error
            } else {
                f32::NAN
            }),
        }
    }
}
