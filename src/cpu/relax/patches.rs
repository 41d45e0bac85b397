//! Several Jacobi iterations per dispatch: *temporal blocking* of the relaxation. CPU twin of
//! `shaders/relax_patch.wgsl`.
//!
//! One Jacobi iteration of a vertex reads only its 1-ring, so `k` iterations of a set of
//! *core* vertices read only the rings up to `k` around it. A [`RelaxPatches`] plan cuts the
//! skin into patches of at most `capacity` vertices ([`capacity_for`] the device's workgroup
//! memory) — a core grown breadth-first over the springs, then its halo, ring by ring, up to
//! [`PATCH_RINGS`] rings — small enough for one workgroup's memory. A dispatch then runs `k <= rings` iterations inside each patch without
//! touching device memory between them: iteration `t` updates the vertices of ring
//! `<= k - t` (ring `d` stays exact for `k - d` iterations, since its neighbours lie in ring
//! `d + 1`), and the core, exact after all `k`, is written out. A skin no larger than one patch
//! is a single patch with no halo, and any number of iterations is exact in it.
//!
//! Each vertex is updated by the statements of [`super::relax_vertex`] on the same neighbour
//! values, summed in the same CSR order, so `k` patched iterations give the bits of `k` plain
//! ones (a test below holds that); halo vertices are computed in several patches, which costs
//! work, not accuracy.

use crate::layout::{RelaxParams, Spring};

use super::vertex_update;
use crate::math::vec3::{dot, sub, xyz};

/// Invocations of one `relax_patch` workgroup.
pub const PATCH_THREADS: usize = 256;

/// Local vertices each invocation updates (it holds their new positions in registers).
pub const PER_THREAD: usize = 16;

/// Most local vertices of a patch on any device: every invocation's share.
pub const MAX_PATCH_CAPACITY: usize = PATCH_THREADS * PER_THREAD;

/// Local vertices a patch may hold on a device with `workgroup_storage_bytes` of workgroup
/// memory: the shader keeps one copy of the positions, 12 bytes a vertex (1,365 on the 16 KiB
/// every WebGPU device offers, 2,730 on lavapipe's 32 KiB, 4,096 from 48 KiB).
pub fn capacity_for(workgroup_storage_bytes: u32) -> usize {
    (workgroup_storage_bytes as usize / 12).min(MAX_PATCH_CAPACITY)
}

/// Halo rings of a patch of a skin larger than one patch, so the most iterations one dispatch
/// runs there. Odd, so that a dispatch flips the ping-pong buffers as one iteration does
/// (`gpu::schedule`). Three rings around a core of ~300 vertices cost ~20 % of redundant
/// updates; more rings cost more (the core shrinks as the halo grows).
pub const PATCH_RINGS: u32 = 3;

/// The patches of one skin. Per patch `p`, `info[p * stride ..]` holds its first local vertex
/// and then, for `d = 0..=rings`, the number of its local vertices of ring `<= d` (the first
/// of them, `d = 0`, is the core). Local vertices are laid out patch after patch, each patch's
/// core first and then ring by ring; `local_vertex` names each one's skin vertex and
/// `local_offsets`/`local_springs` its springs (those of ring `< rings`; a vertex of the last
/// ring is only read) with neighbours as local indices.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RelaxPatches {
    /// Halo rings of every patch (0 for a single patch holding the whole skin).
    pub rings: u32,
    /// True when one patch holds the whole skin (then any number of iterations is exact).
    pub whole: bool,
    /// Per patch, [`stride`](Self::stride) entries: its first local vertex, then its local
    /// vertex counts up to each ring.
    pub info: Vec<u32>,
    /// Per local vertex, the skin vertex it is (a halo vertex appears in several patches).
    pub local_vertex: Vec<u32>,
    /// CSR offsets of `local_springs`, one more than the local vertices (none for a vertex of
    /// the last ring).
    pub local_offsets: Vec<u32>,
    /// The springs of the updated local vertices, in the skin's CSR order, each `neighbour` a
    /// local index within the same patch.
    pub local_springs: Vec<Spring>,
}

