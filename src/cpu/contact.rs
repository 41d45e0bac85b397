//! CPU twin of the contact passes (`shaders/contact*.wgsl`): skin that does not pass through
//! other skin.
//!
//! Relaxation and the volume term move each vertex with no regard for the skin around it,
//! so where two parts of the body meet (a galloping wolf's fore and hind legs, the thigh and
//! the tail root, the ear base against the neck) one sheet can pass through the other. After
//! the volume projections, `contact_steps` steps push each vertex out of the skin it is
//! entering (Jacobi: every vertex reads the positions of the step before).
//!
//! ## The pair
//!
//! A vertex `v` and a triangle `t` of the skin that does not contain it act when
//!
//! ```text
//! n = unit normal of t now,  d = n · x_v − n · a_t        (signed distance to t's plane)
//!     n_v · n ≤ 0                      (the two sheets face each other now)
//!     −depth_v ≤ d < g                 (closer than allowed, not deep behind)
//!     x_v − d n lies inside t          (v is over the triangle, not beside it)
//!     N_v · N_t ≤ SAME_FACING_COS      (at rest t was not v's own smooth skin)
//! g = thickness                          where t was farther than `memory` at rest
//!   = min(thickness, rest distance)      nearer, with v in front of t at rest (a fold may
//!                                        close to its rest gap, so rest is a fixed point)
//!   (no pair)                            nearer, with v behind t at rest (the two sheets
//!                                        of an ear; skin the author made to overlap)
//! ```
//!
//! `n_v` is the vertex's normal on the same positions (the `normals` pass), `N` the rest
//! normals (`skin::contact::rest_normals`), the rest distance `math::point_triangle_distance`
//! of the rest positions. Of the acting pairs the deepest (`p = g − d`, ties to the lower
//! triangle index) pushes: `x_v += stiffness · min(p, max_push_v) · n`. The push is written to
//! a buffer and added by `volume_apply` with λ = 1, and the volume projections run again after
//! the last step, so the skin ends at its rest volume.
//!
//! ## Finding the pairs every step: a hash of the triangles
//!
//! A pair acts only when `v` is within `reach = max(thickness, every depth_v)` of `t`, so within
//! `reach + ρ` of its centroid (`ρ` the largest centroid-to-corner distance of any triangle,
//! this step). Each step the triangles are sorted into cubic cells of side
//! `h = CELL_SIZE_FACTOR · (reach + ρ)` — at least that — hashed to `buckets` buckets, and
//! within a bucket into `NORMAL_CLASSES` classes by the direction of their normal now; then
//! the ball around any vertex lies in the 3 × 3 × 3 cells around its own, and a vertex reads
//! those 27 buckets' triangles (plane first, corners only if the plane lets it through) but
//! for the classes whose every
//! normal faces its way (`facing_classes`: those never act). Buckets that two cells share only
//! add triangles that do not act, so the result is the deepest pair over every triangle of the
//! skin, whatever the hash and the order within a bucket (`tests/contact.rs` holds it against
//! that brute force):
//!
//! ```text
//! contact_bounds       per triangle: ρ_t into bounds[0] (integer max of the bits, ρ ≥ 0)
//! contact_count        per triangle: key = bucket(cell(centroid)) · NORMAL_CLASSES + class(n),
//!                      table[key] += 1 (integer atomics)
//! contact_scan_sums    per SCAN_CHUNK entries of the table: their sum
//! contact_scan_chunks  one thread: exclusive prefix of the chunk sums, starts[K] = total,
//!                      bounds[1] = h, bounds[0] = 0 (ready for the next step)
//! contact_scan_starts  per chunk: starts[k] = the exclusive prefix of the table
//! contact_scatter      per triangle: slot = starts[key] + (table[key] −= 1), the triangle's
//!                      corners, index and plane into the slot (the table ends at zero)
//! contact              per vertex: its deepest pair in the 27 buckets, its push
//! ```
//!
//! Every sum is of integers, so the GPU's atomics give the CPU's counts exactly; the order
//! within a bucket differs between the twins and does not matter. The cost is a few passes
//! over the triangles and, per vertex, the planes of the triangles of 27 cells of side
//! `reach + ρ` that do not face its way.

use rayon::prelude::*;

