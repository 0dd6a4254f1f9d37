// Neighbour lists on the device (physics.md §5): a hashed cell grid filled by counting sort, then a
// half Verlet list in CSR form (partners ascending, as on the CPU) with the tangential history
// carried over by matching pairs, and the reverse index the gather needs.
//
// Cells are hashed into a table of power-of-two size with the scene index in the key, so batched
// scenes share one table yet never see each other, and no bounding box (which would need a
// reduction and a read-back) is required. A bucket can hold several cells; a candidate counts only
// for its own cell, so no pair is found twice.
//
// Every kernel after `plan` runs from indirect arguments that `plan` zeroes when no rebuild is
// due, so a step without a rebuild costs two tiny dispatches here.

@group(0) @binding(0) var<storage, read_write> control: Control;
@group(0) @binding(1) var<storage, read_write> rebuild_request: atomic<u32>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;
@group(0) @binding(3) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(4) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(5) var<storage, read> particles: array<Particle>;
@group(0) @binding(6) var<storage, read> pos_grid: array<vec4<i32>>;
@group(0) @binding(7) var<storage, read> pos_off: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> built: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> cell_key: array<u32>;
@group(0) @binding(10) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(11) var<storage, read_write> bucket_start: array<atomic<u32>>;
@group(0) @binding(12) var<storage, read_write> bucket_fill: array<atomic<u32>>;
@group(0) @binding(13) var<storage, read_write> offsets: array<u32>;
@group(0) @binding(14) var<storage, read_write> pair_i: array<u32>;
@group(0) @binding(15) var<storage, read_write> pair_j: array<u32>;
@group(0) @binding(16) var<storage, read_write> xi: array<vec4<f32>>;
@group(0) @binding(17) var<storage, read_write> new_offsets: array<u32>;
@group(0) @binding(18) var<storage, read_write> new_j: array<u32>;
@group(0) @binding(19) var<storage, read_write> new_xi: array<vec4<f32>>;
@group(0) @binding(20) var<storage, read_write> rev_offsets: array<atomic<u32>>;
@group(0) @binding(21) var<storage, read_write> rev_fill: array<atomic<u32>>;
@group(0) @binding(22) var<storage, read_write> rev_slots: array<u32>;

fn grid_point(i: u32) -> GridPoint {
    return GridPoint(pos_grid[i].xyz, pos_off[i].xyz);
}

fn position(i: u32) -> vec3<f32> {
    return grid_value(grid_point(i), scenes[particles[i].scene].quantum);
}

fn cell_of(x: vec3<f32>, cell: f32) -> vec3<i32> {
    return vec3<i32>(floor(x / cell));
}

fn bucket(c: vec3<i32>, scene: u32) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    return ((u.x * 73856093u) ^ (u.y * 19349663u) ^ (u.z * 83492791u) ^ (scene * 2654435761u)) & control.bucket_mask;
}

// Writes 0 into indirect slot k (a dispatch of no workgroups).
fn zero_args(k: u32) {
    args[3u * k] = 0u;
    args[3u * k + 1u] = 1u;
    args[3u * k + 2u] = 1u;
}

// Workgroups for `threads` threads into slot k, over two dimensions if needed.
fn write_args(k: u32, threads: u32) {
    let g = (threads + WG - 1u) / WG;
    var y = 1u;
    if g > MAX_GROUPS_X {
        y = (g + MAX_GROUPS_X - 1u) / MAX_GROUPS_X;
    }
    args[3u * k] = (g + y - 1u) / y;
    args[3u * k + 1u] = y;
    args[3u * k + 2u] = 1u;
}

// Raises the rebuild request when a particle moved more than half the skin since the last build.
@compute @workgroup_size(WG)
fn check_moved(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles || control.paused != 0u {
        return;
    }
    let s = particles[i].scene;
    if status[s].halted != 0u {
        return;
    }
    let d = position(i) - built[i].xyz;
    let half_skin = 0.5 * scenes[s].domain_lo.w;
    if dot(d, d) > half_skin * half_skin {
        atomicStore(&rebuild_request, 1u);
    }
}

// One thread: turns the request into this step's gated dispatch arguments.
@compute @workgroup_size(1)
fn plan() {
    var build = atomicExchange(&rebuild_request, 0u) != 0u;
    if control.paused != 0u {
        build = false;
    }
    control.building = select(0u, 1u, build);
    for (var k = control.gated_a; k < control.gated_end; k++) {
        if build {
            let t = control.templates + k - control.gated_a;
            args[3u * k] = args[3u * t];
            args[3u * k + 1u] = args[3u * t + 1u];
            args[3u * k + 2u] = args[3u * t + 2u];
        } else {
            zero_args(k);
        }
    }
    zero_args(ARGS_PAIRS_BUILD);
}

// Over control.bucket_mask + 2 entries: empties the table (start has one entry more).
@compute @workgroup_size(WG)
fn clear_buckets(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k <= control.bucket_mask + 1u {
        atomicStore(&bucket_start[k], 0u);
    }
    if k <= control.bucket_mask {
        atomicStore(&bucket_fill[k], 0u);
    }
}

@compute @workgroup_size(WG)
fn cell_hash(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles {
        return;
    }
    let s = particles[i].scene;
    let key = bucket(cell_of(position(i), scenes[s].domain_hi.w), s);
    cell_key[i] = key;
    atomicAdd(&bucket_start[key], 1u);
}

