//! CPU twin of `shaders/volume_gradient.wgsl`, `volume_lambda.wgsl` and `volume_apply.wgsl`:
//! the skin held at its rest enclosed volume.
//!
//! Springs that pull toward anchors on rigid parts cannot keep the volume of a body whose hips
//! and stifles fold: the skin over the fold follows anchors that move closer together, and
//! the enclosed volume falls (the horse's gallop loses 8 % under LBS and nearly as much under
//! relaxation alone). After the relaxation, the skin is therefore projected onto the
//! constraint `V(x) = V0` by Lagrange steps (a Gauss-Newton step on one scalar constraint):
//!
//! ```text
//! V(x)  = 1/3 Σ_i (x_i − x_0) · g_i        (the divergence theorem over the closed skin)
//! g_i   = ∂V/∂x_i = 1/6 Σ_{t ∋ i} (b − a) × (c − a)     over the triangles (a, b, c) of i
//! λ     = k (V0 − V(x)) / Σ_i |g_i|²
//! x_i  += λ g_i
//! ```
//!
//! `g_i` is a third of vertex `i`'s area vector (the sum `normals` normalizes): the step moves
//! each vertex along its normal in proportion to the area around it, the smallest motion (in
//! the least-squares sense) that restores the volume to first order; `volume_projections`
//! steps (2 or 3) restore it to rounding. The form `(b − a) × (c − a)` equals the textbook
//! `b × c` summed over a closed fan, but does not grow with the distance from the origin, and
//! `x_0` (vertex 0) as the origin of the volume sum keeps a body far from the world origin
//! from cancelling digits.
//!
//! Where the correction goes (`locality`, `skin_params.volume_locality`): with per-vertex
//! weights `w_i` the least-squares step becomes
//!
//! ```text
//! w_i   = min(1, |x_i − A_i| / locality)² · c_i     (1 for every vertex without either)
//! c_i   = clamp((d_i − h/2) / h, 0, 1)             (the clearance factor; 1 when h = 0)
//! λ     = k (V0 − V(x)) / Σ_i w_i |g_i|²
//! x_i  += λ w_i g_i
//! ```
//!
//! `A_i` is the vertex's virtual anchor this frame. Skin that the anatomy carries rigidly
//! (its springs at rest, `x = A` to rounding) gets no correction; skin that the springs had to
//! move off its anchors — over a bending joint, a fold, a bulging muscle — takes it, in full
//! from `locality` on. So the volume a folding hip loses comes back around the hip, not
//! spread over the face and ears, and a pose that moves one leg leaves the far body where it
//! was. Measured on the eight dev clips (`examples/compare_all.rs`, most edge–triangle
//! crossings beyond the bind pose at the worst of 8 frames) at locality = 0.05 % of the
//! extent against the plain projection: human Walk 244 → 222 and Run 139 → 110 (LBS 220 and
//! 129), wolf Gallop 133 → 131, horse and fox unchanged (12–13, 3, 50, 15); 0.02 % and 0.1 %
//! gave 225 on the human's Walk, 0.3 % and 1 % more crossings on the human and the horse.
//! With only the horse's left hind leg posed, skin beyond 25 % of the extent from it moves by
//! 0.06 % of the extent (0.52 % under the plain projection; `tests/volume.rs`). Also measured and not kept:
//! weights from the anatomy under the skin (muscles and stuffing 1, bones 0.25), away from
//! compressed edges, by convexity, by the open space in front of the skin at rest, and a
//! constant normal offset (`w_i = 1/|g_i|`): none gave fewer crossings on every clip.
//! The projection runs after the springs, so the pull-harder-than-push rule
//! (`compress_ratio`) shapes the skin first and the projection then inflates that shape; the
//! springs do not undo it within the frame.
//!
//! The locality factor is squared: skin a little off its anchor (the springs' reach spreads a
//! bend a few percent of `locality` along the body) takes almost nothing. With the fit's
//! `lbs_blend` the linear factor moved one vertex of the horse's chest by 0.145 % of the extent
//! when only a hind leg was posed (over the 0.1 % `tests/volume.rs` allows); squared, the far
//! skin stays below it, and the dev clips' crossings change by at most 4 (wolf Gallop 90 → 94).
//!
//! The clearance factor `c_i` (`h` = `skin_params.volume_clearance`): `d_i` is the distance
//! from `x_i` to the nearest of the vertex's candidate triangles of other skin
//! (`skin::clearance`, found at the rest pose), measured once per frame on the relaxed
//! positions (`volume_clearance`, before the first projection; the projections move the skin
//! by a fraction of `h`). Skin that
//! touches other skin (`d < h/2`) takes none of the correction, skin with `1.5 h` of room all
//! of it. Without it the projection pushed sheets that already touch in a fold through each
//! other: on the wolf's Gallop the springs left 101 crossings and the plain projection 131;
//! with the fit's 2 % of the extent (and its `lbs_blend`) 96 against LBS's 87, the human's
//! Walk 218 against 220 (`README.md` has the eight clips). It is a weight, not a push: skin
//! that has already passed through other skin is not moved back (a vertex–triangle push was
//! measured and made the coarse dev skins worse, `examples/contact_probe.rs`).
//!
//! Sums are in a fixed order on both backends: per block of `WORKGROUP_SIZE` vertices a tree
//! (the workgroup's shared-memory reduction), then the blocks in order by one thread; no float
//! atomics, so the GPU result is the same run to run.

