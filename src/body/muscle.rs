//! Muscles as deformed cylinders (SPEC §3, after Wilhelms & Van Gelder 1997).
//!
//! A muscle runs from two origin points on one bone to two insertion points on another. Its
//! axis is cut by `N` slices; each slice is an ellipse in a frame `(X_k, Y_k, Z)` whose radii
//! follow a fusiform profile at rest and shrink or swell with the axis length so that volume is
//! kept. Between two slices the muscle is a *tri-affine* (trilinear) map of the eight corners
//! `P_k(±1, ±1)`, `P_{k+1}(±1, ±1)`: a skin point anchored at `(s, t, u)` in a section follows
//! the muscle's shape as it changes.
//!
//! The per-frame slice computation itself lives in `cpu::slice_frames` (and its WGSL twin);
//! this module holds the static description, the rest profile, the tri-affine map with its
//! analytic Jacobian and inverse, and the drawn mesh.

use glam::{DMat3, DVec3, Mat3, Vec3};

use crate::layout::SliceFrame;

/// A parametric point on a bone (SPEC §2.3), resolved into the bone's segment frame.
#[derive(Clone, Debug, PartialEq)]
pub struct Attachment {
    /// Index of the bone in `Body::rigids`.
    pub bone: usize,
    /// The parameters from the rig file.
    pub at: Vec3,
    /// The bone's segment and the point in that segment's frame.
    pub segment: usize,
    /// The point `at` names on the bone, in the segment's frame (`Rigid::parametric_point`).
    pub local: Vec3,
}

/// A muscle as described in the rig file.
#[derive(Clone, Debug, PartialEq)]
pub struct Muscle {
    /// The muscle's name from the rig file, used in reports.
    pub name: String,
    /// The two origin points (slice 0 end, `u = 0`); their midpoint starts the axis.
    pub origins: [Attachment; 2],
    /// The two insertion points (last slice, `u = 1`); their midpoint ends the axis.
    pub insertions: [Attachment; 2],
    /// Number of slices N (>= 2); N - 1 sections.
    pub slices: usize,
    /// Vertices per slice of the drawn mesh (>= 3).
    pub ring: usize,
    /// Full width (twice the X radius) at mid-axis at rest before `scale`, skin units; the
    /// fusiform profile rises to it from the ends' half-spans.
    pub belly_width: f32,
    /// Rest Y radius over X radius of the profile, before `scale`; 0.6 by default.
    pub thickness_ratio: f32,
    /// Per-slice `[sx, sy]` radius scale, `offset` (slice frame) and twist (radians); empty = none.
    pub scale: Vec<[f32; 2]>,
    /// Per-slice shift of the slice centre along its X, Y and axis directions, skin units.
    pub offset: Vec<Vec3>,
    /// Per-slice twist of the slice frame about the axis, radians (rig file: `twist_deg`).
    pub twist: Vec<f32>,
    /// γ: interior radii scale by `(L0/L)^(γ/2)` as the axis length L changes; 1 keeps the
    /// volume, 0 keeps the rest radii.
    pub volume_exponent: f32,
}

impl Muscle {
    /// A muscle with the defaults of SPEC §3 (8 slices, ring 12, thickness 0.6, γ = 1).
    pub fn new(
        name: &str,
        origins: [Attachment; 2],
        insertions: [Attachment; 2],
        belly_width: f32,
    ) -> Muscle {
        Muscle {
            name: name.to_string(),
            origins,
            insertions,
            slices: 8,
            ring: 12,
            belly_width,
            thickness_ratio: 0.6,
            scale: Vec::new(),
            offset: Vec::new(),
            twist: Vec::new(),
            volume_exponent: 1.0,
        }
    }

    /// `u_k = k / (N-1)`.
    pub fn u(&self, k: usize) -> f32 {
        k as f32 / (self.slices - 1) as f32
    }
}

/// What is computed once at the rest pose: the rest axis length and rest radii per slice.
#[derive(Clone, Debug, PartialEq)]
pub struct MuscleRest {
    /// L0: distance between the origins' and the insertions' midpoints at rest, skin units.
    pub rest_length: f32,
    /// Rest X radius of each slice, skin units (fusiform profile times `scale[k][0]`).
    pub a0: Vec<f32>,
    /// Rest Y radius of each slice: `thickness_ratio` times the unscaled profile, times
    /// `scale[k][1]`.
    pub b0: Vec<f32>,
}