impl RelaxPatches {
    /// `u32`s of `info` per patch.
    pub fn stride(&self) -> usize {
        self.rings as usize + 2
    }

    /// Patches in the plan.
    pub fn patch_count(&self) -> usize {
        self.info.len() / self.stride().max(1)
    }

    /// The most iterations one dispatch may run: all of them in a whole-skin patch.
    pub fn max_iterations(&self) -> u32 {
        if self.whole {
            u32::MAX
        } else {
            self.rings
        }
    }

    /// Plans the patches, of at most `capacity` local vertices (at most
    /// [`MAX_PATCH_CAPACITY`]), of the skin whose springs are `offsets`/`springs` (CSR). `None`
    /// when some vertex's `rings`-ring neighbourhood alone exceeds the capacity (a pole of very
    /// high valence): then the skin relaxes one iteration per dispatch.
    pub fn new(offsets: &[u32], springs: &[Spring], capacity: usize) -> Option<RelaxPatches> {
        let capacity = capacity.min(MAX_PATCH_CAPACITY);
        let n = offsets.len().saturating_sub(1);
        if n == 0 {
            return None;
        }
        let neighbours = |i: usize| {
            springs[offsets[i] as usize..offsets[i + 1] as usize]
                .iter()
                .map(|s| s.neighbour as usize)
        };
        if n <= capacity {
            let mut plan = RelaxPatches {
                rings: 0,
                whole: true,
                ..RelaxPatches::default()
            };
            let core: Vec<usize> = (0..n).collect();
            plan.push_patch(&[core], offsets, springs, &mut vec![u32::MAX; n]);
            return Some(plan);
        }
        let rings = PATCH_RINGS as usize;
        let mut plan = RelaxPatches {
            rings: PATCH_RINGS,
            whole: false,
            ..RelaxPatches::default()
        };
        let mut assigned = vec![false; n];
        // Scratch per skin vertex, back to "none" after each patch (dense arrays, not hash
        // sets: a million-vertex skin plans in a fraction of the time): the ring of each vertex
        // in the patch being built (usize::MAX: not in it), whether the core's search has seen
        // it, and its local index in the patch (u32::MAX: none).
        let mut ring_of = vec![usize::MAX; n];
        let mut seen = vec![false; n];
        let mut local_of = vec![u32::MAX; n];
        let mut target = capacity / 2;
        for seed in 0..n {
            if assigned[seed] {
                continue;
            }
            // Grow a core breadth-first over unassigned vertices, then its halo; shrink the
            // core until core and halo fit.
            let order = grow_core(seed, capacity, &assigned, &mut seen, &neighbours);
            let mut size = target.min(order.len());
            let layers = loop {
                let layers = layers_of(&order[..size], rings, &mut ring_of, &neighbours);
                let total: usize = layers.iter().map(Vec::len).sum();
                if total <= capacity {
                    // Grow the next patch's core when this one left room.
                    if total < capacity * 7 / 8 && size == target {
                        target = (target + target / 8).min(capacity);
                    }
                    break layers;
                }
                if size == 1 {
                    return None;
                }
                size = (size * 7 / 8).max(1);
                target = size;
            };
            for &v in &layers[0] {
                assigned[v] = true;
            }
            plan.push_patch(&layers, offsets, springs, &mut local_of);
        }
        Some(plan)
    }

    /// Appends one patch whose local vertices are `layers` (core, then ring 1, 2, ...).
    /// `local_of` is scratch, one entry per skin vertex, all `u32::MAX` on entry and on return.
    fn push_patch(
        &mut self,
        layers: &[Vec<usize>],
        offsets: &[u32],
        springs: &[Spring],
        local_of: &mut [u32],
    ) {
        let first = self.local_vertex.len();
        self.info.push(first as u32);
        let mut count = 0u32;
        for d in 0..=self.rings as usize {
            if let Some(layer) = layers.get(d) {
                for &v in layer {
                    local_of[v] = count;
                    self.local_vertex.push(v as u32);
                    count += 1;
                }
            }
            self.info.push(count);
        }
        if self.local_offsets.is_empty() {
            self.local_offsets.push(0);
        }
        let updated = if self.whole {
            count as usize
        } else {
            self.info[self.info.len() - 2] as usize
        };
        for l in 0..count as usize {
            if l < updated {
                let v = self.local_vertex[first + l] as usize;
                for s in &springs[offsets[v] as usize..offsets[v + 1] as usize] {
                    let j = local_of[s.neighbour as usize];
                    assert_ne!(
                        j,
                        u32::MAX,
                        "an updated vertex's neighbours are in its patch"
                    );
                    self.local_springs.push(Spring { neighbour: j, ..*s });
                }
            }
            self.local_offsets.push(self.local_springs.len() as u32);
        }
        for &v in &self.local_vertex[first..] {
            local_of[v as usize] = u32::MAX;
        }
    }
}

