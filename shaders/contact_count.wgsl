// contact_count.wgsl: per triangle its key in the hash (cell of its centroid, class of its
// normal) and the count of its key (integer atomics). Twin of `cpu::contact::contact_count`.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> triangles: array<u32>;
@group(0) @binding(3) var<storage, read> bounds: array<u32>;
@group(0) @binding(4) var<storage, read_write> table: array<atomic<u32>>;
@group(0) @binding(5) var<storage, read_write> keys: array<u32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let t = linear_index(wid, nwg, lid);
    if t >= params.triangle_count {
        return;
    }
    let h = contact_cell_size(params, bitcast<f32>(bounds[0]));
    let a = positions[triangles[3u * t]].xyz;
    let b = positions[triangles[3u * t + 1u]].xyz;
    let c = positions[triangles[3u * t + 2u]].xyz;
    let key = triangle_key(a, b, c, h, params.buckets);
    keys[t] = key;
    atomicAdd(&table[key], 1u);
}
