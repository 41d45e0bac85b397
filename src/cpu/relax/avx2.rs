//! The blocked Jacobi update in AVX2 instructions: one instruction for the eight lanes of a
//! [`SpringBlocks`] slot where the portable `relax_block` leaves the choice to the compiler
//! (which, for the x86-64 baseline, may use at most 4-wide SSE2 and cannot gather).
//!
//! Bit for bit the portable update and [`super::relax_vertex`]: the same IEEE operations on
//! the same values in the same order — add, subtract, multiply, divide and square root are
//! correctly rounded in every lane, no fused multiply-add is used, and the clamp and select
//! are written so that a NaN goes where the scalar code sends it. A unit test in `super` holds
//! the three equal. The CPU is asked once whether it has AVX2 ([`available`]); without it the
//! portable update runs.

use std::arch::x86_64::{
    __m256, __m256i, _mm256_add_ps, _mm256_and_ps, _mm256_blendv_ps, _mm256_cmp_ps, _mm256_div_ps,
    _mm256_i32gather_ps, _mm256_loadu_ps, _mm256_loadu_si256, _mm256_max_ps, _mm256_min_ps,
    _mm256_movemask_ps, _mm256_mul_ps, _mm256_set1_ps, _mm256_setzero_ps, _mm256_slli_epi32,
    _mm256_sqrt_ps, _mm256_storeu_ps, _mm256_sub_ps, _CMP_GT_OQ,
};

use super::{SpringBlocks, COINCIDENT_EPS2, LANES, SWITCH_BAND};
use crate::cpu::vec3::{dot, scale};
use crate::layout::RelaxParams;

/// Does this CPU run [`relax_block`]? (`std` caches the answer after the first call.)
pub fn available() -> bool {
    std::arch::is_x86_feature_detected!("avx2")
}

/// Can [`relax_block`] run on these arrays without reading outside them? Its gathers index
/// `x` and `anchors` by the springs' neighbours with no bounds check, so every neighbour must
/// lie inside both, and `4 × len` must fit the gather's signed 32-bit offsets.
pub fn fits(blocks: &SpringBlocks, anchors: &[[f32; 4]], x: &[[f32; 4]]) -> bool {
    x.len() == anchors.len()
        && x.len() <= (i32::MAX / 4) as usize
        && blocks.start.len() == x.len().div_ceil(LANES)
        && (blocks.neighbour_end as usize) <= x.len()
}

/// Eight lanes loaded from `values[k..k + LANES]` (bounds-checked).
#[inline]
#[target_feature(enable = "avx2")]
fn load(values: &[f32], k: usize) -> __m256 {
    let lanes: &[f32; LANES] = values[k..k + LANES].try_into().expect("LANES values");
    // SAFETY: `lanes` is eight readable f32; the load has no alignment requirement.
    unsafe { _mm256_loadu_ps(lanes.as_ptr()) }
}

