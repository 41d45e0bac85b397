// relax.wgsl: one Jacobi iteration of the skin's springs (SPEC §5.4). Twin of
// src/cpu/relax/mod.rs (`relax_vertex`, `relax_block`), statement for statement; the 1-ring is
// summed in CSR order, which is the order the CPU sums it.
//
// The springs are laid out slot-major in blocks of SPRING_LANES vertices
// (`cpu::relax::SpringBlocks`): slot s of vertex i is at
// springs[blocks[i / SPRING_LANES].x + s * SPRING_LANES + i % SPRING_LANES], so the
// invocations of a block read consecutive springs and run the same number of slots. A vertex
// with fewer springs than its block's most is padded with springs to itself of zero length and
// stiffness, which add exactly nothing.
//
//   x_i' = ( k_a A_i + Σ_j w_ij (x_j + r_ij d_ij) ) / ( k_a + Σ_j w_ij )
//
// Every invocation reads `x` and writes only `x_out[i]`, so the engine ping-pongs two buffers,
// one dispatch per iteration — one per chunk when the springs take more than one storage
// binding (`gpu::engine::chunks`): the dispatch then covers vertices
// chunk.first_vertex..chunk.vertex_end, and its `springs` buffer starts at spring
// chunk.spring_base of the whole layout. One chunk: 0..vertex_count, base 0.

// cpu::relax::LANES: vertices per spring block.
const SPRING_LANES: u32 = 8u;

@group(0) @binding(0) var<uniform> params: RelaxParams;
@group(0) @binding(1) var<storage, read> anchors: array<vec4<f32>>;
// Per block of SPRING_LANES vertices: its first spring and its number of slots.
@group(0) @binding(2) var<storage, read> spring_blocks: array<vec2<u32>>;
@group(0) @binding(3) var<storage, read> springs: array<Spring>;
@group(0) @binding(4) var<storage, read> x: array<vec4<f32>>;
@group(0) @binding(5) var<uniform> chunk: RelaxChunk;
@group(0) @binding(6) var<storage, read_write> x_out: array<vec4<f32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = chunk.first_vertex + linear_index(wid, nwg, lid);
    if i >= chunk.vertex_end {
        return;
    }
    let xi = x[i].xyz;
    let ai = anchors[i].xyz;
    // A.w scales the anchor stiffness per vertex (1 except near seams, see seams.rs).
    let ka = params.anchor_stiffness * anchors[i].w;
    var num = ai * ka;
    var den = ka;
    let block = spring_blocks[i / SPRING_LANES];
    let first = block.x - chunk.spring_base;
    let lane = i % SPRING_LANES;
    for (var s = 0u; s < block.y; s++) {
        let spring = springs[first + s * SPRING_LANES + lane];
        let j = spring.neighbour;
        let xj = x[j].xyz;
        let diff = xi - xj;
        let d2 = dot(diff, diff);
        let dist = sqrt(d2);
        // The spring pushes along x_i - x_j; when the two coincide, along their anchors.
        var dir = vec3<f32>(0.0);
        if d2 > COINCIDENT_EPS2 {
            dir = diff * (1.0 / dist);
        } else {
            let da = ai - anchors[j].xyz;
            let da2 = dot(da, da);
            if da2 > COINCIDENT_EPS2 {
                dir = da * (1.0 / sqrt(da2));
            }
        }
        // A compressed spring is weaker by compress_ratio; the switch is blended over
        // |dist - r| <= SWITCH_BAND r so that rounding cannot flip it (see cpu/relax).
        let w = spring_weight(params.compress_ratio, dist, spring.rest_length, spring.stiffness);
        num = num + (xj + dir * spring.rest_length) * w;
        den = den + w;
    }
    x_out[i] = vec4<f32>(num * (1.0 / den), 1.0);
}