impl MuscleRest {
    /// From the rest world positions of origin1, origin2, insertion1, insertion2:
    /// `a0_k = lerp(e0, e1, u_k) + (w - lerp(e0, e1, u_k)) sin(pi u_k)`, `b0_k = ratio a0_k`,
    /// then the per-slice scale.
    pub fn compute(m: &Muscle, o1: Vec3, o2: Vec3, i1: Vec3, i2: Vec3) -> MuscleRest {
        let rest_length = ((i1 + i2) * 0.5 - (o1 + o2) * 0.5).length();
        let e0 = (o2 - o1).length() * 0.5;
        let e1 = (i2 - i1).length() * 0.5;
        let w = m.belly_width * 0.5;
        let mut a0 = Vec::with_capacity(m.slices);
        let mut b0 = Vec::with_capacity(m.slices);
        for k in 0..m.slices {
            let u = m.u(k);
            let base = e0 + (e1 - e0) * u;
            let mut a = base + (w - base) * (std::f32::consts::PI * u).sin();
            let mut b = m.thickness_ratio * a;
            if let Some([sx, sy]) = m.scale.get(k) {
                a *= sx;
                b *= sy;
            }
            a0.push(a);
            b0.push(b);
        }
        MuscleRest {
            rest_length,
            a0,
            b0,
        }
    }
}

/// The tri-affine map of one section: trilinear in 8 general corner points.
/// `corners[0]` are slice k's, `corners[1]` slice k+1's, each indexed `(s>0) + 2 (t>0)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriAffine {
    /// The eight corners `P(±1, ±1)` of the two bounding slices, in the frames' space (world).
    pub corners: [[Vec3; 4]; 2],
}

/// Bilinear weights of the corners at (s, t): `((1±s)/2)((1±t)/2)` in corner order.
#[inline]
pub fn bilinear_weights(s: f32, t: f32) -> [f32; 4] {
    let (sm, sp) = ((1.0 - s) * 0.5, (1.0 + s) * 0.5);
    let (tm, tp) = ((1.0 - t) * 0.5, (1.0 + t) * 0.5);
    [sm * tm, sp * tm, sm * tp, sp * tp]
}

/// Result of inverting a tri-affine map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InverseResult {
    /// The last Newton iterate `(s, t, u)`; `s, t` in about [-1, 1] inside the section, `u`
    /// in [0, 1] between its slices, though nothing clamps them.
    pub stu: Vec3,
    /// Whether `error` ended at or below the tolerance with a finite `stu`.
    pub converged: bool,
    /// Newton steps taken (at most `max_iterations`; 0 when `start` was already close enough).
    pub iterations: u32,
    /// |F(stu) - x| at the end.
    pub error: f32,
}

impl TriAffine {
    /// The section between slice frames `k` and `k1` (the next slice), from their corners.
    pub fn from_frames(k: &SliceFrame, k1: &SliceFrame) -> TriAffine {
        let c = |f: &SliceFrame| f.corners.map(|p| crate::math::vec3::point(&p));
        TriAffine {
            corners: [c(k), c(k1)],
        }
    }

    fn bilinear(&self, slice: usize, s: f32, t: f32) -> Vec3 {
        let w = bilinear_weights(s, t);
        let p = &self.corners[slice];
        p[0] * w[0] + p[1] * w[1] + p[2] * w[2] + p[3] * w[3]
    }

    /// `F(s, t, u) = (1-u) B_k(s, t) + u B_{k+1}(s, t)`.
    pub fn eval(&self, stu: Vec3) -> Vec3 {
        let (s, t, u) = (stu.x, stu.y, stu.z);
        self.bilinear(0, s, t) * (1.0 - u) + self.bilinear(1, s, t) * u
    }

    /// Columns dF/ds, dF/dt, dF/du, analytic.
    pub fn jacobian(&self, stu: Vec3) -> Mat3 {
        let (s, t, u) = (stu.x, stu.y, stu.z);
        let d_ds = |p: &[Vec3; 4]| ((p[1] - p[0]) * (1.0 - t) + (p[3] - p[2]) * (1.0 + t)) * 0.25;
        let d_dt = |p: &[Vec3; 4]| ((p[2] - p[0]) * (1.0 - s) + (p[3] - p[1]) * (1.0 + s)) * 0.25;
        let [p0, p1] = &self.corners;
        Mat3::from_cols(
            d_ds(p0) * (1.0 - u) + d_ds(p1) * u,
            d_dt(p0) * (1.0 - u) + d_dt(p1) * u,
            self.bilinear(1, s, t) - self.bilinear(0, s, t),
        )
    }