/// One Jacobi update of block `block` (vertices `block * LANES ..` + `out.len()`), as
/// `super::relax_block`.
///
/// # Safety
///
/// The CPU has AVX2 ([`available`]) and [`fits`]`(blocks, anchors, x)` holds.
#[target_feature(enable = "avx2")]
pub unsafe fn relax_block(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    blocks: &SpringBlocks,
    block: usize,
    x: &[[f32; 4]],
    out: &mut [[f32; 4]],
) {
    let base = block * LANES;
    let lanes = out.len();
    let mut xi = [[0.0f32; LANES]; 3];
    let mut ai = [[0.0f32; LANES]; 3];
    let mut num = [[0.0f32; LANES]; 3];
    let mut den = [0.0f32; LANES];
    for l in 0..lanes {
        let (p, a) = (x[base + l], anchors[base + l]);
        let ka = params.anchor_stiffness * a[3];
        for c in 0..3 {
            xi[c][l] = p[c];
            ai[c][l] = a[c];
            num[c][l] = a[c] * ka;
        }
        den[l] = ka;
    }
    let xi_v = [load(&xi[0], 0), load(&xi[1], 0), load(&xi[2], 0)];
    let mut num_v = [load(&num[0], 0), load(&num[1], 0), load(&num[2], 0)];
    let mut den_v = load(&den, 0);

    let zero = _mm256_setzero_ps();
    let half = _mm256_set1_ps(0.5);
    let one = _mm256_set1_ps(1.0);
    let two = _mm256_set1_ps(2.0);
    let eps = _mm256_set1_ps(COINCIDENT_EPS2);
    let switch_band = _mm256_set1_ps(SWITCH_BAND);
    let cr = _mm256_set1_ps(params.compress_ratio);
    let one_minus_cr = _mm256_set1_ps(1.0 - params.compress_ratio);
    let xs = x.as_ptr() as *const f32;

    let start = blocks.start[block] as usize;
    for s in 0..blocks.slots[block] as usize {
        let k = start + s * LANES;
        let nb: &[u32; LANES] = blocks.neighbour[k..k + LANES]
            .try_into()
            .expect("LANES neighbours");
        // SAFETY: `nb` is eight readable u32; the load has no alignment requirement.
        let nb_v = unsafe { _mm256_loadu_si256(nb.as_ptr() as *const __m256i) };
        let r = load(&blocks.rest_length, k);
        let st = load(&blocks.stiffness, k);
        // Offsets in f32 of each neighbour's x, y and z.
        let at = _mm256_slli_epi32::<2>(nb_v);
        // SAFETY: `fits` holds: every neighbour is < x.len() and 4 x.len() fits an i32, so
        // each gathered element (offset 4 j + c, c < 3, of a [f32; 4] array) lies inside `x`.
        let xj = unsafe {
            [
                _mm256_i32gather_ps::<4>(xs, at),
                _mm256_i32gather_ps::<4>(xs.add(1), at),
                _mm256_i32gather_ps::<4>(xs.add(2), at),
            ]
        };
        let diff = [
            _mm256_sub_ps(xi_v[0], xj[0]),
            _mm256_sub_ps(xi_v[1], xj[1]),
            _mm256_sub_ps(xi_v[2], xj[2]),
        ];
        let d2 = _mm256_add_ps(
            _mm256_add_ps(
                _mm256_mul_ps(diff[0], diff[0]),
                _mm256_mul_ps(diff[1], diff[1]),
            ),
            _mm256_mul_ps(diff[2], diff[2]),
        );
        let dist = _mm256_sqrt_ps(d2);
        let inv = _mm256_div_ps(one, dist);
        // All ones where d2 > eps (false for NaN, as the scalar `>`).
        let apart = _mm256_cmp_ps::<_CMP_GT_OQ>(d2, eps);
        let mut dir = [
            _mm256_and_ps(apart, _mm256_mul_ps(diff[0], inv)),
            _mm256_and_ps(apart, _mm256_mul_ps(diff[1], inv)),
            _mm256_and_ps(apart, _mm256_mul_ps(diff[2], inv)),
        ];
        // compress_weight: t = clamp((dist - r) / (2 band) + 0.5, 0, 1), 1 where band is 0.
        // max(0, t) returns t when t is NaN and -0.0 for -0.0, min(1, t) returns t when t is
        // NaN: the results of f32::clamp.
        let band = _mm256_mul_ps(switch_band, r);
        let ramp = _mm256_add_ps(
            _mm256_div_ps(_mm256_sub_ps(dist, r), _mm256_mul_ps(two, band)),
            half,
        );
        let ramp = _mm256_min_ps(one, _mm256_max_ps(zero, ramp));
        let t = _mm256_blendv_ps(one, ramp, _mm256_cmp_ps::<_CMP_GT_OQ>(band, zero));
        let w = _mm256_mul_ps(st, _mm256_add_ps(cr, _mm256_mul_ps(one_minus_cr, t)));

        // Coincident ends (rare, and every padding lane): the direction of the anchors, for
        // real springs only, as in `relax_vertex`.
        let mut close = !_mm256_movemask_ps(apart) as u32 & ((1 << LANES) - 1);
        if close != 0 {
            let mut d = [[0.0f32; LANES]; 3];
            for (c, v) in dir.iter().enumerate() {
                // SAFETY: `d[c]` is eight writable f32.
                unsafe { _mm256_storeu_ps(d[c].as_mut_ptr(), *v) };
            }
            let mut patched = false;
            while close != 0 {
                let l = close.trailing_zeros() as usize;
                close &= close - 1;
                if !blocks.real[k + l] {
                    continue;
                }
                let aj = anchors[nb[l] as usize];
                let da = [ai[0][l] - aj[0], ai[1][l] - aj[1], ai[2][l] - aj[2]];
                let da2 = dot(da, da);
                if da2 > COINCIDENT_EPS2 {
                    let u = scale(da, 1.0 / da2.sqrt());
                    for c in 0..3 {
                        d[c][l] = u[c];
                    }
                    patched = true;
                }
            }
            if patched {
                dir = [load(&d[0], 0), load(&d[1], 0), load(&d[2], 0)];
            }
        }
        for c in 0..3 {
            num_v[c] = _mm256_add_ps(
                num_v[c],
                _mm256_mul_ps(_mm256_add_ps(xj[c], _mm256_mul_ps(dir[c], r)), w),
            );
        }
        den_v = _mm256_add_ps(den_v, w);
    }
    let inv = _mm256_div_ps(one, den_v);
    let mut res = [[0.0f32; LANES]; 3];
    for c in 0..3 {
        // SAFETY: `res[c]` is eight writable f32.
        unsafe { _mm256_storeu_ps(res[c].as_mut_ptr(), _mm256_mul_ps(num_v[c], inv)) };
    }
    for (l, o) in out.iter_mut().enumerate() {
        *o = [res[0][l], res[1][l], res[2][l], 1.0];
    }
}