use crate::layout::ContactParams;
use crate::layout::{table_entries, NORMAL_CLASSES, SCAN_CHUNK};
use crate::math::vec3::{add, cross, dot, scale, sub, xyz, V3};

/// Most contact steps a rig may ask for (each is nine GPU passes).
pub const MAX_STEPS: u32 = 16;

/// A class is skipped by a vertex when each of its four corner directions (unnormalised, of
/// length 1 to √3) has at least this dot product with the vertex's normal: a margin far above
/// rounding, so a skipped class holds no triangle the pair test would take.
pub const CLASS_SKIP_DOT: f32 = 1e-3;
/// The hash's cell side over `reach + ρ`: 1 makes the ball around a vertex fit the 3 × 3 × 3
/// cells around its own; the rest is room for rounding.
pub const CELL_SIZE_FACTOR: f32 = 1.001;
/// Cell coordinates are clamped to ± this (a vertex far out shares a cell, it is not lost).
pub const CELL_LIMIT: f32 = 1_048_576.0;
/// Largest triangle radius `contact_bounds` records (a non-finite one counts as this).
pub const RADIUS_LIMIT: f32 = 1e30;

/// The cell side for the largest triangle radius `radius`: the pair test's reach plus it.
#[inline]
pub fn contact_cell_size(params: &ContactParams, radius: f32) -> f32 {
    CELL_SIZE_FACTOR * (params.reach + radius)
}

/// A cell coordinate along one axis: `floor(x / h)`, clamped.
#[inline]
pub fn contact_cell_coord(x: f32, h: f32) -> f32 {
    (x / h).floor().clamp(-CELL_LIMIT, CELL_LIMIT)
}

/// The cell hash's multipliers, one per axis: three large primes (Teschner et al., *Optimized
/// Spatial Hashing for Collision Detection of Deformable Objects*, 2003), so cells that differ
/// in one coordinate land in unrelated buckets.
pub const CELL_HASH: [u32; 3] = [73_856_093, 19_349_663, 83_492_791];

/// Most runs of consecutive classes one vertex reads: a run needs a skipped class after it,
/// so `NORMAL_CLASSES` (24) classes hold at most 12.
pub const MAX_CLASS_RUNS: usize = NORMAL_CLASSES as usize / 2;

/// The bucket of cell `c` (`buckets` a power of two).
#[inline]
pub fn contact_bucket(c: [i32; 3], buckets: u32) -> u32 {
    let [x, y, z] = c.map(|k| k as u32);
    (x.wrapping_mul(CELL_HASH[0]) ^ y.wrapping_mul(CELL_HASH[1]) ^ z.wrapping_mul(CELL_HASH[2]))
        & (buckets - 1)
}

/// The class of direction `n`: the cube face its largest component points to (ties to the
/// lower axis), then the signs of the other two (in the face's order, `class_corner`).
#[inline]
pub fn normal_class(n: V3) -> u32 {
    let (ax, ay, az) = (n[0].abs(), n[1].abs(), n[2].abs());
    let axis = if ax >= ay && ax >= az {
        0
    } else if ay >= az {
        1
    } else {
        2
    };
    let (major, u, v) = match axis {
        0 => (n[0], n[1], n[2]),
        1 => (n[1], n[2], n[0]),
        _ => (n[2], n[0], n[1]),
    };
    let face = 2 * axis + u32::from(major < 0.0);
    face * 4 + 2 * u32::from(u >= 0.0) + u32::from(v >= 0.0)
}

/// Corner `k` (0..4) of class `class`'s patch of directions, unnormalised: the patch is the
/// quarter of a cube face between them, bounded by great circles.
#[inline]
pub fn class_corner(class: u32, k: u32) -> V3 {
    let face = class / 4;
    let axis = face / 2;
    let major = if face.is_multiple_of(2) { 1.0 } else { -1.0 };
    let u = if (class / 2) % 2 == 1 {
        (k / 2) as f32
    } else {
        -((k / 2) as f32)
    };
    let v = if class % 2 == 1 {
        (k % 2) as f32
    } else {
        -((k % 2) as f32)
    };
    match axis {
        0 => [major, u, v],
        1 => [v, major, u],
        _ => [u, v, major],
    }
}

