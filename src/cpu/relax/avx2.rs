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

use super::{BlockStep, LaneStart, SpringBlocks, COINCIDENT_EPS2, LANES, SWITCH_BAND};
use crate::layout::RelaxParams;
use crate::math::vec3::{dot, scale};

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

/// The constants of the update, each in all eight lanes.
struct Splat {
    zero: __m256,
    half: __m256,
    one: __m256,
    two: __m256,
    eps: __m256,
    switch_band: __m256,
    compress_ratio: __m256,
    one_minus_compress_ratio: __m256,
}

impl Splat {
    #[inline]
    #[target_feature(enable = "avx2")]
    fn new(params: &RelaxParams) -> Splat {
        Splat {
            zero: _mm256_setzero_ps(),
            half: _mm256_set1_ps(0.5),
            one: _mm256_set1_ps(1.0),
            two: _mm256_set1_ps(2.0),
            eps: _mm256_set1_ps(COINCIDENT_EPS2),
            switch_band: _mm256_set1_ps(SWITCH_BAND),
            compress_ratio: _mm256_set1_ps(params.compress_ratio),
            one_minus_compress_ratio: _mm256_set1_ps(1.0 - params.compress_ratio),
        }
    }
}

/// One block's vertices, a lane each: position, anchor (scalar, for the rare coincident
/// springs), and the running sums of the update.
struct Block {
    xi: [__m256; 3],
    ai: [[f32; LANES]; 3],
    num: [__m256; 3],
    den: __m256,
}

impl Block {
    /// The portable update's start (`LaneStart::new`: `num = k_a A_i`, `den = k_a`, unused
    /// lanes zero) in registers.
    #[inline]
    #[target_feature(enable = "avx2")]
    fn load(start: LaneStart) -> Block {
        let LaneStart { xi, ai, num, den } = start;
        Block {
            xi: [load(&xi[0], 0), load(&xi[1], 0), load(&xi[2], 0)],
            ai,
            num: [load(&num[0], 0), load(&num[1], 0), load(&num[2], 0)],
            den: load(&den, 0),
        }
    }

    /// `x_i' = num / den` into `out` (w = 1).
    #[inline]
    #[target_feature(enable = "avx2")]
    fn store(&self, one: __m256, out: &mut [[f32; 4]]) {
        let inv = _mm256_div_ps(one, self.den);
        let mut res = [[0.0f32; LANES]; 3];
        for (r, num) in res.iter_mut().zip(self.num) {
            // SAFETY: `r` is eight writable f32.
            unsafe { _mm256_storeu_ps(r.as_mut_ptr(), _mm256_mul_ps(num, inv)) };
        }
        for (l, o) in out.iter_mut().enumerate() {
            *o = [res[0][l], res[1][l], res[2][l], 1.0];
        }
    }
}

/// One Jacobi update of block `block` (vertices `block * LANES ..` + `out.len()`), as
/// `super::relax_block`.
///
/// # Safety
///
/// The CPU has AVX2 ([`available`]) and [`fits`]`(step.blocks, step.anchors, step.x)` holds.
#[target_feature(enable = "avx2")]
pub unsafe fn relax_block(step: &BlockStep, block: usize, out: &mut [[f32; 4]]) {
    let BlockStep {
        params,
        anchors,
        blocks,
        x,
    } = *step;
    let splat = Splat::new(params);
    let mut b = Block::load(LaneStart::new(step, block, out.len()));
    let start = blocks.start[block] as usize;
    for s in 0..blocks.slots[block] as usize {
        // SAFETY: as this function's (the caller's promise is passed on).
        unsafe { add_slot(&mut b, &splat, anchors, blocks, start + s * LANES, x) };
    }
    b.store(splat.one, out);
}

