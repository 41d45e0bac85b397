//! CPU twin of `shaders/slice_frames.wgsl`: one invocation per muscle slice (SPEC §3).
//!
//! Each slice recomputes its muscle's axis from the four attachment points (cheap, and it keeps
//! slices independent, as GPU invocations are), then its frame, center, radii and corners.

use crate::layout::{Affine34, MuscleGpu, SliceFrame, SliceGpu};

/// `across`: below this length, relative to the muscle's axis, the projected direction is
/// degenerate and the fallback segment's axes are used (WGSL twin: the same name in
/// slice_frames.wgsl; `tests/gpu_layout.rs` compares the two).
pub const ACROSS_EPS: f32 = 1e-6;
/// `across`: below this length the fallback's unit X axis lies along the muscle's axis and its
/// Y axis is used instead.
pub const ACROSS_FALLBACK_EPS: f32 = 1e-3;

use crate::math::vec3::{add, cross, dot, scale, sub, xyz, V3};

/// `v` with its component along unit `z` removed.
#[inline]
fn project_off(v: V3, z: V3) -> V3 {
    sub(v, scale(z, dot(v, z)))
}

/// A direction across the axis: `v` projected off `z` and normalized or, when that is
/// degenerate (shorter than 1e-6 of the axis length), the fallback segment's X axis projected
/// off `z`, or its Y axis when X is (nearly) along `z`.
fn across(v: V3, z: V3, axis_length: f32, fallback: &Affine34) -> V3 {
    let p = project_off(v, z);
    let l = dot(p, p).sqrt();
    if l > ACROSS_EPS * axis_length {
        return scale(p, 1.0 / l);
    }
    let p = project_off(fallback.axis(0), z);
    let l = dot(p, p).sqrt();
    if l > ACROSS_FALLBACK_EPS {
        return scale(p, 1.0 / l);
    }
    let p = project_off(fallback.axis(1), z);
    scale(p, 1.0 / dot(p, p).sqrt())
}

/// Computes slice `i` (global index). Same statements, in the same order, as the shader.
pub fn slice_frame(
    segments: &[Affine34],
    muscles: &[MuscleGpu],
    slices: &[SliceGpu],
    i: usize,
) -> SliceFrame {
    let slice = &slices[i];
    let m = &muscles[slice.muscle as usize];
    let o1 = segments[m.segments[0] as usize].point(xyz(m.origin1));
    let o2 = segments[m.segments[1] as usize].point(xyz(m.origin2));
    let i1 = segments[m.segments[2] as usize].point(xyz(m.insertion1));
    let i2 = segments[m.segments[3] as usize].point(xyz(m.insertion2));
    let fallback = &segments[m.fallback_segment as usize];

    let o = scale(add(o1, o2), 0.5);
    let ins = scale(add(i1, i2), 0.5);
    let axis = sub(ins, o);
    let length = dot(axis, axis).sqrt();
    let z = scale(axis, 1.0 / length);

    let x0 = across(sub(o2, o1), z, length, fallback);
    let mut x1 = across(sub(i2, i1), z, length, fallback);
    if dot(x1, x0) < 0.0 {
        x1 = scale(x1, -1.0);
    }

    let u = slice.offset_u[3];
    let blend = project_off(add(scale(x0, 1.0 - u), scale(x1, u)), z);
    let x_plain = scale(blend, 1.0 / dot(blend, blend).sqrt());
    let twist = slice.rest_twist_end[2];
    let (sin_tw, cos_tw) = twist.sin_cos();
    let x = add(scale(x_plain, cos_tw), scale(cross(z, x_plain), sin_tw));
    let y = cross(z, x);

    let off = xyz(slice.offset_u);
    let center = add(
        add(o, scale(axis, u)),
        add(add(scale(x, off[0]), scale(y, off[1])), scale(z, off[2])),
    );

    // Volume preservation: interior slices scale by (L0/L)^(γ/2); end slices keep rest radii.
    let sigma = if slice.rest_twist_end[3] > 0.5 {
        1.0
    } else {
        (m.rest_length / length).powf(0.5 * m.volume_exponent)
    };
    let a = sigma * slice.rest_twist_end[0];
    let b = sigma * slice.rest_twist_end[1];

    let ax = scale(x, a);
    let by = scale(y, b);
    let corner = |s: f32, t: f32| {
        let p = add(center, add(scale(ax, s), scale(by, t)));
        [p[0], p[1], p[2], 1.0]
    };
    SliceFrame {
        center: [center[0], center[1], center[2], a],
        x_axis: [x[0], x[1], x[2], b],
        y_axis: [y[0], y[1], y[2], length],
        corners: [
            corner(-1.0, -1.0),
            corner(1.0, -1.0),
            corner(-1.0, 1.0),
            corner(1.0, 1.0),
        ],
    }
}

/// All slices of all muscles.
pub fn slice_frames(
    segments: &[Affine34],
    muscles: &[MuscleGpu],
    slices: &[SliceGpu],
    out: &mut [SliceFrame],
) {
    for (i, o) in out.iter_mut().enumerate().take(slices.len()) {
        *o = slice_frame(segments, muscles, slices, i);
    }
}
