//! CPU twin of `shaders/normals.wgsl`: area-weighted vertex normals (SPEC §5.5), gathered per
//! vertex over its triangles in ascending triangle order. The unnormalized cross product of a
//! triangle's edges is twice its area times its normal, so summing them weights by area.

use rayon::prelude::*;

use crate::math::vec3::{add, cross, dot, scale, sub, xyz};

/// Vertex `i`'s area vector: `Σ (b − a) × (c − a)` over its triangles in ascending order
/// (twice the area around it, along its normal). `normals` normalizes it; the volume term
/// (`cpu::volume`) takes a sixth of it as the volume's gradient.
#[inline]
pub fn area_vector(
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    vertex_triangles: &[u32],
    i: usize,
) -> [f32; 3] {
    let mut n = [0.0f32; 3];
    for &t in &vertex_triangles[offsets[i] as usize..offsets[i + 1] as usize] {
        let tri = triangles[t as usize];
        let a = xyz(positions[tri[0] as usize]);
        let b = xyz(positions[tri[1] as usize]);
        let c = xyz(positions[tri[2] as usize]);
        n = add(n, cross(sub(b, a), sub(c, a)));
    }
    n
}

/// Normal of vertex `i`; `[0, 0, 0, 0]` where the surrounding area is zero.
#[inline]
pub fn normal_vertex(
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    vertex_triangles: &[u32],
    i: usize,
) -> [f32; 4] {
    let n = area_vector(positions, triangles, offsets, vertex_triangles, i);
    let l2 = dot(n, n);
    if l2 > 0.0 {
        let r = scale(n, 1.0 / l2.sqrt());
        [r[0], r[1], r[2], 0.0]
    } else {
        [0.0; 4]
    }
}

/// Twin of `normals.wgsl`: every vertex's [`normal_vertex`] into `out`, in parallel (each
/// depends only on the inputs, so the result does not depend on the thread count).
pub fn normals(
    positions: &[[f32; 4]],
    triangles: &[[u32; 3]],
    offsets: &[u32],
    vertex_triangles: &[u32],
    out: &mut [[f32; 4]],
) {
    out.par_iter_mut()
        .enumerate()
        .with_min_len(4096)
        .for_each(|(i, o)| *o = normal_vertex(positions, triangles, offsets, vertex_triangles, i));
}
