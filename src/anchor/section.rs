//! Inverting a muscle's tri-affine maps: which section holds a skin point, and at which
//! `(s, t, u)` (SPEC §3–§4).
//!
//! Section `k` of a muscle maps `(s, t, u)` trilinearly between the corners of slices `k` and
//! `k+1` (`body::TriAffine`). A skin vertex anchored to the muscle keeps the parameters that
//! reproduce its rest position, `F_k(s, t, u) = x`, so it follows the muscle's shape. The
//! equation is solved by Newton's method on the 3x3 system with the analytic Jacobian, from
//! the point's projection on the section's center line (`s = t = 0`). Each section's map is
//! defined everywhere, so every section may give an answer; the right one is the section whose
//! `u` falls in `[0, 1]`, the one nearest the axis (smallest `s² + t²`) if several do.
//!
//! This is an f64 twin of `TriAffine::inverse`: the tolerance is 1e-7 of the muscle's length,
//! below what f32 can resolve for a muscle far from the origin. The answer is rounded to f32
//! once, at the end, where the forward map reads it.

use glam::{DMat3, DVec3};

use crate::layout::SliceFrame;

/// The tri-affine map of one section in f64: corners of slice k, then slice k+1, each indexed
/// `(s>0) + 2 (t>0)` as in `SliceFrame::corners`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Section64 {
    pub corners: [[DVec3; 4]; 2],
}

/// The result of one Newton solve.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inverse {
    pub stu: DVec3,
    pub converged: bool,
    pub iterations: u32,
    /// `|F(stu) - x|` at the end.
    pub error: f64,
}

impl Section64 {
    pub fn from_frames(k: &SliceFrame, k1: &SliceFrame) -> Section64 {
        let c = |f: &SliceFrame| {
            f.corners
                .map(|p| DVec3::new(p[0] as f64, p[1] as f64, p[2] as f64))
        };
        Section64 {
            corners: [c(k), c(k1)],
        }
    }

    fn bilinear(&self, slice: usize, s: f64, t: f64) -> DVec3 {
        let (sm, sp) = ((1.0 - s) * 0.5, (1.0 + s) * 0.5);
        let (tm, tp) = ((1.0 - t) * 0.5, (1.0 + t) * 0.5);
        let p = &self.corners[slice];
        p[0] * (sm * tm) + p[1] * (sp * tm) + p[2] * (sm * tp) + p[3] * (sp * tp)
    }

    /// `F(s, t, u) = (1-u) B_k(s, t) + u B_{k+1}(s, t)`.
    pub fn eval(&self, stu: DVec3) -> DVec3 {
        self.bilinear(0, stu.x, stu.y) * (1.0 - stu.z) + self.bilinear(1, stu.x, stu.y) * stu.z
    }

    /// Columns dF/ds, dF/dt, dF/du.
    pub fn jacobian(&self, stu: DVec3) -> DMat3 {
        let (s, t, u) = (stu.x, stu.y, stu.z);
        let d_ds = |p: &[DVec3; 4]| ((p[1] - p[0]) * (1.0 - t) + (p[3] - p[2]) * (1.0 + t)) * 0.25;
        let d_dt = |p: &[DVec3; 4]| ((p[2] - p[0]) * (1.0 - s) + (p[3] - p[1]) * (1.0 + s)) * 0.25;
        let [p0, p1] = &self.corners;
        DMat3::from_cols(
            d_ds(p0) * (1.0 - u) + d_ds(p1) * u,
            d_dt(p0) * (1.0 - u) + d_dt(p1) * u,
            self.bilinear(1, s, t) - self.bilinear(0, s, t),
        )
    }

