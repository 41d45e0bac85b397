// volume_apply.wgsl: x_i += (λ w_i) g_i, the volume projection's step (w_i in gradient.w; the
// position's w kept). Twin of
// `cpu::volume::volume_apply`.

@group(0) @binding(0) var<storage, read> gradient: array<vec4<f32>>;
@group(0) @binding(1) var<storage, read> lambda: vec4<f32>;
@group(0) @binding(2) var<storage, read_write> positions: array<vec4<f32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = linear_index(wid, nwg, lid);
    if i < arrayLength(&gradient) {
        let x = positions[i];
        let g = gradient[i];
        positions[i] = vec4<f32>(x.xyz + g.xyz * (lambda.x * g.w), x.w);
    }
}
