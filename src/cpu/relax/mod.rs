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
//!
//! [`relax_vertex`] is the shader's statement-for-statement twin. [`relax`] runs the same
//! statements on blocks of [`LANES`] vertices side by side ([`SpringBlocks`]: the CSR springs
//! re-laid slot-major, padded with springs that add exactly nothing), so that the compiler can
//! use vector instructions; each vertex still sums its springs in CSR order, and the result is
//! the per-vertex one bit for bit (a unit test holds that). ~25 % faster on the 256k creature.
//! Where the CPU has AVX2, `avx2` runs each slot's eight lanes in single instructions (the
//! same operations, bit for bit; [`BlockKernel`] says which update runs).

use rayon::prelude::*;

use crate::layout::{RelaxParams, Spring};

use crate::math::vec3::{add, dot, scale, sub, xyz};

#[cfg(target_arch = "x86_64")]
mod avx2;
pub mod patches;

pub use patches::{relax_patched, RelaxPatches};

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

/// One spring's term of the update of vertex `i`: `(w (x_j + r d), w)`, with `d` the unit
/// direction from `x_j` to `x_i` — or, where the two coincide, from the neighbour's anchor
/// (`anchor_j`, read only then) to `A_i` — and `w` the stiffness times [`compress_weight`].
/// The loop body of `relax.wgsl` and `relax_patch.wgsl`, and of `vertex_update` (so of
/// [`relax_vertex`] and `patches::relax_local`).
#[inline]
pub(crate) fn spring_pull(
    compress_ratio: f32,
    xi: [f32; 3],
    ai: [f32; 3],
    xj: [f32; 3],
    spring: &Spring,
    anchor_j: impl FnOnce() -> [f32; 3],
) -> ([f32; 3], f32) {
    let diff = sub(xi, xj);
    let d2 = dot(diff, diff);
    let dist = d2.sqrt();
    let mut dir = [0.0f32; 3];
    if d2 > COINCIDENT_EPS2 {
        dir = scale(diff, 1.0 / dist);
    } else {
        let da = sub(ai, anchor_j());
        let da2 = dot(da, da);
        if da2 > COINCIDENT_EPS2 {
            dir = scale(da, 1.0 / da2.sqrt());
        }
    }
    let w = spring.stiffness * compress_weight(compress_ratio, dist, spring.rest_length);
    (scale(add(xj, scale(dir, spring.rest_length)), w), w)
}

/// What one blocked iteration reads (Jacobi: the positions `x` of the iteration before), the
/// same for every block: both forms of the blocked update, `relax_block` and
/// `avx2::relax_block`, take it with the index of the block they write.
#[derive(Clone, Copy)]
pub(crate) struct BlockStep<'a> {
    pub(crate) params: &'a RelaxParams,
    pub(crate) anchors: &'a [[f32; 4]],
    pub(crate) blocks: &'a SpringBlocks,
    pub(crate) x: &'a [[f32; 4]],
}

/// Lanes `0..lanes` of a block, each a vertex's position and anchor and the update's starting
/// sums (`num = k_a A_i`, `den = k_a`); the other lanes zero. Where both forms of the blocked
/// update begin.
pub(crate) struct LaneStart {
    pub(crate) xi: [[f32; LANES]; 3],
    pub(crate) ai: [[f32; LANES]; 3],
    pub(crate) num: [[f32; LANES]; 3],
    pub(crate) den: [f32; LANES],
}

impl LaneStart {
    /// The start of block `block` of `step`, whose first `lanes` lanes are vertices.
    #[inline]
    pub(crate) fn new(step: &BlockStep, block: usize, lanes: usize) -> LaneStart {
        let BlockStep {
            params, anchors, x, ..
        } = *step;
        let base = block * LANES;
        let mut s = LaneStart {
            xi: [[0.0; LANES]; 3],
            ai: [[0.0; LANES]; 3],
            num: [[0.0; LANES]; 3],
            den: [0.0; LANES],
        };
        for l in 0..lanes {
            let (p, a) = (x[base + l], anchors[base + l]);
            // A.w scales the anchor stiffness per vertex (as in `relax_vertex`).
            let ka = params.anchor_stiffness * a[3];
            for c in 0..3 {
                s.xi[c][l] = p[c];
                s.ai[c][l] = a[c];
                s.num[c][l] = a[c] * ka;
            }
            s.den[l] = ka;
        }
        s
    }
}