/// The classes (bits) that may hold a triangle facing normal `nv`: all but those whose four
/// corners each face its way by `CLASS_SKIP_DOT` (their patch lies in `nv`'s open hemisphere,
/// so every normal in it faces `nv`'s way and the pair test would refuse it).
#[inline]
pub fn facing_classes(nv: V3) -> u32 {
    let mut mask = 0u32;
    for class in 0..NORMAL_CLASSES {
        let mut all_ahead = true;
        for k in 0..4 {
            // Not `<=`: a NaN normal skips nothing, as the shader's `!(... > ...)`.
            if dot(class_corner(class, k), nv).partial_cmp(&CLASS_SKIP_DOT)
                != Some(std::cmp::Ordering::Greater)
            {
                all_ahead = false;
            }
        }
        if !all_ahead {
            mask |= 1 << class;
        }
    }
    mask
}

/// A triangle's unit normal and plane offset `(n, n · a)`; all zero for a degenerate one (the
/// shader's `!(len > 0.0)` also catches a non-finite one).
#[inline]
pub fn triangle_plane(a: V3, b: V3, c: V3) -> [f32; 4] {
    let m = cross(sub(b, a), sub(c, a));
    let len = dot(m, m).sqrt();
    if len.is_nan() || len <= 0.0 {
        return [0.0; 4];
    }
    let n = scale(m, 1.0 / len);
    [n[0], n[1], n[2], dot(n, a)]
}

/// A triangle's centroid.
#[inline]
fn centroid(a: V3, b: V3, c: V3) -> V3 {
    scale(add(add(a, b), c), 1.0 / 3.0)
}

/// A triangle's largest centroid-to-corner distance, at most `RADIUS_LIMIT`.
#[inline]
pub fn triangle_radius(a: V3, b: V3, c: V3) -> f32 {
    let m = centroid(a, b, c);
    let len = |p: V3| dot(sub(p, m), sub(p, m)).sqrt();
    let r = len(a).max(len(b)).max(len(c));
    if r < RADIUS_LIMIT {
        r
    } else {
        RADIUS_LIMIT
    }
}

/// A triangle's key in the hash: the bucket of its centroid's cell (side `h`) and the class of
/// its normal.
#[inline]
pub fn triangle_key(a: V3, b: V3, c: V3, h: f32, buckets: u32) -> u32 {
    let m = centroid(a, b, c);
    let n = triangle_plane(a, b, c);
    let cell = m.map(|x| contact_cell_coord(x, h) as i32);
    contact_bucket(cell, buckets) * NORMAL_CLASSES + normal_class([n[0], n[1], n[2]])
}

fn corners(positions: &[[f32; 4]], t: [u32; 3]) -> [V3; 3] {
    t.map(|k| xyz(positions[k as usize]))
}

/// The hash's working arrays, in the engine's buffers' sizes (`ContactGrid::new`).
#[derive(Clone, Debug)]
pub struct ContactGrid {
    /// `[largest triangle radius (bits), cell side h (bits)]`.
    pub bounds: [u32; 2],
    /// Per key, its triangles (zero between steps).
    pub table: Vec<u32>,
    /// Per `SCAN_CHUNK` entries of the table, their sum, then its exclusive prefix (the
    /// scan passes' scratch).
    pub chunk_sums: Vec<u32>,
    /// Per key, the first slot of its triangles; `starts[K]` is the triangle count.
    pub starts: Vec<u32>,
    /// Per triangle, its key.
    pub keys: Vec<u32>,
    /// Per slot, the triangle's corners and index.
    pub cell_corners: Vec<[u32; 4]>,
    /// Per slot, the triangle's plane (`triangle_plane`).
    pub cell_planes: Vec<[f32; 4]>,
}

impl ContactGrid {
    /// All zero, sized for the triangles and buckets of `params` (as the engine sizes its
    /// buffers), ready for the first step.
    pub fn new(params: &ContactParams) -> ContactGrid {
        let entries = table_entries(params);
        let t = params.triangle_count as usize;
        ContactGrid {
            bounds: [0; 2],
            table: vec![0; entries],
            chunk_sums: vec![0; params.chunk_count as usize],
            starts: vec![0; entries + 1],
            keys: vec![0; t],
            cell_corners: vec![[0; 4]; t],
            cell_planes: vec![[0.0; 4]; t],
        }
    }
}

