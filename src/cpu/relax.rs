//! CPU twin of `shaders/relax.wgsl` and `shaders/residual.wgsl`: Jacobi relaxation of the skin's
//! springs toward the virtual anchors (SPEC §5.4).
//!
//! Every vertex moves to the weighted average of its anchor and of where each neighbour's spring
//! would like it to be:
//!
//! ```text
//! x_i' = ( k_a A_i + Σ_j w_ij (x_j + r_ij d_ij) ) / ( k_a + Σ_j w_ij )
//! ```
//!
//! Jacobi (read all of `x`, write all of `x'`) makes each vertex independent, so the update is
//! the same whatever the thread count or vertex order. Every `check_every` iterations (and after
//! the last) the largest step is measured; below the threshold the loop stops.

use rayon::prelude::*;

use crate::layout::{RelaxParams, Spring};

use super::slice_frames::{add, dot, scale, sub, xyz};

/// Below this squared length two points are "the same place" and a spring has no direction.
pub const COINCIDENT_EPS2: f32 = 1e-24;

/// Half-width, relative to the rest length, of the band over which a spring's weight blends
/// from compressive (`compress_ratio`) to tensile (1).
///
/// SPEC §5 switches at exactly `|x_i - x_j| = r_ij`. A hard switch makes the update jump: the
/// spring's weight enters the denominator, so flipping it moves `x_i'` by a fraction of the
/// whole step, and springs at their rest length (everywhere the skin moves rigidly) sit exactly
/// on the switch, where rounding decides. Two runs that differ only by rounding (CPU and GPU, or
/// a rigidly moved pose) then differ by ~1e-3 of the extent after one iteration. Blended
/// linearly over ±0.1 % of the rest length, the update is continuous and the weights outside
/// the band are the spec's.
pub const SWITCH_BAND: f32 = 1e-3;

/// `compress_ratio` below `r (1 - SWITCH_BAND)`, 1 above `r (1 + SWITCH_BAND)`, linear between
/// (1 for a zero rest length). The same expression as `relax.wgsl`.
#[inline]
pub fn compress_weight(compress_ratio: f32, dist: f32, rest_length: f32) -> f32 {
    let band = SWITCH_BAND * rest_length;
    let t = if band > 0.0 {
        ((dist - rest_length) / (2.0 * band) + 0.5).clamp(0.0, 1.0)
    } else {
        1.0
    };
    compress_ratio + (1.0 - compress_ratio) * t
}

/// One Jacobi update of vertex `i`. Same statements, in the same order, as `relax.wgsl`.
#[inline]
pub fn relax_vertex(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    offsets: &[u32],
    springs: &[Spring],
    x: &[[f32; 4]],
    i: usize,
) -> [f32; 4] {
    let xi = xyz(x[i]);
    let ai = xyz(anchors[i]);
    // A.w scales the anchor stiffness per vertex (1 except near seams, see `seams`).
    let ka = params.anchor_stiffness * anchors[i][3];
    let mut num = scale(ai, ka);
    let mut den = ka;
    for spring in &springs[offsets[i] as usize..offsets[i + 1] as usize] {
        let j = spring.neighbour as usize;
        let xj = xyz(x[j]);
        let diff = sub(xi, xj);
        let d2 = dot(diff, diff);
        let dist = d2.sqrt();
        let mut dir = [0.0f32; 3];
        if d2 > COINCIDENT_EPS2 {
            dir = scale(diff, 1.0 / dist);
        } else {
            let da = sub(ai, xyz(anchors[j]));
            let da2 = dot(da, da);
            if da2 > COINCIDENT_EPS2 {
                dir = scale(da, 1.0 / da2.sqrt());
            }
        }
        let w = spring.stiffness * compress_weight(params.compress_ratio, dist, spring.rest_length);
        num = add(num, scale(add(xj, scale(dir, spring.rest_length)), w));
        den += w;
    }
    let r = scale(num, 1.0 / den);
    [r[0], r[1], r[2], 1.0]
}

/// One iteration over all vertices: `x` -> `out`.
pub fn relax_step(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    offsets: &[u32],
    springs: &[Spring],
    x: &[[f32; 4]],
    out: &mut [[f32; 4]],
) {
    out.par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(i, o)| *o = relax_vertex(params, anchors, offsets, springs, x, i));
}

/// Twin of `residual.wgsl`: the largest step `max_i |a_i - b_i|` (max is exact in any order).
pub fn residual(a: &[[f32; 4]], b: &[[f32; 4]]) -> f32 {
    a.par_iter()
        .zip(b.par_iter())
        .with_min_len(4096)
        .map(|(p, q)| {
            let d = sub(xyz(*p), xyz(*q));
            dot(d, d).sqrt()
        })
        .reduce(|| 0.0f32, f32::max)
}

/// How a relaxation ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RelaxOutcome {
    /// Iterations run (<= the requested count).
    pub iterations: u32,
    /// The largest step at the last check.
    pub residual: f32,
    /// True when the loop stopped because the step fell below the threshold.
    pub converged: bool,
}

/// Runs up to `iterations` Jacobi steps from `x` (which holds the start and receives the
/// result), checking the step every `check_every` iterations and after the last one.
#[allow(clippy::too_many_arguments)] // the binding order of relax.wgsl, as every twin
pub fn relax(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    offsets: &[u32],
    springs: &[Spring],
    x: &mut Vec<[f32; 4]>,
    scratch: &mut Vec<[f32; 4]>,
    iterations: u32,
    check_every: u32,
) -> RelaxOutcome {
    scratch.resize(x.len(), [0.0; 4]);
    let check_every = check_every.max(1);
    let mut outcome = RelaxOutcome {
        iterations: 0,
        residual: f32::INFINITY,
        converged: false,
    };
    for it in 1..=iterations {
        relax_step(params, anchors, offsets, springs, x, scratch);
        std::mem::swap(x, scratch);
        outcome.iterations = it;
        if it.is_multiple_of(check_every) || it == iterations {
            outcome.residual = residual(x, scratch);
            if outcome.residual < params.step_threshold {
                outcome.converged = true;
                break;
            }
        }
    }
    if iterations == 0 {
        outcome.residual = 0.0;
    }
    outcome
}