/// The Jacobi update of one vertex at `xi` with anchor `anchor` over its `springs`, summed in
/// their order: `(k_a A + Σ w (x_j + r d)) / (k_a + Σ w)`. `xj(j)` and `aj(j)` read neighbour
/// `j`'s position and anchor (`aj` only for coincident ends), by the springs' indices, so the
/// same statements serve the skin's arrays ([`relax_vertex`], `relax.wgsl`) and a patch's local
/// ones (`patches::relax_local`, `relax_patch.wgsl`).
#[inline]
pub(crate) fn vertex_update(
    params: &RelaxParams,
    xi: [f32; 3],
    anchor: [f32; 4],
    springs: &[Spring],
    xj: impl Fn(usize) -> [f32; 3],
    aj: impl Fn(usize) -> [f32; 3],
) -> [f32; 3] {
    let ai = xyz(anchor);
    // A.w scales the anchor stiffness per vertex (1 except near seams, see `seams`).
    let ka = params.anchor_stiffness * anchor[3];
    let mut num = scale(ai, ka);
    let mut den = ka;
    for spring in springs {
        let j = spring.neighbour as usize;
        let (pull, w) = spring_pull(params.compress_ratio, xi, ai, xj(j), spring, || aj(j));
        num = add(num, pull);
        den += w;
    }
    scale(num, 1.0 / den)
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
    let own = &springs[offsets[i] as usize..offsets[i + 1] as usize];
    let r = vertex_update(
        params,
        xyz(x[i]),
        anchors[i],
        own,
        |j| xyz(x[j]),
        |j| xyz(anchors[j]),
    );
    [r[0], r[1], r[2], 1.0]
}

/// Vertices per block of [`SpringBlocks`]: the lanes the blocked update computes side by side.
pub const LANES: usize = 8;

/// The springs of blocks of [`LANES`] consecutive vertices, slot-major: slot `s` of block `b`
/// holds the `s`-th spring of each of its vertices (in CSR order) at
/// `start[b] + s * LANES + lane`, padded with springs that contribute exactly nothing where a
/// vertex has fewer than the block's most. The same springs in the same order as the CSR, so
/// [`relax_step`] gives what [`relax_vertex`] gives, vertex by vertex; laid out so that the
/// compiler computes the lanes of a slot together (square roots and divisions, most of the
/// cost, in vector instructions).
#[derive(Clone, Debug, Default)]
pub struct SpringBlocks {
    /// Per block: first entry and number of slots.
    start: Vec<u32>,
    slots: Vec<u32>,
    neighbour: Vec<u32>,
    rest_length: Vec<f32>,
    stiffness: Vec<f32>,
    /// False for padding.
    real: Vec<bool>,
    /// One past the largest neighbour index (0 without springs): what `avx2::fits` checks.
    neighbour_end: u32,
}

impl SpringBlocks {
    /// The layout `relax.wgsl` binds: per block `[first entry, slots]`, and the springs
    /// slot-major (padding included), so that the lanes of a block read consecutive springs.
    pub fn gpu_layout(&self) -> (Vec<[u32; 2]>, Vec<Spring>) {
        let blocks = self
            .start
            .iter()
            .zip(&self.slots)
            .map(|(&s, &n)| [s, n])
            .collect();
        let springs = (0..self.neighbour.len())
            .map(|e| Spring {
                neighbour: self.neighbour[e],
                rest_length: self.rest_length[e],
                stiffness: self.stiffness[e],
            })
            .collect();
        (blocks, springs)
    }

    /// How many entries (padding included) [`SpringBlocks::new`] lays out for `offsets`.
    pub fn entries(offsets: &[u32]) -> usize {
        let n = offsets.len().saturating_sub(1);
        (0..n)
            .step_by(LANES)
            .map(|base| {
                (base..(base + LANES).min(n))
                    .map(|i| (offsets[i + 1] - offsets[i]) as usize)
                    .max()
                    .unwrap_or(0)
                    * LANES
            })
            .sum()
    }