/// Adds the springs of the slot at entry `k` of `blocks` to the block's sums, as the loop body
/// of `super::relax_block`.
///
/// # Safety
///
/// As [`relax_block`]'s: every neighbour of the slot lies inside `x` and `anchors`.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn add_slot(
    b: &mut Block,
    splat: &Splat,
    anchors: &[[f32; 4]],
    blocks: &SpringBlocks,
    k: usize,
    x: &[[f32; 4]],
) {
    let nb: &[u32; LANES] = blocks.neighbour[k..k + LANES]
        .try_into()
        .expect("LANES neighbours");
    // SAFETY: `nb` is eight readable u32; the load has no alignment requirement.
    let nb_v = unsafe { _mm256_loadu_si256(nb.as_ptr() as *const __m256i) };
    let r = load(&blocks.rest_length, k);
    let st = load(&blocks.stiffness, k);
    // Offsets in f32 of each neighbour's x, y and z.
    let at = _mm256_slli_epi32::<2>(nb_v);
    let xs = x.as_ptr() as *const f32;
    // SAFETY: the caller promises `fits`: every neighbour is < x.len() and 4 x.len() fits an
    // i32, so each gathered element (offset 4 j + c, c < 3, of a [f32; 4] array) lies in `x`.
    let xj = unsafe {
        [
            _mm256_i32gather_ps::<4>(xs, at),
            _mm256_i32gather_ps::<4>(xs.add(1), at),
            _mm256_i32gather_ps::<4>(xs.add(2), at),
        ]
    };
    let diff = [
        _mm256_sub_ps(b.xi[0], xj[0]),
        _mm256_sub_ps(b.xi[1], xj[1]),
        _mm256_sub_ps(b.xi[2], xj[2]),
    ];
    let d2 = _mm256_add_ps(
        _mm256_add_ps(
            _mm256_mul_ps(diff[0], diff[0]),
            _mm256_mul_ps(diff[1], diff[1]),
        ),
        _mm256_mul_ps(diff[2], diff[2]),
    );
    let dist = _mm256_sqrt_ps(d2);
    let inv = _mm256_div_ps(splat.one, dist);
    // All ones where d2 > eps (false for NaN, as the scalar `>`).
    let apart = _mm256_cmp_ps::<_CMP_GT_OQ>(d2, splat.eps);
    let mut dir = [
        _mm256_and_ps(apart, _mm256_mul_ps(diff[0], inv)),
        _mm256_and_ps(apart, _mm256_mul_ps(diff[1], inv)),
        _mm256_and_ps(apart, _mm256_mul_ps(diff[2], inv)),
    ];
    let w = _mm256_mul_ps(st, compress_weight(splat, dist, r));
    let close = !_mm256_movemask_ps(apart) as u32 & ((1 << LANES) - 1);
    if close != 0 {
        anchor_directions(&mut dir, close, b, anchors, blocks, k, nb);
    }
    for c in 0..3 {
        b.num[c] = _mm256_add_ps(
            b.num[c],
            _mm256_mul_ps(_mm256_add_ps(xj[c], _mm256_mul_ps(dir[c], r)), w),
        );
    }
    b.den = _mm256_add_ps(b.den, w);
}

/// `super::compress_weight` in eight lanes: `cr + (1 - cr) t` with
/// `t = clamp((dist - r) / (2 band) + 0.5, 0, 1)`, 1 where band is 0. max(0, t) returns t when
/// t is NaN and -0.0 for -0.0, min(1, t) returns t when t is NaN: the results of
/// `f32::clamp`.
#[inline]
#[target_feature(enable = "avx2")]
fn compress_weight(splat: &Splat, dist: __m256, r: __m256) -> __m256 {
    let band = _mm256_mul_ps(splat.switch_band, r);
    let ramp = _mm256_add_ps(
        _mm256_div_ps(_mm256_sub_ps(dist, r), _mm256_mul_ps(splat.two, band)),
        splat.half,
    );
    let ramp = _mm256_min_ps(splat.one, _mm256_max_ps(splat.zero, ramp));
    let t = _mm256_blendv_ps(
        splat.one,
        ramp,
        _mm256_cmp_ps::<_CMP_GT_OQ>(band, splat.zero),
    );
    _mm256_add_ps(
        splat.compress_ratio,
        _mm256_mul_ps(splat.one_minus_compress_ratio, t),
    )
}

/// Coincident ends (rare, and every padding lane): for the real springs among the lanes of
/// `close`, the direction of the anchors, as in `relax_vertex`.
#[inline]
#[target_feature(enable = "avx2")]
fn anchor_directions(
    dir: &mut [__m256; 3],
    mut close: u32,
    b: &Block,
    anchors: &[[f32; 4]],
    blocks: &SpringBlocks,
    k: usize,
    nb: &[u32; LANES],
) {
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
        let da = [b.ai[0][l] - aj[0], b.ai[1][l] - aj[1], b.ai[2][l] - aj[2]];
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
        *dir = [load(&d[0], 0), load(&d[1], 0), load(&d[2], 0)];
    }
}
