// contact_scatter.wgsl: per triangle a slot of its key (atomicSub: the slots of one key in any
// order, the table back at zero afterwards), and there its corners, index and plane. Twin of
// `cpu::contact::contact_scatter`.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read> positions: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> triangles: array<u32>;
@group(0) @binding(3) var<storage, read> keys: array<u32>;
@group(0) @binding(4) var<storage, read> starts: array<u32>;
@group(0) @binding(5) var<storage, read_write> table: array<atomic<u32>>;
@group(0) @binding(6) var<storage, read_write> cell_corners: array<vec4<u32>>;
@group(0) @binding(7) var<storage, read_write> cell_planes: array<vec4<f32>>;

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
    let key = keys[t];
    let slot = starts[key] + atomicSub(&table[key], 1u) - 1u;
    let ia = triangles[3u * t];
    let ib = triangles[3u * t + 1u];
    let ic = triangles[3u * t + 2u];
    cell_corners[slot] = vec4<u32>(ia, ib, ic, t);
    cell_planes[slot] = triangle_plane(positions[ia].xyz, positions[ib].xyz, positions[ic].xyz);
}