/// `contact_bounds`: the largest triangle radius into `bounds[0]` (as the GPU's atomic max of
/// the bits, which orders non-negative floats as their values).
pub fn contact_bounds(positions: &[[f32; 4]], triangles: &[[u32; 3]], bounds: &mut [u32; 2]) {
    let most = triangles
        .par_iter()
        .map(|&t| {
            let [a, b, c] = corners(positions, t);
            triangle_radius(a, b, c).to_bits()
        })
        .max()
        .unwrap_or(0);
    bounds[0] = bounds[0].max(most);
}

/// `contact_count`: each triangle's key, and the count of every key into `table`.
pub fn contact_count(
    params: &ContactParams,
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    bounds: &[u32; 2],
    table: &mut [u32],
    keys: &mut [u32],
) {
    let h = contact_cell_size(params, f32::from_bits(bounds[0]));
    keys.par_iter_mut()
        .zip(triangles.par_iter())
        .with_min_len(1024)
        .for_each(|(key, &t)| {
            let [a, b, c] = corners(positions, t);
            *key = triangle_key(a, b, c, h, params.buckets);
        });
    for &key in keys.iter() {
        table[key as usize] += 1;
    }
}

/// `contact_scan_sums`: the sum of each `SCAN_CHUNK` entries of the table.
pub fn contact_scan_sums(table: &[u32], chunk_sums: &mut [u32]) {
    for (j, sum) in chunk_sums.iter_mut().enumerate() {
        let start = j * SCAN_CHUNK as usize;
        let end = (start + SCAN_CHUNK as usize).min(table.len());
        *sum = table[start..end].iter().sum();
    }
}

/// `contact_scan_chunks`: the chunk sums become their exclusive prefix, `starts[K]` the total;
/// the cell side of this step into `bounds[1]` and the radius cleared for the next.
pub fn contact_scan_chunks(
    params: &ContactParams,
    bounds: &mut [u32; 2],
    chunk_sums: &mut [u32],
    starts: &mut [u32],
) {
    let mut run = 0u32;
    for sum in chunk_sums.iter_mut() {
        let s = *sum;
        *sum = run;
        run += s;
    }
    starts[table_entries(params)] = run;
    bounds[1] = contact_cell_size(params, f32::from_bits(bounds[0])).to_bits();
    bounds[0] = 0;
}

/// `contact_scan_starts`: `starts[k]`, the exclusive prefix of the table, chunk by chunk.
pub fn contact_scan_starts(table: &[u32], chunk_sums: &[u32], starts: &mut [u32]) {
    for (j, &prefix) in chunk_sums.iter().enumerate() {
        let start = j * SCAN_CHUNK as usize;
        let end = (start + SCAN_CHUNK as usize).min(table.len());
        let mut run = prefix;
        for k in start..end {
            starts[k] = run;
            run += table[k];
        }
    }
}

/// `contact_scatter`: every triangle into a slot of its key (the GPU takes the slots of a key
/// in any order, this twin in triangle order), the table counted back down to zero.
pub fn contact_scatter(
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    keys: &[u32],
    starts: &[u32],
    table: &mut [u32],
    cell_corners: &mut [[u32; 4]],
    cell_planes: &mut [[f32; 4]],
) {
    for (t, (&tri, &key)) in triangles.iter().zip(keys).enumerate() {
        let key = key as usize;
        table[key] -= 1;
        let slot = (starts[key] + table[key]) as usize;
        let [a, b, c] = corners(positions, tri);
        cell_corners[slot] = [tri[0], tri[1], tri[2], t as u32];
        cell_planes[slot] = triangle_plane(a, b, c);
    }
}

/// The first half of the pair test, on the triangle's plane alone (what the hash stores
/// contiguously, so most triangles are refused after one read): the signed distance `d` of
/// `x` (normal `nv`, depth `depth`) from `plane` where the two face each other and
/// `−depth ≤ d < thickness`, else `None`.
#[inline]
pub fn plane_distance(
    params: &ContactParams,
    x: V3,
    nv: V3,
    depth: f32,
    plane: [f32; 4],
) -> Option<f32> {
    let n = [plane[0], plane[1], plane[2]];
    // Degenerate triangles have a zero plane (`triangle_plane`); the shader's `!(... > 0.0)`.
    if dot(n, n).partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
        return None;
    }
    if dot(nv, n) > 0.0 {
        return None;
    }
    let d = dot(n, x) - plane[3];
    if d >= params.thickness || d < -depth {
        return None;
    }
    Some(d)
}