use rayon::prelude::*;

use super::normals::area_vector;
use crate::layout::VolumeParams;
use crate::layout::WORKGROUP_SIZE;
use crate::math::vec3::{add, dot, scale, sub, xyz};

/// Most projections a rig may ask for (each is three GPU passes).
pub const MAX_PROJECTIONS: u32 = 16;

/// A vertex's locality factor: `min(1, |x − A| / locality)²`, 1 without locality.
#[inline]
pub fn correction_weight(locality: f32, x: [f32; 4], anchor: [f32; 4]) -> f32 {
    if locality > 0.0 {
        let d = sub(xyz(x), xyz(anchor));
        let r = (dot(d, d).sqrt() / locality).min(1.0);
        r * r
    } else {
        1.0
    }
}

/// A vertex's clearance factor: `clamp((d − h/2) / h, 0, 1)`, `d` the distance from `x_i` to
/// the nearest of its candidate triangles (`skin::clearance`), `h` = `clearance`; 1 without
/// candidates or with `clearance` 0. The minimum is exact in any order.
#[inline]
pub fn clearance_weight(
    clearance: f32,
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    clearance_offsets: &[u32],
    clearance_triangles: &[u32],
    i: usize,
) -> f32 {
    if clearance <= 0.0 || i + 1 >= clearance_offsets.len() {
        return 1.0;
    }
    let x = xyz(positions[i]);
    let mut nearest = f32::MAX;
    for &t in &clearance_triangles[clearance_offsets[i] as usize..clearance_offsets[i + 1] as usize]
    {
        let [a, b, c] = triangles[t as usize].map(|k| xyz(positions[k as usize]));
        nearest = nearest.min(crate::math::point_triangle_distance(x, a, b, c));
    }
    ((nearest - 0.5 * clearance) / clearance).clamp(0.0, 1.0)
}

/// `volume_clearance`: every vertex's [`clearance_weight`] into `clearance`, once per frame on
/// the relaxed positions (the projections move the skin too little to change it).
pub fn volume_clearance(
    params: &VolumeParams,
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    clearance_offsets: &[u32],
    clearance_triangles: &[u32],
    clearance: &mut [f32],
) {
    clearance
        .par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, c)| {
            *c = clearance_weight(
                params.clearance,
                positions,
                triangles,
                clearance_offsets,
                clearance_triangles,
                i,
            );
        });
}

/// `volume_gradient`: every vertex's gradient with its weight in `w` and, per block of
/// `WORKGROUP_SIZE` vertices, the partial sums `[Σ (x_i − x_0) · g_i, Σ w_i |g_i|²]` reduced
/// as a tree.
#[expect(
    clippy::too_many_arguments,
    reason = "the binding order of volume_gradient.wgsl"
)]
pub fn volume_gradient(
    params: &VolumeParams,
    positions: &[[f32; 4]],
    anchors: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    vertex_triangles: &[u32],
    clearance: &[f32],
    gradient: &mut [[f32; 4]],
    partials: &mut Vec<[f32; 2]>,
) {
    let origin = positions.first().map_or([0.0; 3], |p| xyz(*p));
    gradient
        .par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(i, g)| {
            // The volume gradient: a sixth of the vertex's area vector.
            let n = area_vector(positions, triangles, offsets, vertex_triangles, i);
            let v = scale(n, 1.0 / 6.0);
            let mut w = correction_weight(params.locality, positions[i], anchors[i]);
            if params.clearance > 0.0 {
                w *= clearance[i];
            }
            *g = [v[0], v[1], v[2], w];
        });
    let wg = WORKGROUP_SIZE as usize;
    *partials = (0..positions.len().div_ceil(wg))
        .into_par_iter()
        .map(|block| {
            let mut s = [[0.0f32; 2]; WORKGROUP_SIZE as usize];
            for (lid, slot) in s.iter_mut().enumerate() {
                let i = block * wg + lid;
                if i < positions.len() {
                    let g = xyz(gradient[i]);
                    let w = gradient[i][3];
                    *slot = [dot(sub(xyz(positions[i]), origin), g), w * dot(g, g)];
                }
            }
            let mut stride = wg / 2;
            while stride > 0 {
                for lid in 0..stride {
                    s[lid] = [
                        s[lid][0] + s[lid + stride][0],
                        s[lid][1] + s[lid + stride][1],
                    ];
                }
                stride /= 2;
            }
            s[0]
        })
        .collect();
}

