// Total force and moment on each wall, summed in a fixed order (no float atomics): first each
// block of REDUCE_CHUNK slots to one partial sum (a strided run per thread, then a tree in
// workgroup memory), then the partials of each wall by one workgroup. The same inputs give the
// same bits on every run. Non-touching slots hold zeros, so they add nothing.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> blocks: array<ReduceBlock>;
@group(0) @binding(2) var<storage, read> wall_force: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> wall_moment: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> partial_force: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> partial_moment: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> walls: array<Wall>;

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
    let b = blocks[linear_group(wid, nwg)];
    var f = vec3<f32>(0.0);
    var m = vec3<f32>(0.0);
    for (var k = b.start + lid.x; k < b.end; k += WG) {
        f += wall_force[k].xyz;
        m += wall_moment[k].xyz;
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