    /// Solves `F(s, t, u) = x` by Newton's method from `start`, halving a step that does not
    /// reduce the error. Stops below `tolerance`, at a singular Jacobian (the map folds there)
    /// or after `max_iterations`.
    pub fn inverse(&self, x: DVec3, start: DVec3, tolerance: f64, max_iterations: u32) -> Inverse {
        let mut stu = start;
        let mut residual = self.eval(stu) - x;
        let mut error = residual.length();
        let mut iterations = 0;
        while iterations < max_iterations && error > tolerance {
            iterations += 1;
            let j = self.jacobian(stu);
            // Singular relative to the columns' sizes: no well-defined step.
            let scale = j.x_axis.length() * j.y_axis.length() * j.z_axis.length();
            let det = j.determinant().abs();
            if det.is_nan() || det <= 1e-12 * scale {
                break;
            }
            let step = j.inverse() * residual;
            let mut lambda = 1.0;
            loop {
                let cand = stu - step * lambda;
                let cand_residual = self.eval(cand) - x;
                let cand_error = cand_residual.length();
                if cand_error < error || lambda < 1.0 / 64.0 {
                    stu = cand;
                    residual = cand_residual;
                    error = cand_error;
                    break;
                }
                lambda *= 0.5;
            }
            if !stu.is_finite() {
                break;
            }
        }
        let converged = error <= tolerance && stu.is_finite();
        Inverse {
            stu,
            converged,
            iterations,
            error,
        }
    }
}

/// Where a point sits in a muscle: section `k` and its `(s, t, u)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SectionPoint {
    pub section: usize,
    pub stu: DVec3,
}

/// All sections of one muscle at one pose, ready to locate points.
#[derive(Clone, Debug)]
pub struct MuscleSections {
    pub sections: Vec<Section64>,
    /// Slice centers `C_k`: the center line that starting points are projected on.
    pub centers: Vec<DVec3>,
    /// Newton tolerance (absolute, 1e-7 of the rest length by default) and step limit.
    pub tolerance: f64,
    pub max_iterations: u32,
}

/// `u` within this of `[0, 1]` counts as inside the section (a point on a shared slice
/// belongs to both neighbours; rounding must not leave it in neither).
const U_SLACK: f64 = 1e-9;

impl MuscleSections {
    /// From the muscle's slice frames (at least two) and its rest axis length.
    pub fn new(frames: &[SliceFrame], rest_length: f32) -> MuscleSections {
        let sections = frames
            .windows(2)
            .map(|w| Section64::from_frames(&w[0], &w[1]))
            .collect();
        let centers = frames
            .iter()
            .map(|f| DVec3::new(f.center[0] as f64, f.center[1] as f64, f.center[2] as f64))
            .collect();
        MuscleSections {
            sections,
            centers,
            tolerance: 1e-7 * rest_length as f64,
            max_iterations: 20,
        }
    }

    /// The Newton start in section `k`: `s = t = 0`, `u` from the projection of `x` on the
    /// segment between the two slice centers.
    pub fn start(&self, k: usize, x: DVec3) -> DVec3 {
        let (a, b) = (self.centers[k], self.centers[k + 1]);
        let d = b - a;
        let l2 = d.length_squared();
        let u = if l2 > 0.0 { (x - a).dot(d) / l2 } else { 0.5 };
        DVec3::new(0.0, 0.0, u)
    }

    /// Solves in section `k` from the default start.
    pub fn solve_in(&self, k: usize, x: DVec3) -> Inverse {
        self.sections[k].inverse(x, self.start(k, x), self.tolerance, self.max_iterations)
    }

    /// Locates `x`: solves in every section and keeps the one whose `u` is in `[0, 1]` (several:
    /// the smallest `s² + t²`, then the lower section); none: the converged solution whose `u`
    /// is nearest to `[0, 1]` (for a point past an end of the muscle, the end section). `Err`
    /// carries the smallest residual reached when no section converged.
    pub fn locate(&self, x: DVec3) -> Result<SectionPoint, f64> {
        // Ranking key: (distance of u outside [0, 1], s² + t²), compared lexicographically.
        let mut best: Option<(f64, f64, SectionPoint)> = None;
        let mut smallest_error = f64::INFINITY;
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
        best.map(|b| b.2).ok_or(if smallest_error.is_finite() {
            smallest_error
        } else {
            f64::NAN
        })
    }
}