/// The rest of the pair test, for a pair `plane_distance` let through at `d`: how deep vertex
/// `i` (at `x`; at rest `rest_x`, normal `rest_n`) is inside the gap of the triangle `corners`
/// (`[a, b, c, index]`, plane `plane` now): `g − d` where the pair acts (see the module doc),
/// 0 where it does not.
#[expect(
    clippy::too_many_arguments,
    reason = "the arguments of the shader's pair_depth"
)]
#[inline]
pub fn pair_depth(
    params: &ContactParams,
    positions: &[[f32; 4]],
    rest: &[[f32; 4]],
    i: u32,
    x: V3,
    d: f32,
    rest_x: [f32; 4],
    rest_n: V3,
    corners: [u32; 4],
    plane: [f32; 4],
) -> f32 {
    let n = [plane[0], plane[1], plane[2]];
    if corners[0] == i || corners[1] == i || corners[2] == i {
        return 0.0;
    }
    let [a, b, c] = [0, 1, 2].map(|k| xyz(positions[corners[k] as usize]));
    let q = sub(x, scale(n, d));
    let inside = dot(cross(sub(b, a), sub(q, a)), n) >= 0.0
        && dot(cross(sub(c, b), sub(q, b)), n) >= 0.0
        && dot(cross(sub(a, c), sub(q, c)), n) >= 0.0;
    if !inside {
        return 0.0;
    }
    let [ra, rb, rc] = [0, 1, 2].map(|k| xyz(rest[corners[k] as usize]));
    let rm = cross(sub(rb, ra), sub(rc, ra));
    let rlen = dot(rm, rm).sqrt();
    let rn = if rlen > 0.0 {
        scale(rm, 1.0 / rlen)
    } else {
        [0.0; 3]
    };
    if dot(rest_n, rn) > crate::skin::contact::SAME_FACING_COS {
        return 0.0;
    }
    let rest_p = xyz(rest_x);
    let rd = crate::math::point_triangle_distance(rest_p, ra, rb, rc);
    let mut gap = params.thickness;
    if rd < params.memory {
        if dot(rn, sub(rest_p, ra)) < 0.0 {
            return 0.0;
        }
        gap = params.thickness.min(rd);
    }
    if d >= gap {
        return 0.0;
    }
    gap - d
}

/// Whether pair `(p, t)` beats the deepest so far `(deepest, best)`: deeper, or as deep with a
/// lower triangle index, so the choice does not depend on the order pairs are read in.
#[inline]
pub fn deeper(p: f32, t: u32, deepest: f32, best: u32) -> bool {
    p > deepest || (p == deepest && p > 0.0 && t < best)
}

/// The read-only bindings of `contact.wgsl` (0 to 8, in that order): what every vertex of the
/// `contact` pass reads, the step's positions and the hash `contact_scatter` filled.
#[derive(Clone, Copy, Debug)]
pub struct ContactInputs<'a> {
    /// The pass's constants (`thickness`, `memory`, `stiffness`, `buckets`, …).
    pub params: &'a ContactParams,
    /// The positions of this step (`w` unused).
    pub positions: &'a [[f32; 4]],
    /// The vertex normals on `positions` (the `normals` pass).
    pub normals: &'a [[f32; 4]],
    /// The rest positions, `w` the vertex's depth (how far behind a triangle it may be taken).
    pub rest: &'a [[f32; 4]],
    /// The rest normals, `w` the vertex's largest push (`max_push`).
    pub rest_normals: &'a [[f32; 4]],
    /// `[largest triangle radius, cell side h]` as bits (`ContactGrid::bounds`).
    pub bounds: &'a [u32; 2],
    /// Per hash key, its first slot (`ContactGrid::starts`).
    pub starts: &'a [u32],
    /// Per slot, the triangle's corners and index (`ContactGrid::cell_corners`).
    pub cell_corners: &'a [[u32; 4]],
    /// Per slot, the triangle's plane (`ContactGrid::cell_planes`).
    pub cell_planes: &'a [[f32; 4]],
}