// After the scan of bucket_start: each particle takes a place in its bucket (order within a
// bucket is arbitrary; the pair lists are sorted afterwards, so it does not matter).
@compute @workgroup_size(WG)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles {
        return;
    }
    let key = cell_key[i];
    sorted[atomicLoad(&bucket_start[key]) + atomicAdd(&bucket_fill[key], 1u)] = i;
}

// Candidates j > i of the same scene with |x_j − x_i| < r_i + r_j + skin, from the 27 cells
// around i. Counts them, or writes them from `base` on when `write` is set.
fn walk(i: u32, write: bool, base: u32) -> u32 {
    let p = particles[i];
    let sc = scenes[p.scene];
    let cell = sc.domain_hi.w;
    let skin = sc.domain_lo.w;
    let h = sc.quantum;
    let x_i = grid_point(i);
    let c = cell_of(grid_value(x_i, h), cell);
    var found = 0u;
    for (var dz = -1; dz <= 1; dz++) {
        for (var dy = -1; dy <= 1; dy++) {
            for (var dx = -1; dx <= 1; dx++) {
                let cc = c + vec3<i32>(dx, dy, dz);
                let key = bucket(cc, p.scene);
                let end = atomicLoad(&bucket_start[key + 1u]);
                for (var s = atomicLoad(&bucket_start[key]); s < end; s++) {
                    let j = sorted[s];
                    if j <= i || particles[j].scene != p.scene {
                        continue;
                    }
                    if any(cell_of(position(j), cell) != cc) {
                        continue;
                    }
                    let d = grid_sub(grid_point(j), x_i, h);
                    let reach = p.radius + particles[j].radius + skin;
                    if dot(d, d) < reach * reach {
                        if write {
                            new_j[base + found] = j;
                        }
                        found++;
                    }
                }
            }
        }
    }
    return found;
}

@compute @workgroup_size(WG)
fn count_pairs(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    let n = control.particles;
    if i >= n {
        return;
    }
    new_offsets[i] = walk(i, false, 0u);
    atomicStore(&rev_offsets[i], 0u);
    atomicStore(&rev_fill[i], 0u);
    if i == 0u {
        new_offsets[n] = 0u;
        atomicStore(&rev_offsets[n], 0u);
    }
}

// One thread, after the scan of new_offsets: either the new list fits, and the pair-sized
// dispatches get their sizes, or the device pauses until the host grows the lists.
@compute @workgroup_size(1)
fn plan_pairs() {
    if control.building == 0u {
        return;
    }
    let total = new_offsets[control.particles];
    if total > control.capacity {
        control.paused = 1u;
        control.needed = total;
        control.building = 0u;
        for (var k = control.gated_b; k < control.gated_end; k++) {
            zero_args(k);
        }
        return;
    }
    control.pairs = total;
    control.builds += 1u;
    write_args(ARGS_PAIRS_BUILD, total);
    write_args(ARGS_PAIRS_STEP, total);
}

@compute @workgroup_size(WG)
fn fill_pairs(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles {
        return;
    }
    let b0 = new_offsets[i];
    let b1 = new_offsets[i + 1u];
    walk(i, true, b0);
    // Partners ascending (insertion sort: a particle has a few dozen candidates at most).
    for (var k = b0 + 1u; k < b1; k++) {
        let v = new_j[k];
        var m = k;
        while m > b0 && new_j[m - 1u] > v {
            new_j[m] = new_j[m - 1u];
            m--;
        }
        new_j[m] = v;
    }
    // History: both segments are sorted, so one merge finds the surviving pairs.
    var a = offsets[i];
    let a1 = offsets[i + 1u];
    for (var k = b0; k < b1; k++) {
        let j = new_j[k];
        while a < a1 && pair_j[a] < j {
            a++;
        }
        if a < a1 && pair_j[a] == j {
            new_xi[k] = xi[a];
        } else {
            new_xi[k] = vec4<f32>(0.0);
        }
    }
}

@compute @workgroup_size(WG)
fn count_reverse(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k >= control.pairs {
        return;
    }
    atomicAdd(&rev_offsets[new_j[k]], 1u);
}

@compute @workgroup_size(WG)
fn fill_reverse(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k >= control.pairs {
        return;
    }
    let j = new_j[k];
    rev_slots[atomicLoad(&rev_offsets[j]) + atomicAdd(&rev_fill[j], 1u)] = k;
}

// Per particle: sorts its reverse slots (ascending, as on the CPU) and makes the new list current.
@compute @workgroup_size(WG)
fn commit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    let n = control.particles;
    if i >= n {
        return;
    }
    let r0 = atomicLoad(&rev_offsets[i]);
    let r1 = atomicLoad(&rev_offsets[i + 1u]);
    for (var k = r0 + 1u; k < r1; k++) {
        let v = rev_slots[k];
        var m = k;
        while m > r0 && rev_slots[m - 1u] > v {
            rev_slots[m] = rev_slots[m - 1u];
            m--;
        }
        rev_slots[m] = v;
    }
    let b0 = new_offsets[i];
    let b1 = new_offsets[i + 1u];
    for (var k = b0; k < b1; k++) {
        pair_i[k] = i;
        pair_j[k] = new_j[k];
        xi[k] = new_xi[k];
    }
    offsets[i] = b0;
    if i + 1u == n {
        offsets[n] = b1;
    }
    built[i] = vec4<f32>(position(i), 0.0);
}