    /// The springs `offsets`/`springs` (CSR) laid out slot-major in blocks of [`LANES`].
    pub fn new(offsets: &[u32], springs: &[Spring]) -> SpringBlocks {
        let n = offsets.len().saturating_sub(1);
        let mut b = SpringBlocks::default();
        for base in (0..n).step_by(LANES) {
            let lanes = LANES.min(n - base);
            let slots = (0..lanes)
                .map(|l| (offsets[base + l + 1] - offsets[base + l]) as usize)
                .max()
                .unwrap_or(0);
            b.start.push(b.neighbour.len() as u32);
            b.slots.push(slots as u32);
            for s in 0..slots {
                for l in 0..LANES {
                    let i = (base + l).min(n - 1);
                    let e = offsets[i] as usize + s;
                    if l < lanes && e < offsets[i + 1] as usize {
                        let sp = springs[e];
                        b.neighbour.push(sp.neighbour);
                        b.rest_length.push(sp.rest_length);
                        b.stiffness.push(sp.stiffness);
                        b.real.push(true);
                    } else {
                        // Its own position, no length, no stiffness: adds exactly 0.
                        b.neighbour.push(i as u32);
                        b.rest_length.push(0.0);
                        b.stiffness.push(0.0);
                        b.real.push(false);
                    }
                }
            }
        }
        b.neighbour_end = b.neighbour.iter().map(|&j| j + 1).max().unwrap_or(0);
        b
    }
}

/// One Jacobi update of block `block` (vertices `block * LANES ..` + `out.len()`):
/// [`relax_vertex`] for each, lanes side by side, the same operations in the same order.
fn relax_block(step: &BlockStep, block: usize, out: &mut [[f32; 4]]) {
    let BlockStep {
        params,
        anchors,
        blocks,
        x,
    } = *step;
    let lanes = out.len();
    let LaneStart {
        xi,
        ai,
        mut num,
        mut den,
    } = LaneStart::new(step, block, lanes);
    let cr = params.compress_ratio;
    let start = blocks.start[block] as usize;
    for s in 0..blocks.slots[block] as usize {
        let k = start + s * LANES;
        let nb = &blocks.neighbour[k..k + LANES];
        let r = &blocks.rest_length[k..k + LANES];
        let st = &blocks.stiffness[k..k + LANES];
        let mut xj = [[0.0f32; LANES]; 3];
        for l in 0..LANES {
            let p = x[nb[l] as usize];
            for c in 0..3 {
                xj[c][l] = p[c];
            }
        }
        let mut d2 = [0.0f32; LANES];
        let mut dist = [0.0f32; LANES];
        let mut dir = [[0.0f32; LANES]; 3];
        let mut w = [0.0f32; LANES];
        for l in 0..LANES {
            let diff = [
                xi[0][l] - xj[0][l],
                xi[1][l] - xj[1][l],
                xi[2][l] - xj[2][l],
            ];
            d2[l] = diff[0] * diff[0] + diff[1] * diff[1] + diff[2] * diff[2];
            dist[l] = d2[l].sqrt();
            let inv = 1.0 / dist[l];
            let apart = d2[l] > COINCIDENT_EPS2;
            for c in 0..3 {
                dir[c][l] = if apart { diff[c] * inv } else { 0.0 };
            }
            w[l] = st[l] * compress_weight(cr, dist[l], r[l]);
        }
        // Coincident ends (rare): the direction of the anchors, as in `relax_vertex`.
        for l in 0..lanes {
            if blocks.real[k + l] && (d2[l].is_nan() || d2[l] <= COINCIDENT_EPS2) {
                let aj = anchors[nb[l] as usize];
                let da = [ai[0][l] - aj[0], ai[1][l] - aj[1], ai[2][l] - aj[2]];
                let da2 = dot(da, da);
                if da2 > COINCIDENT_EPS2 {
                    let d = scale(da, 1.0 / da2.sqrt());
                    for c in 0..3 {
                        dir[c][l] = d[c];
                    }
                }
            }
        }
        for l in 0..LANES {
            for c in 0..3 {
                num[c][l] += (xj[c][l] + dir[c][l] * r[l]) * w[l];
            }
            den[l] += w[l];
        }
    }
    for (l, o) in out.iter_mut().enumerate() {
        let inv = 1.0 / den[l];
        *o = [num[0][l] * inv, num[1][l] * inv, num[2][l] * inv, 1.0];
    }
}

