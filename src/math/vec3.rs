//! The vector arithmetic of the CPU twins (and of `point_triangle_distance`): `[f32; 3]` operations written as the shaders write
//! them (`a + b`, `dot` summed x, y, z in that order, no fused multiply-add), so that a twin's
//! statement rounds as its WGSL line does, whatever the target's SIMD (glam's `Vec3A` may
//! reduce a dot product in another order). Shared by every twin, owned by none.

pub(crate) type V3 = [f32; 3];

#[inline]
pub(crate) fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn scale(a: V3, s: f32) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}
#[inline]
pub(crate) fn dot(a: V3, b: V3) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
/// The point of a GPU `vec4` (its w dropped).
#[inline]
pub(crate) fn xyz(a: [f32; 4]) -> V3 {
    [a[0], a[1], a[2]]
}

/// The point of a GPU `vec4` as a glam vector, for the statistics and outputs (not the twins).
#[inline]
pub(crate) fn point(a: &[f32; 4]) -> glam::Vec3 {
    glam::Vec3::new(a[0], a[1], a[2])
}
