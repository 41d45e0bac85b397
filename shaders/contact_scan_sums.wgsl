// contact_scan_sums.wgsl: the sum of each SCAN_CHUNK entries of the hash table. Twin of
// `cpu::contact::contact_scan_sums`.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read> table: array<u32>;
@group(0) @binding(2) var<storage, read_write> chunk_sums: array<u32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let j = linear_index(wid, nwg, lid);
    if j >= params.chunk_count {
        return;
    }
    let start = j * SCAN_CHUNK;
    let end = min(start + SCAN_CHUNK, params.buckets * NORMAL_CLASSES);
    var sum = 0u;
    for (var k = start; k < end; k++) {
        sum += table[k];
    }
    chunk_sums[j] = sum;
}