/// One vertex's push: `stiffness · min(p, max_push) · n` of its deepest acting pair in the
/// 27 cells around it, or zero; `w` = 1.
#[inline]
pub fn contact_vertex(inputs: &ContactInputs, i: usize) -> [f32; 4] {
    let ContactInputs {
        params,
        positions,
        normals,
        rest,
        rest_normals,
        bounds,
        starts,
        cell_corners,
        cell_planes,
    } = *inputs;
    let x = xyz(positions[i]);
    let nv = xyz(normals[i]);
    let rest_x = rest[i];
    let rest_n = xyz(rest_normals[i]);
    let h = f32::from_bits(bounds[1]);
    let mask = facing_classes(nv);
    let cell = x.map(|c| contact_cell_coord(c, h) as i32);
    // The runs of classes the vertex reads, each one range of slots in a bucket.
    let mut runs = [(0u32, 0u32); MAX_CLASS_RUNS];
    let mut run_count = 0;
    let mut class = 0;
    while class < NORMAL_CLASSES {
        if mask & (1 << class) == 0 {
            class += 1;
            continue;
        }
        let first = class;
        while class < NORMAL_CLASSES && mask & (1 << class) != 0 {
            class += 1;
        }
        runs[run_count] = (first, class);
        run_count += 1;
    }
    let mut deepest = 0.0f32;
    let mut best = u32::MAX;
    let mut along = [0.0f32; 3];
    for dz in -1..=1 {
        for dy in -1..=1 {
            for dx in -1..=1 {
                let c = [cell[0] + dx, cell[1] + dy, cell[2] + dz];
                let base = contact_bucket(c, params.buckets) * NORMAL_CLASSES;
                for &(first, end) in &runs[..run_count] {
                    let (from, to) = (
                        starts[(base + first) as usize],
                        starts[(base + end) as usize],
                    );
                    for k in from as usize..to as usize {
                        let plane = cell_planes[k];
                        let Some(d) = plane_distance(params, x, nv, rest_x[3], plane) else {
                            continue;
                        };
                        let corners = cell_corners[k];
                        let p = pair_depth(
                            params, positions, rest, i as u32, x, d, rest_x, rest_n, corners, plane,
                        );
                        if deeper(p, corners[3], deepest, best) {
                            deepest = p;
                            best = corners[3];
                            along = [plane[0], plane[1], plane[2]];
                        }
                    }
                }
            }
        }
    }
    let s = params.stiffness * deepest.min(rest_normals[i][3]);
    let push = scale(along, s);
    [push[0], push[1], push[2], 1.0]
}

/// `contact`: every vertex's push into `push` (binding 9; `w` = 1, the weight `volume_apply`
/// reads).
pub fn contact(inputs: &ContactInputs, push: &mut [[f32; 4]]) {
    push.par_iter_mut()
        .enumerate()
        .with_min_len(256)
        .for_each(|(i, p)| *p = contact_vertex(inputs, i));
}

/// One contact step's pushes of positions `x` (normals `normals`): the hash passes, then
/// `contact`, in the engine's order.
#[expect(clippy::too_many_arguments, reason = "the contact passes' inputs")]
pub fn contact_pushes(
    params: &ContactParams,
    x: &[[f32; 4]],
    normals: &[[f32; 4]],
    triangles: &[[u32; 3]],
    rest: &[[f32; 4]],
    rest_normals: &[[f32; 4]],
    grid: &mut ContactGrid,
    push: &mut [[f32; 4]],
) {
    contact_bounds(x, triangles, &mut grid.bounds);
    contact_count(
        params,
        x,
        triangles,
        &grid.bounds,
        &mut grid.table,
        &mut grid.keys,
    );
    contact_scan_sums(&grid.table, &mut grid.chunk_sums);
    contact_scan_chunks(
        params,
        &mut grid.bounds,
        &mut grid.chunk_sums,
        &mut grid.starts,
    );
    contact_scan_starts(&grid.table, &grid.chunk_sums, &mut grid.starts);
    contact_scatter(
        x,
        triangles,
        &grid.keys,
        &grid.starts,
        &mut grid.table,
        &mut grid.cell_corners,
        &mut grid.cell_planes,
    );
    let inputs = ContactInputs {
        params,
        positions: x,
        normals,
        rest,
        rest_normals,
        bounds: &grid.bounds,
        starts: &grid.starts,
        cell_corners: &grid.cell_corners,
        cell_planes: &grid.cell_planes,
    };
    contact(&inputs, push);
}

