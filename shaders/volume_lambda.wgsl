// volume_lambda.wgsl: one thread adds the workgroups' partial sums in order and writes the
// projection step λ = k (V0 − V) / Σ |g|², with V = Σ (x − x_0) · g / 3, as [λ, V, Σ |g|², 0].
// Twin of `cpu::volume::volume_lambda`.

@group(0) @binding(0) var<uniform> params: VolumeParams;
@group(0) @binding(1) var<storage, read> partials: array<vec2<f32>>;
@group(0) @binding(2) var<storage, read_write> lambda: vec4<f32>;

@compute @workgroup_size(1)
fn main() {
    var sum = vec2<f32>(0.0);
    for (var k = 0u; k < params.partial_count; k++) {
        sum = sum + partials[k];
    }
    let volume = sum.x / 3.0;
    var step = 0.0;
    if sum.y > 0.0 {
        step = params.stiffness * (params.rest_volume - volume) / sum.y;
    }
    lambda = vec4<f32>(step, volume, sum.y, 0.0);
}