    /// Solves `F(s, t, u) = x` by Newton's method from `start`, with step halving when a step
    /// does not reduce the error. Runs in f64 so that tolerances near f32 rounding (SPEC §4 asks
    /// for ~1e-7 of the muscle length) are reachable; stops below `tolerance`.
    pub fn inverse(
        &self,
        x: Vec3,
        start: Vec3,
        tolerance: f32,
        max_iterations: u32,
    ) -> InverseResult {
        let c = self.corners.map(|s| s.map(|p| p.as_dvec3()));
        let bil = |k: usize, s: f64, t: f64| {
            let (sm, sp, tm, tp) = (
                (1.0 - s) * 0.5,
                (1.0 + s) * 0.5,
                (1.0 - t) * 0.5,
                (1.0 + t) * 0.5,
            );
            c[k][0] * (sm * tm) + c[k][1] * (sp * tm) + c[k][2] * (sm * tp) + c[k][3] * (sp * tp)
        };
        let eval = |p: DVec3| bil(0, p.x, p.y) * (1.0 - p.z) + bil(1, p.x, p.y) * p.z;
        let jac = |p: DVec3| {
            let (s, t, u) = (p.x, p.y, p.z);
            let d_ds =
                |q: &[DVec3; 4]| ((q[1] - q[0]) * (1.0 - t) + (q[3] - q[2]) * (1.0 + t)) * 0.25;
            let d_dt =
                |q: &[DVec3; 4]| ((q[2] - q[0]) * (1.0 - s) + (q[3] - q[1]) * (1.0 + s)) * 0.25;
            DMat3::from_cols(
                d_ds(&c[0]) * (1.0 - u) + d_ds(&c[1]) * u,
                d_dt(&c[0]) * (1.0 - u) + d_dt(&c[1]) * u,
                bil(1, s, t) - bil(0, s, t),
            )
        };
        let target = x.as_dvec3();
        let tol = tolerance as f64;
        let mut stu = start.as_dvec3();
        let mut err_v = eval(stu) - target;
        let mut err = err_v.length();
        let mut it = 0;
        while it < max_iterations && err > tol {
            it += 1;
            let j = jac(stu);
            if j.determinant().abs() < 1e-300 {
                break;
            }
            let step = j.inverse() * err_v;
            let mut lambda = 1.0f64;
            loop {
                let cand = stu - step * lambda;
                let cand_v = eval(cand) - target;
                let cand_err = cand_v.length();
                if cand_err < err || lambda < 1.0 / 64.0 {
                    stu = cand;
                    err_v = cand_v;
                    err = cand_err;
                    break;
                }
                lambda *= 0.5;
            }
            if !stu.is_finite() {
                break;
            }
        }
        InverseResult {
            stu: stu.as_vec3(),
            converged: err <= tol && stu.is_finite(),
            iterations: it,
            error: err as f32,
        }
    }
}

/// The drawn muscle: `ring` points per slice on `C_k + a_k cos θ X_k + b_k sin θ Y_k`, joined
/// between slices, each end capped by a fan around its center. Triangles face outward.
pub fn drawn_mesh(frames: &[SliceFrame], ring: usize) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let n = frames.len();
    let mut vertices = Vec::with_capacity(n * ring + 2);
    for f in frames {
        let c = Vec3::new(f.center[0], f.center[1], f.center[2]);
        let x = Vec3::new(f.x_axis[0], f.x_axis[1], f.x_axis[2]);
        let y = Vec3::new(f.y_axis[0], f.y_axis[1], f.y_axis[2]);
        let (a, b) = (f.center[3], f.x_axis[3]);
        for r in 0..ring {
            let th = std::f32::consts::TAU * r as f32 / ring as f32;
            vertices.push(c + x * (a * th.cos()) + y * (b * th.sin()));
        }
    }
    let mut triangles = Vec::new();
    let idx = |k: usize, r: usize| (k * ring + r % ring) as u32;
    for k in 0..n.saturating_sub(1) {
        for r in 0..ring {
            // Y = Z × X and θ runs X -> Y, so (k,r) (k,r+1) (k+1,r) winds outward along +Z.
            triangles.push([idx(k, r), idx(k, r + 1), idx(k + 1, r)]);
            triangles.push([idx(k, r + 1), idx(k + 1, r + 1), idx(k + 1, r)]);
        }
    }
    if n >= 1 {
        let c0 = vertices.len() as u32;
        let f0 = &frames[0];
        vertices.push(Vec3::new(f0.center[0], f0.center[1], f0.center[2]));
        let f1 = &frames[n - 1];
        vertices.push(Vec3::new(f1.center[0], f1.center[1], f1.center[2]));
        for r in 0..ring {
            triangles.push([c0, idx(0, r + 1), idx(0, r)]);
            triangles.push([c0 + 1, idx(n - 1, r), idx(n - 1, r + 1)]);
        }
    }
    (vertices, triangles)
}

/// Signed volume enclosed by a closed triangle mesh (divergence theorem), f64 accumulation.
pub fn enclosed_volume(vertices: &[Vec3], triangles: &[[u32; 3]]) -> f64 {
    triangles
        .iter()
        .map(|t| {
            let a = vertices[t[0] as usize].as_dvec3();
            let b = vertices[t[1] as usize].as_dvec3();
            let c = vertices[t[2] as usize].as_dvec3();
            a.dot(b.cross(c)) / 6.0
        })
        .sum()
}
