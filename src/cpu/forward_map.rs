//! CPU twin of `shaders/forward_map.wgsl`: each skin vertex's virtual anchor in world space
//! (SPEC §5.3). Rigid anchors are one affine map of the component's parameters; muscle anchors
//! are the tri-affine map of their section with this frame's corners.

use rayon::prelude::*;

use crate::layout::{Affine34, SliceFrame, VertexAnchor};

use super::slice_frames::{add, scale, xyz};

/// Bilinear blend of a slice's four corners at (s, t), in the shader's order of operations.
#[inline]
fn bilinear(c: &[[f32; 4]; 4], s: f32, t: f32) -> [f32; 3] {
    let (sm, sp) = ((1.0 - s) * 0.5, (1.0 + s) * 0.5);
    let (tm, tp) = ((1.0 - t) * 0.5, (1.0 + t) * 0.5);
    add(
        add(scale(xyz(c[0]), sm * tm), scale(xyz(c[1]), sp * tm)),
        add(scale(xyz(c[2]), sm * tp), scale(xyz(c[3]), sp * tp)),
    )
}

/// World position of one virtual anchor.
#[inline]
pub fn forward_map_vertex(components: &[Affine34], frames: &[SliceFrame], anchor: &VertexAnchor) -> [f32; 4] {
    let q = anchor.q;
    let p = if anchor.is_muscle() {
        let k = anchor.index() as usize;
        let b0 = bilinear(&frames[k].corners, q[0], q[1]);
        let b1 = bilinear(&frames[k + 1].corners, q[0], q[1]);
        add(scale(b0, 1.0 - q[2]), scale(b1, q[2]))
    } else {
        components[anchor.index() as usize].point(q)
    };
    [p[0], p[1], p[2], 1.0]
}

/// All vertices; parallel, and each output depends only on its own inputs.
pub fn forward_map(components: &[Affine34], frames: &[SliceFrame], anchors: &[VertexAnchor], out: &mut [[f32; 4]]) {
    out.par_iter_mut()
        .zip(anchors.par_iter())
        .with_min_len(4096)
        .for_each(|(o, a)| *o = forward_map_vertex(components, frames, a));
}