/// Which form of the blocked update runs: all give the same bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockKernel {
    /// `relax_block`: plain Rust, vectorized as the compiler sees fit for the build's target.
    Portable,
    /// `avx2::relax_block`: AVX2 instructions, eight lanes at a time (x86-64 CPUs with AVX2).
    Avx2,
}

impl BlockKernel {
    /// The fastest form this CPU runs. `SINEW_CPU_SIMD=off` in the environment picks
    /// [`BlockKernel::Portable`] (to measure the difference).
    pub fn best() -> BlockKernel {
        static BEST: std::sync::OnceLock<BlockKernel> = std::sync::OnceLock::new();
        *BEST.get_or_init(|| {
            #[cfg(target_arch = "x86_64")]
            if avx2::available() && std::env::var("SINEW_CPU_SIMD").as_deref() != Ok("off") {
                return BlockKernel::Avx2;
            }
            BlockKernel::Portable
        })
    }

    /// Its name in reports.
    pub fn name(self) -> &'static str {
        match self {
            BlockKernel::Portable => "portable",
            BlockKernel::Avx2 => "avx2",
        }
    }
}

/// One iteration over all vertices: `x` -> `out`, block by block ([`SpringBlocks`] of the
/// same springs as `offsets`/`springs`, which [`relax`] builds once per call), with the
/// fastest [`BlockKernel`] of this CPU.
pub fn relax_step_blocked(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    blocks: &SpringBlocks,
    x: &[[f32; 4]],
    out: &mut [[f32; 4]],
) {
    relax_step_blocked_with(BlockKernel::best(), params, anchors, blocks, x, out);
}

