//! CPU twin of `shaders/contact.wgsl`: skin that does not pass through other skin.
//!
//! Relaxation and the volume term move each vertex with no regard for the skin around it,
//! so where two parts of the body meet (a galloping wolf's fore and hind legs, the thigh and
//! the tail root, the ear base against the neck) one sheet can pass through the other. After
//! the volume projections, `contact_steps` steps push each vertex out of the skin it is
//! entering (Jacobi: every vertex reads the positions of the step before):
//!
//! ```text
//! for each candidate pair (v, t) with its rest gap g  (skin::contact, found at rest)
//!     n = unit normal of t,  d = n · (x_v − a_t)        (signed distance to t's plane)
//!     a pair acts when  n_v · n ≤ 0                     (the two sheets face each other)
//!                 and   −depth ≤ d < g                  (closer than allowed, not deep behind)
//!                 and   x_v − d n lies inside t         (v is over the triangle, not beside it)
//! p   = max over acting pairs of (g − d)                (the deepest; the first of equals)
//! x_v += stiffness · min(p, max_push_v) · n             (along that pair's normal)
//! ```
//!
//! `n_v` is the vertex's normal on the same positions (the `normals` pass). The push is
//! written to a buffer and added by `volume_apply` with λ = 1 (its twin adds `1 · g`), and the
//! volume projections run again after the last step, so the skin ends at its rest volume.
//! Only the deepest pair counts, so the result does not depend on the order of the list;
//! the lists are in ascending triangle order on both twins all the same. Measured on the
//! eight dev clips (`examples/compare_all.rs`) — see `fit::CONTACT_THICKNESS_FRACTION`.

use rayon::prelude::*;

use super::vec3::{cross, dot, scale, sub, xyz};
use crate::layout::ContactParams;

/// Most contact steps a rig may ask for (each is three GPU passes).
pub const MAX_STEPS: u32 = 16;

/// One vertex's push: `stiffness · min(p, max_push) · n` of its deepest acting pair, or zero.
#[expect(
    clippy::too_many_arguments,
    reason = "the binding order of contact.wgsl"
)]
#[inline]
pub fn contact_vertex(
    params: &ContactParams,
    positions: &[[f32; 4]],
    normals: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    entries: &[[u32; 2]],
    max_push: &[f32],
    i: usize,
) -> [f32; 4] {
    let x = xyz(positions[i]);
    let nv = xyz(normals[i]);
    let mut deepest = 0.0f32;
    let mut along = [0.0f32; 3];
    for e in &entries[offsets[i] as usize..offsets[i + 1] as usize] {
        let gap = f32::from_bits(e[1]);
        let [a, b, c] = triangles[e[0] as usize].map(|k| xyz(positions[k as usize]));
        let m = cross(sub(b, a), sub(c, a));
        let len = dot(m, m).sqrt();
        // The shader's `!(len > 0.0)`: degenerate and non-finite triangles are skipped.
        if len.is_nan() || len <= 0.0 {
            continue;
        }
        let n = scale(m, 1.0 / len);
        if dot(nv, n) > 0.0 {
            continue;
        }
        let d = dot(n, sub(x, a));
        if d >= gap || d < -params.depth {
            continue;
        }
        let q = sub(x, scale(n, d));
        let inside = dot(cross(sub(b, a), sub(q, a)), n) >= 0.0
            && dot(cross(sub(c, b), sub(q, b)), n) >= 0.0
            && dot(cross(sub(a, c), sub(q, c)), n) >= 0.0;
        if !inside {
            continue;
        }
        let p = gap - d;
        if p > deepest {
            deepest = p;
            along = n;
        }
    }
    let s = params.stiffness * deepest.min(max_push[i]);
    let push = scale(along, s);
    [push[0], push[1], push[2], 1.0]
}

/// `contact`: every vertex's push into `push` (`w` = 1, the weight `volume_apply` reads).
#[expect(
    clippy::too_many_arguments,
    reason = "the binding order of contact.wgsl"
)]
pub fn contact(
    params: &ContactParams,
    positions: &[[f32; 4]],
    normals: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    entries: &[[u32; 2]],
    max_push: &[f32],
    push: &mut [[f32; 4]],
) {
    push.par_iter_mut()
        .enumerate()
        .with_min_len(1024)
        .for_each(|(i, p)| {
            *p = contact_vertex(
                params, positions, normals, triangles, offsets, entries, max_push, i,
            );
        });
}

/// The λ that makes `volume_apply` add a contact push as it is (`x += (1 · 1) · push`).
pub const UNIT_STEP: [f32; 4] = [1.0, 0.0, 0.0, 0.0];

/// The model's contact steps (`Model::contact_steps`) of `x` in place: normals, contact,
/// volume_apply, in that order each time (the model's frame then projects the volume again).
pub fn resolve_contact(model: &crate::model::Model, x: &mut [[f32; 4]]) {
    let skin = &model.skin;
    let mut normals = vec![[0.0f32; 4]; x.len()];
    let mut push = vec![[0.0f32; 4]; x.len()];
    for _ in 0..model.contact_steps() {
        super::normals(
            x,
            &skin.triangles,
            &skin.triangle_offsets,
            &skin.vertex_triangles,
            &mut normals,
        );
        contact(
            &model.contact_params,
            x,
            &normals,
            &skin.triangles,
            &model.contact_offsets,
            &model.contact_entries,
            &model.contact_max_push,
            &mut push,
        );
        super::volume::volume_apply(&push, UNIT_STEP, x);
    }
}
