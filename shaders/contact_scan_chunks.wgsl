// contact_scan_chunks.wgsl: one invocation: the chunk sums become their exclusive prefix and
// starts[K] the total; this step's cell side into bounds[1], the radius cleared for the next
// step. Twin of `cpu::contact::contact_scan_chunks`.

@group(0) @binding(0) var<uniform> params: ContactParams;
@group(0) @binding(1) var<storage, read_write> bounds: array<u32>;
@group(0) @binding(2) var<storage, read_write> chunk_sums: array<u32>;
@group(0) @binding(3) var<storage, read_write> starts: array<u32>;

@compute @workgroup_size(1)
fn main() {
    var run = 0u;
    for (var j = 0u; j < params.chunk_count; j++) {
        let s = chunk_sums[j];
        chunk_sums[j] = run;
        run += s;
    }
    starts[params.buckets * NORMAL_CLASSES] = run;
    bounds[1] = bitcast<u32>(contact_cell_size(params, bitcast<f32>(bounds[0])));
    bounds[0] = 0u;
}