/// [`relax_step_blocked`] with the given kernel; [`BlockKernel::Avx2`] falls back to the
/// portable update where the CPU lacks AVX2 or the arrays do not fit its unchecked gathers.
/// Returns the kernel that ran.
pub fn relax_step_blocked_with(
    kernel: BlockKernel,
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    blocks: &SpringBlocks,
    x: &[[f32; 4]],
    out: &mut [[f32; 4]],
) -> BlockKernel {
    let step = BlockStep {
        params,
        anchors,
        blocks,
        x,
    };
    #[cfg(target_arch = "x86_64")]
    if kernel == BlockKernel::Avx2
        && avx2::available()
        && avx2::fits(blocks, anchors, x)
        && out.len() == x.len()
    {
        out.par_chunks_mut(LANES)
            .enumerate()
            .with_min_len(4096 / LANES)
            // SAFETY: the CPU has AVX2 and `fits` holds, as checked just above.
            .for_each(|(b, o)| unsafe { avx2::relax_block(&step, b, o) });
        return BlockKernel::Avx2;
    }
    let _ = kernel;
    out.par_chunks_mut(LANES)
        .enumerate()
        .with_min_len(4096 / LANES)
        .for_each(|(b, o)| relax_block(&step, b, o));
    BlockKernel::Portable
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

use crate::frame::RelaxOutcome;

/// Runs up to `iterations` Jacobi steps from `x` (which holds the start and receives the
/// result), checking the step every `check_every` iterations and after the last one.
#[expect(
    clippy::too_many_arguments,
    reason = "the binding order of relax.wgsl, as every twin"
)]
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
    let blocks = SpringBlocks::new(offsets, springs);
    for it in 1..=iterations {
        relax_step_blocked(params, anchors, &blocks, x, scratch);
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::SplitMix64;
    use crate::model::{Model, SkinParams};
    use crate::testgen::{random_body, RandomBodyOptions};

    /// What the bit-for-bit tests (here and in `patches`) relax: the model of
    /// `testgen::random_body` of `seed` near `target_vertices`, with skin params whose
    /// `compress_ratio` of 0.3 puts the springs on both sides of the switch band (`params`
    /// sets the rest).
    pub(super) fn random_model(seed: u64, target_vertices: usize, params: SkinParams) -> Model {
        let (body, skin) = random_body(&RandomBodyOptions {
            seed,
            target_vertices,
            ..RandomBodyOptions::default()
        });
        let params = SkinParams {
            compress_ratio: 0.3,
            ..params
        };
        crate::anchor::build_model(body, skin, params, Default::default())
            .expect("a random body anchors")
            .0
    }

    /// Anchors off the rest positions by up to ±0.05 (a stream of `seed`), each `w` drawn by
    /// `w` after its offset: a pose that moves every vertex, with no two runs alike.
    pub(super) fn jittered_anchors(
        rest: &[[f32; 4]],
        seed: u64,
        mut w: impl FnMut(&mut SplitMix64) -> f32,
    ) -> Vec<[f32; 4]> {
        let mut rng = SplitMix64(seed);
        rest.iter()
            .map(|p| {
                let j = rng.range(-0.05, 0.05);
                [p[0] + j, p[1] - j, p[2] + 0.5 * j, w(&mut rng)]
            })
            .collect()
    }

    /// The blocked update is the per-vertex one, bit for bit: random skins (vertex counts not a
    /// multiple of the lanes, valences from 3 up), random start positions, some vertices put
    /// exactly on a neighbour (the coincident branch) and some on their anchor.
    #[test]
    fn blocked_step_is_the_per_vertex_step_bit_for_bit() {
        let mut partial_blocks = 0;
        for seed in 0..4u64 {
            let stiff = SkinParams {
                anchor_stiffness: 0.7,
                ..Default::default()
            };
            let model = random_model(seed, 1500 + 700 * seed as usize, stiff);
            let n = model.vertex_count();
            partial_blocks += usize::from(!n.is_multiple_of(LANES));
            let anchors = jittered_anchors(&model.rest_positions, seed, |r| r.range(0.2, 1.0));
            let mut x: Vec<[f32; 4]> = model
                .rest_positions
                .iter()
                .map(|p| [p[0] * 1.01, p[1], p[2] * 0.99, 1.0])
                .collect();
            // Coincident neighbours, and coincident anchors too for a few.
            for i in (0..n).step_by(97) {
                let j = model.springs[model.spring_offsets()[i] as usize].neighbour as usize;
                x[i] = x[j];
            }
            let blocks = SpringBlocks::new(model.spring_offsets(), &model.springs);
            let p = &model.relax_params;
            let mut a = vec![[0.0f32; 4]; n];
            let mut b = vec![[0.0f32; 4]; n];
            relax_step(
                p,
                &anchors,
                model.spring_offsets(),
                &model.springs,
                &x,
                &mut a,
            );
            relax_step_blocked_with(BlockKernel::Portable, p, &anchors, &blocks, &x, &mut b);
            let mut c = vec![[0.0f32; 4]; n];
            let ran = relax_step_blocked_with(BlockKernel::Avx2, p, &anchors, &blocks, &x, &mut c);
            #[cfg(target_arch = "x86_64")]
            assert_eq!(
                ran == BlockKernel::Avx2,
                avx2::available(),
                "the AVX2 update runs wherever the CPU has AVX2"
            );
            assert_eq!(
                SpringBlocks::entries(model.spring_offsets()),
                blocks.gpu_layout().1.len(),
                "the planned size is the laid-out size"
            );
            for i in 0..n {
                // Equal bits (a padding spring adds +0.0, which can only turn -0.0 into +0.0).
                let same = a[i]
                    .iter()
                    .zip(&b[i])
                    .all(|(p, q)| p.to_bits() == q.to_bits() || (*p == 0.0 && *q == 0.0));
                assert!(same, "seed {seed} vertex {i}: {:?} vs {:?}", a[i], b[i]);
                // The AVX2 update gives exactly the portable one (its +0.0 padding included).
                let bits = |v: &[f32; 4]| v.map(f32::to_bits);
                assert_eq!(bits(&b[i]), bits(&c[i]), "avx2, seed {seed} vertex {i}");
            }
        }
        assert!(partial_blocks > 0, "some skin ends in a partial block");
    }
}