/// The λ that makes `volume_apply` add a contact push as it is (`x += (1 · 1) · push`).
pub const UNIT_STEP: [f32; 4] = [1.0, 0.0, 0.0, 0.0];

/// The model's contact steps (`Model::contact_steps`) of `x` in place: normals, the contact
/// passes, volume_apply, in that order each time (the model's frame then projects the volume
/// again).
pub fn resolve_contact(model: &crate::model::Model, x: &mut [[f32; 4]]) {
    let skin = &model.skin;
    let params = &model.contact_params;
    let mut normals = vec![[0.0f32; 4]; x.len()];
    let mut push = vec![[0.0f32; 4]; x.len()];
    let mut grid = ContactGrid::new(params);
    for _ in 0..model.contact_steps() {
        super::normals(
            x,
            &skin.triangles,
            &skin.triangle_offsets,
            &skin.vertex_triangles,
            &mut normals,
        );
        contact_pushes(
            params,
            x,
            &normals,
            &skin.triangles,
            &model.contact_rest,
            &model.contact_rest_normals,
            &mut grid,
            &mut push,
        );
        super::volume::volume_apply(&push, UNIT_STEP, x);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Point `i` of `n` spread over the unit sphere (a spiral of heights `1 − 2 (i + offset) / n`,
    /// turning by `turn` radians a point).
    fn sphere_point(i: usize, n: usize, offset: f32, turn: f32) -> V3 {
        let z = 1.0 - 2.0 * (i as f32 + offset) / n as f32;
        let phi = i as f32 * turn;
        let r = (1.0 - z * z).sqrt();
        [r * phi.cos(), r * phi.sin(), z]
    }

    /// Every direction falls in a class whose patch holds it: a positive combination of its
    /// four corners (each corner on the right side of the patch's great circles).
    #[test]
    fn each_direction_lies_in_its_class_patch() {
        for i in 0..2000 {
            let n = sphere_point(i, 2000, 0.5, 2.399_963);
            let class = normal_class(n);
            assert!(class < NORMAL_CLASSES);
            let c = [0, 1, 3, 2].map(|k| class_corner(class, k));
            // n is inside the spherical quadrilateral c0 c1 c3 c2 (in one winding or the other).
            let sides: Vec<f32> = (0..4)
                .map(|k| dot(cross(c[k], c[(k + 1) % 4]), n))
                .collect();
            let inside = sides.iter().all(|&s| s >= -1e-6) || sides.iter().all(|&s| s <= 1e-6);
            assert!(inside, "{n:?} in class {class}: {sides:?}");
        }
    }

    /// A skipped class holds no direction facing the vertex's normal, and a vertex skips the
    /// classes near its own normal (so its own smooth skin costs nothing).
    #[test]
    fn skipped_classes_face_the_vertex_way() {
        for i in 0..500 {
            let nv = sphere_point(i, 500, 0.5, 2.399_963);
            let mask = facing_classes(nv);
            assert_eq!(
                mask & (1 << normal_class(nv)),
                0,
                "{nv:?} skips its own class"
            );
            for j in 0..500 {
                let n = sphere_point(j, 500, 0.25, 1.234_567);
                if dot(n, nv) <= 0.0 {
                    assert_ne!(mask & (1 << normal_class(n)), 0, "{nv:?} skips {n:?}");
                }
            }
        }
    }

    #[test]
    fn the_scan_is_the_exclusive_prefix() {
        let params = ContactParams {
            buckets: 4,
            chunk_count: crate::layout::chunk_count(4 * NORMAL_CLASSES as usize),
            ..Default::default()
        };
        let mut grid = ContactGrid::new(&params);
        let counts: Vec<u32> = (0..grid.table.len() as u32).map(|k| (k * 7) % 5).collect();
        grid.table.copy_from_slice(&counts);
        contact_scan_sums(&grid.table, &mut grid.chunk_sums);
        contact_scan_chunks(
            &params,
            &mut grid.bounds,
            &mut grid.chunk_sums,
            &mut grid.starts,
        );
        contact_scan_starts(&grid.table, &grid.chunk_sums, &mut grid.starts);
        let mut run = 0;
        for (k, &c) in counts.iter().enumerate() {
            assert_eq!(grid.starts[k], run, "entry {k}");
            run += c;
        }
        assert_eq!(grid.starts[counts.len()], run);
    }
}
