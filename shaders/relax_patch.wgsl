// relax_patch.wgsl: several Jacobi iterations of the skin's springs in one dispatch, each
// workgroup iterating one patch in workgroup memory (temporal blocking). Twin of
// src/cpu/relax/patches.rs (`relax_patched`, `relax_local`); the update of each vertex is the
// statements of relax.wgsl on the same neighbour values in the same (CSR) order.
//
// Each workgroup of PATCH_THREADS invocations iterates one patch. Patch p's row of `patches`
// (patch_params.stride u32s): its first local vertex, then for d = 0..=patch_params.rings the
// number of its local vertices of ring <= d (d = 0: the core).
// Iteration t of params.iterations updates the local vertices of ring <= iterations - t, which
// read only rings one further out, all still exact; after the last, the core is written to
// x_out. Halo vertices belong to other patches' cores and are written by those.

// cpu::relax::patches::PATCH_THREADS and PER_THREAD: invocations of one workgroup, and local
// vertices each updates; a patch has at most their product of local vertices.
const PATCH_THREADS: u32 = 256u;
const PER_THREAD: u32 = 16u;
// Local vertices one patch may hold on this device (cpu::relax::patches::capacity_for: its
// workgroup memory / 12 bytes, at most PATCH_THREADS x PER_THREAD); set at pipeline creation.
override PATCH_CAPACITY: u32 = 1024u;

@group(0) @binding(0) var<uniform> params: RelaxParams;
@group(0) @binding(1) var<storage, read> anchors: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> patches: array<u32>;
@group(0) @binding(3) var<storage, read> local_vertex: array<u32>;
@group(0) @binding(4) var<storage, read> local_offsets: array<u32>;
@group(0) @binding(5) var<storage, read> local_springs: array<Spring>;
@group(0) @binding(6) var<storage, read> x: array<vec4<f32>>;
@group(0) @binding(7) var<uniform> patch_params: PatchParams;
@group(0) @binding(8) var<storage, read_write> x_out: array<vec4<f32>>;
// The convergence check's step (only when patch_params.writes_step: a one-patch skin).
@group(0) @binding(9) var<storage, read_write> control: ControlGpu;

// The patch's positions, x y z of local vertex l at 3 l: one copy, since each invocation holds
// its vertices' new positions in registers until every invocation has read the old ones.
var<workgroup> pos: array<f32, 3u * PATCH_CAPACITY>;

fn local_position(l: u32) -> vec3<f32> {
    return vec3<f32>(pos[3u * l], pos[3u * l + 1u], pos[3u * l + 2u]);
}

fn set_local_position(l: u32, p: vec3<f32>) {
    pos[3u * l] = p.x;
    pos[3u * l + 1u] = p.y;
    pos[3u * l + 2u] = p.z;
}

@compute @workgroup_size(PATCH_THREADS)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let p = wid.y * nwg.x + wid.x;
    // A 2D grid may hold a few workgroups past the last patch (uniform: the whole group).
    if p >= patch_params.patch_count {
        return;
    }
    let row = p * patch_params.stride;
    let first = patches[row];
    let count = patches[row + 1u + patch_params.rings];
    for (var l = lid; l < count; l += PATCH_THREADS) {
        set_local_position(l, x[local_vertex[first + l]].xyz);
    }
    workgroupBarrier();
    var next: array<vec3<f32>, PER_THREAD>;
    for (var t = 1u; t <= patch_params.iterations; t++) {
        let updated = patches[row + 1u + min(patch_params.iterations - t, patch_params.rings)];
        for (var r = 0u; r < PER_THREAD; r++) {
            let l = lid + r * PATCH_THREADS;
            if l < updated {
                next[r] = relax_local(first, l);
            }
        }
        workgroupBarrier();
        // A one-patch dispatch that ends on a check measures the last iteration's step here,
        // as residual.wgsl does from the two buffers: every vertex is in the core.
        let step_now = patch_params.writes_step != 0u && t == patch_params.iterations;
        for (var r = 0u; r < PER_THREAD; r++) {
            let l = lid + r * PATCH_THREADS;
            if l < updated {
                if step_now {
                    let d = next[r] - local_position(l);
                    atomicMax(&control.residual_bits, bitcast<u32>(sqrt(dot(d, d))));
                }
                set_local_position(l, next[r]);
            }
        }
        workgroupBarrier();
    }
    let core = patches[row + 1u];
    for (var l = lid; l < core; l += PATCH_THREADS) {
        x_out[local_vertex[first + l]] = vec4<f32>(local_position(l), 1.0);
    }
}

// relax.wgsl's update of local vertex l of the patch starting at `first`, reading the
// patch's positions.
fn relax_local(first: u32, l: u32) -> vec3<f32> {
    let i = local_vertex[first + l];
    let xi = local_position(l);
    let ai = anchors[i].xyz;
    let ka = params.anchor_stiffness * anchors[i].w;
    var num = ai * ka;
    var den = ka;
    let k = first + l;
    for (var e = local_offsets[k]; e < local_offsets[k + 1u]; e++) {
        let spring = local_springs[e];
        let m = spring.neighbour;
        let xj = local_position(m);
        let diff = xi - xj;
        let d2 = dot(diff, diff);
        let dist = sqrt(d2);
        var dir = vec3<f32>(0.0);
        if d2 > COINCIDENT_EPS2 {
            dir = diff * (1.0 / dist);
        } else {
            let da = ai - anchors[local_vertex[first + m]].xyz;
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
    return num * (1.0 / den);
}
