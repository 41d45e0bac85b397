// slice_frames.wgsl: one invocation per muscle slice (SPEC §3). Twin of
// src/cpu/slice_frames.rs, statement for statement.
//
// Each slice recomputes its muscle's axis from the four attachment points, so slices are
// independent; then its frame (X_k, Y_k, Z), center, volume-preserving radii and corners.

@group(0) @binding(0) var<storage, read> segments: array<Affine34>;
@group(0) @binding(1) var<storage, read> muscles: array<MuscleGpu>;
@group(0) @binding(2) var<storage, read> slices: array<SliceGpu>;
@group(0) @binding(3) var<storage, read_write> frames: array<SliceFrame>;

// `v` with its component along unit `z` removed.
fn project_off(v: vec3<f32>, z: vec3<f32>) -> vec3<f32> {
    return v - z * dot(v, z);
}

// A unit direction across the axis: `v` projected off `z` or, when that is degenerate, the
// fallback segment's X axis projected off `z`, or its Y axis when X lies along `z`.
// (cpu::slice_frames::ACROSS_EPS, ACROSS_FALLBACK_EPS; tests/gpu_layout.rs compares them.)
const ACROSS_EPS: f32 = 1e-6;
const ACROSS_FALLBACK_EPS: f32 = 1e-3;

fn across(v: vec3<f32>, z: vec3<f32>, axis_length: f32, fallback: Affine34) -> vec3<f32> {
    var p = project_off(v, z);
    var l = sqrt(dot(p, p));
    if l > ACROSS_EPS * axis_length {
        return p * (1.0 / l);
    }
    p = project_off(affine_axis(fallback, 0u), z);
    l = sqrt(dot(p, p));
    if l > ACROSS_FALLBACK_EPS {
        return p * (1.0 / l);
    }
    p = project_off(affine_axis(fallback, 1u), z);
    return p * (1.0 / sqrt(dot(p, p)));
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    if i >= arrayLength(&slices) {
        return;
    }
    let slice = slices[i];
    let m = muscles[slice.muscle];
    let o1 = affine_point(segments[m.segments.x], m.origin1.xyz);
    let o2 = affine_point(segments[m.segments.y], m.origin2.xyz);
    let i1 = affine_point(segments[m.segments.z], m.insertion1.xyz);
    let i2 = affine_point(segments[m.segments.w], m.insertion2.xyz);
    let fallback = segments[m.fallback_segment];

    let o = (o1 + o2) * 0.5;
    let ins = (i1 + i2) * 0.5;
    let axis = ins - o;
    let length = sqrt(dot(axis, axis));
    let z = axis * (1.0 / length);

    let x0 = across(o2 - o1, z, length, fallback);
    var x1 = across(i2 - i1, z, length, fallback);
    if dot(x1, x0) < 0.0 {
        x1 = x1 * -1.0;
    }

    let u = slice.offset_u.w;
    let blend = project_off(x0 * (1.0 - u) + x1 * u, z);
    let x_plain = blend * (1.0 / sqrt(dot(blend, blend)));
    let twist = slice.rest_twist_end.z;
    let sin_tw = sin(twist);
    let cos_tw = cos(twist);
    let x = x_plain * cos_tw + cross(z, x_plain) * sin_tw;
    let y = cross(z, x);

    let off = slice.offset_u.xyz;
    let center = (o + axis * u) + ((x * off.x + y * off.y) + z * off.z);

    // Volume preservation: interior slices scale by (L0/L)^(γ/2); end slices keep rest radii.
    var sigma = 1.0;
    if slice.rest_twist_end.w <= 0.5 {
        sigma = pow(m.rest_length / length, 0.5 * m.volume_exponent);
    }
    let a = sigma * slice.rest_twist_end.x;
    let b = sigma * slice.rest_twist_end.y;

    let ax = x * a;
    let by = y * b;
    var frame: SliceFrame;
    frame.center = vec4<f32>(center, a);
    frame.x_axis = vec4<f32>(x, b);
    frame.y_axis = vec4<f32>(y, length);
    frame.corners[0] = vec4<f32>(center + (ax * -1.0 + by * -1.0), 1.0);
    frame.corners[1] = vec4<f32>(center + (ax * 1.0 + by * -1.0), 1.0);
    frame.corners[2] = vec4<f32>(center + (ax * -1.0 + by * 1.0), 1.0);
    frame.corners[3] = vec4<f32>(center + (ax * 1.0 + by * 1.0), 1.0);
    frames[i] = frame;
}
