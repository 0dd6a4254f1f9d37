// Total force and moment on each wall, summed in a fixed order (no float atomics): first, per
// chunk, each block (one wall, up to REDUCE_CHUNK consecutive particles) to one partial sum (a
// strided run of particles per thread, then a tree in workgroup memory), then the partials of each
// wall by one workgroup. The same inputs give the same bits on every run. Wall candidates lead
// each particle's slots, so a block reads only those; slots not touching hold zeros.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> blocks: array<ReduceBlock>;
@group(0) @binding(2) var<storage, read> offsets: array<u32>;
@group(0) @binding(3) var<storage, read> slots: array<vec4<u32>>;
@group(0) @binding(4) var<storage, read_write> partial_force: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> partial_moment: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> walls: array<Wall>;
@group(0) @binding(7) var<storage, read> chunk: Chunk;

var<workgroup> sum_f: array<vec3<f32>, WG>;
var<workgroup> sum_m: array<vec3<f32>, WG>;

fn tree(lid: u32) {
    for (var half = WG / 2u; half > 0u; half /= 2u) {
        workgroupBarrier();
        if lid < half {
            sum_f[lid] += sum_f[lid + half];
            sum_m[lid] += sum_m[lid + half];
        }
    }
    workgroupBarrier();
}

@compute @workgroup_size(WG)
fn sum_blocks(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let b = blocks[chunk.block_base + linear_group(wid, nwg)];
    var f = vec3<f32>(0.0);
    var m = vec3<f32>(0.0);
    for (var i = b.start + lid.x; i < b.end; i += WG) {
        let local = i - chunk.first;
        let end = offsets[chunk.csr + local + 1u];
        for (var k = offsets[chunk.csr + local]; k < end && slot_is_wall(slots[k]); k += WALL_SLOTS) {
            if slot_index(slots[k]) == b.wall {
                f += bitcast<vec3<f32>>(slots[k + 1u].xyz);
                m += bitcast<vec3<f32>>(slots[k + 2u].xyz);
            }
        }
    }
    sum_f[lid.x] = f;
    sum_m[lid.x] = m;
    tree(lid.x);
    if lid.x == 0u && control.paused == 0u {
        partial_force[b.out] = vec4<f32>(sum_f[0], 0.0);
        partial_moment[b.out] = vec4<f32>(sum_m[0], 0.0);
    }
}

@compute @workgroup_size(WG)
fn sum_walls(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let w = linear_group(wid, nwg);
    let first = walls[w].partial_base;
    let end = first + walls[w].partial_count;
    var f = vec3<f32>(0.0);
    var m = vec3<f32>(0.0);
    for (var k = first + lid.x; k < end; k += WG) {
        f += partial_force[k].xyz;
        m += partial_moment[k].xyz;
    }
    sum_f[lid.x] = f;
    sum_m[lid.x] = m;
    tree(lid.x);
    if lid.x == 0u && control.paused == 0u {
        walls[w].force = vec4<f32>(sum_f[0], 0.0);
        walls[w].moment = vec4<f32>(sum_m[0], 0.0);
    }
}