/// `volume_lambda`: the block sums added in order, then the step `λ` (0 where the skin has no
/// area). Returns `[λ, V, Σ |g|², 0]` (what the shader writes).
pub fn volume_lambda(params: &VolumeParams, partials: &[[f32; 2]]) -> [f32; 4] {
    let mut sum = [0.0f32; 2];
    for p in partials {
        sum = [sum[0] + p[0], sum[1] + p[1]];
    }
    let volume = sum[0] / 3.0;
    let lambda = if sum[1] > 0.0 {
        params.stiffness * (params.rest_volume - volume) / sum[1]
    } else {
        0.0
    };
    [lambda, volume, sum[1], 0.0]
}

/// `volume_apply`: `x_i += (λ w_i) g_i` (the position's `w` kept).
pub fn volume_apply(gradient: &[[f32; 4]], lambda: [f32; 4], positions: &mut [[f32; 4]]) {
    positions
        .par_iter_mut()
        .zip(gradient.par_iter())
        .with_min_len(4096)
        .for_each(|(x, g)| {
            let p = add(xyz(*x), scale(xyz(*g), lambda[0] * g[3]));
            *x = [p[0], p[1], p[2], x[3]];
        });
}

/// The enclosed volume as the passes compute it (`volume_gradient` then `volume_lambda`'s
/// sum), for the rest volume the projection aims at.
pub fn enclosed_volume(
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    vertex_triangles: &[u32],
) -> f32 {
    let mut gradient = vec![[0.0f32; 4]; positions.len()];
    let mut partials = Vec::new();
    volume_gradient(
        &VolumeParams::default(),
        positions,
        positions,
        triangles,
        offsets,
        vertex_triangles,
        &[],
        &mut gradient,
        &mut partials,
    );
    volume_lambda(&VolumeParams::default(), &partials)[1]
}

/// `projections` volume projections of `x` in place: gradient, λ, apply, in that order each
/// time. `anchors`: this frame's virtual anchors (for `params.locality`).
#[expect(
    clippy::too_many_arguments,
    reason = "the inputs of the three volume passes, in their binding order"
)]
pub fn project_volume(
    params: &VolumeParams,
    anchors: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    vertex_triangles: &[u32],
    clearance_offsets: &[u32],
    clearance_triangles: &[u32],
    projections: u32,
    x: &mut [[f32; 4]],
) {
    let mut gradient = vec![[0.0f32; 4]; x.len()];
    let mut partials = Vec::new();
    let mut clearance = Vec::new();
    if projections > 0 && params.clearance > 0.0 {
        clearance = vec![1.0f32; x.len()];
        volume_clearance(
            params,
            x,
            triangles,
            clearance_offsets,
            clearance_triangles,
            &mut clearance,
        );
    }
    for _ in 0..projections {
        volume_gradient(
            params,
            x,
            anchors,
            triangles,
            offsets,
            vertex_triangles,
            &clearance,
            &mut gradient,
            &mut partials,
        );
        let lambda = volume_lambda(params, &partials);
        volume_apply(&gradient, lambda, x);
    }
}

/// The model's own volume projections of `x` in place (`params.volume_projections` of them,
/// none when it has the term off): [`project_volume`] with the model's arrays.
pub fn project_model_volume(model: &crate::model::Model, anchors: &[[f32; 4]], x: &mut [[f32; 4]]) {
    let skin = &model.skin;
    project_volume(
        &model.volume_params,
        anchors,
        &skin.triangles,
        &skin.triangle_offsets,
        &skin.vertex_triangles,
        &model.clearance_offsets,
        &model.clearance_triangles,
        model.params.volume_projections,
        x,
    );
}