/// Up to `limit` unassigned vertices breadth-first from `seed` (sorted, so that the core's
/// writes are in skin order). `seen` is scratch, all `false` on entry and on return.
fn grow_core<I: Iterator<Item = usize>>(
    seed: usize,
    limit: usize,
    assigned: &[bool],
    seen: &mut [bool],
    neighbours: &impl Fn(usize) -> I,
) -> Vec<usize> {
    let mut order = vec![seed];
    seen[seed] = true;
    let mut head = 0;
    while head < order.len() && order.len() < limit {
        let v = order[head];
        head += 1;
        for j in neighbours(v) {
            if order.len() >= limit {
                break;
            }
            if !assigned[j] && !seen[j] {
                seen[j] = true;
                order.push(j);
            }
        }
    }
    for &v in &order {
        seen[v] = false;
    }
    order
}

/// The core (sorted) and its rings `1..=rings` around it, breadth-first. `ring_of` is scratch,
/// all `usize::MAX` on entry and on return.
fn layers_of<I: Iterator<Item = usize>>(
    core: &[usize],
    rings: usize,
    ring_of: &mut [usize],
    neighbours: &impl Fn(usize) -> I,
) -> Vec<Vec<usize>> {
    let mut core = core.to_vec();
    core.sort_unstable();
    for &v in &core {
        ring_of[v] = 0;
    }
    let mut layers = vec![core];
    for d in 1..=rings {
        let mut next = Vec::new();
        for &v in &layers[d - 1] {
            for j in neighbours(v) {
                if ring_of[j] == usize::MAX {
                    ring_of[j] = d;
                    next.push(j);
                }
            }
        }
        layers.push(next);
    }
    for layer in &layers {
        for &v in layer {
            ring_of[v] = usize::MAX;
        }
    }
    layers
}

/// Twin of `relax_patch.wgsl`: `iterations` Jacobi iterations (at most
/// [`RelaxPatches::max_iterations`]) from `x` into `out`, patch by patch. Writes every core
/// vertex of `out`, that is every vertex. Returns the last iteration's largest step over the
/// core vertices, `max |x^k - x^(k-1)|` as [`super::residual`] measures it — on a one-patch
/// skin the step of every vertex, which the shader folds into the convergence check itself.
pub fn relax_patched(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    plan: &RelaxPatches,
    iterations: u32,
    x: &[[f32; 4]],
    out: &mut [[f32; 4]],
) -> f32 {
    assert!(iterations >= 1 && iterations <= plan.max_iterations());
    let mut step = 0.0f32;
    let stride = plan.stride();
    // The patch's positions (the shader's workgroup array) and the new ones (its registers).
    let mut pos = vec![[0.0f32; 3]; MAX_PATCH_CAPACITY];
    let mut next = vec![[0.0f32; 3]; MAX_PATCH_CAPACITY];
    for p in 0..plan.patch_count() {
        let info = &plan.info[p * stride..(p + 1) * stride];
        let first = info[0] as usize;
        let count = info[stride - 1] as usize;
        let local = &plan.local_vertex[first..first + count];
        for (l, &v) in local.iter().enumerate() {
            pos[l] = xyz(x[v as usize]);
        }
        for t in 1..=iterations {
            // Ring <= iterations - t is still exact after iteration t.
            let ring = (iterations - t).min(plan.rings) as usize;
            let updated = info[1 + ring] as usize;
            for (l, n) in next.iter_mut().enumerate().take(updated) {
                *n = relax_local(params, anchors, plan, first, l, &pos);
            }
            if t == iterations {
                for l in 0..info[1] as usize {
                    let d = sub(next[l], pos[l]);
                    step = step.max(dot(d, d).sqrt());
                }
            }
            pos[..updated].copy_from_slice(&next[..updated]);
        }
        for l in 0..info[1] as usize {
            let q = pos[l];
            out[local[l] as usize] = [q[0], q[1], q[2], 1.0];
        }
    }
    step
}

/// [`super::relax_vertex`] of local vertex `l` of the patch whose first local is `first`,
/// reading the patch's positions `pos`: the same statements in the same order.
fn relax_local(
    params: &RelaxParams,
    anchors: &[[f32; 4]],
    plan: &RelaxPatches,
    first: usize,
    l: usize,
    pos: &[[f32; 3]],
) -> [f32; 3] {
    let i = plan.local_vertex[first + l] as usize;
    let k = first + l;
    let own =
        &plan.local_springs[plan.local_offsets[k] as usize..plan.local_offsets[k + 1] as usize];
    vertex_update(
        params,
        pos[l],
        anchors[i],
        own,
        |m| pos[m],
        |m| xyz(anchors[plan.local_vertex[first + m] as usize]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cpu::relax::relax_step;
    use crate::cpu::relax::tests::{jittered_anchors, random_model};

    /// Patched iterations are plain Jacobi iterations bit for bit, on a skin of one patch (any
    /// count of iterations) and on skins of many patches (up to the plan's rings); every
    /// vertex is the core of exactly one patch, and every patch fits.
    #[test]
    fn patched_iterations_are_plain_iterations_bit_for_bit() {
        for (seed, target, capacity, counts) in [
            (5u64, 400usize, 1365, vec![1u32, 2, 7, 30]),
            (8, 2000, 2730, vec![1, 2, 7, 30]),
            (6, 3000, 512, vec![1, 2, 3]),
            (7, 9000, 1365, vec![3]),
        ] {
            let model = random_model(seed, target, Default::default());
            let n = model.vertex_count();
            let plan =
                RelaxPatches::new(model.spring_offsets(), &model.springs, capacity).expect("plan");
            assert_eq!(plan.whole, n <= capacity, "{n} vertices");
            if !plan.whole {
                assert!(plan.patch_count() > 1);
            }
            let stride = plan.stride();
            let mut cores = vec![0u32; n];
            for p in 0..plan.patch_count() {
                let info = &plan.info[p * stride..(p + 1) * stride];
                assert!(info[stride - 1] as usize <= capacity, "patch {p} fits");
                for l in 0..info[1] as usize {
                    cores[plan.local_vertex[info[0] as usize + l] as usize] += 1;
                }
            }
            assert!(cores.iter().all(|&c| c == 1), "each vertex in one core");

            let anchors = jittered_anchors(&model.rest_positions, seed, |_| 1.0);
            let p = &model.relax_params;
            for &k in &counts {
                let mut plain = anchors.clone();
                let mut next = vec![[0.0f32; 4]; n];
                for _ in 0..k {
                    relax_step(
                        p,
                        &anchors,
                        model.spring_offsets(),
                        &model.springs,
                        &plain,
                        &mut next,
                    );
                    std::mem::swap(&mut plain, &mut next);
                }
                let mut patched = vec![[f32::NAN; 4]; n];
                let step = relax_patched(p, &anchors, &plan, k, &anchors, &mut patched);
                // The step of the last iteration, as the residual measures it.
                assert_eq!(
                    step.to_bits(),
                    crate::cpu::relax::residual(&plain, &next).to_bits(),
                    "seed {seed}, {k} iterations: the step"
                );
                for i in 0..n {
                    assert_eq!(
                        plain[i].map(f32::to_bits),
                        patched[i].map(f32::to_bits),
                        "seed {seed}, {k} iterations, vertex {i}"
                    );
                }
            }
        }
    }
}
