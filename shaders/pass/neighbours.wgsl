// Neighbour lists on the device (physics.md §5): a hashed cell grid filled by counting sort, then
// per particle a full Verlet list of its partners (both directions) and its wall candidates, with
// the history (ξ in the slot, δ_max in `overlaps` beside it) carried over by matching partners, as
// the CPU's rebuild does.
//
// Cells are hashed into a table of power-of-two size with the scene index in the key, so batched
// scenes share one table yet never see each other, and no bounding box (which would need a
// reduction and a read-back) is required. A bucket can hold several cells; a candidate counts only
// for its own cell, so no pair is found twice.
//
// Counting sorts keep their counts one entry up (`x[k + 1]`): after the exclusive scan `x[k + 1]`
// is the start of bucket k, and the scatter's atomicAdd on it leaves the end there, so `x` ends
// as the CSR offsets themselves and no second counter array is needed.
//
// The new lists of a chunk are written to a scratch buffer (the old ones are read for the
// history) and then copied over the old ones, chunk after chunk, so the scratch is one chunk
// large. Every kernel after `plan` runs from indirect arguments that `plan` zeroes when no rebuild
// is due, so a step without a rebuild costs two small dispatches here.

@group(0) @binding(0) var<storage, read_write> control: Control;
@group(0) @binding(1) var<storage, read_write> rebuild_request: atomic<u32>;
@group(0) @binding(2) var<storage, read_write> args: array<u32>;
@group(0) @binding(3) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(4) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(5) var<storage, read> particles: array<Particle>;
@group(0) @binding(6) var<storage, read> pos: array<Position>;
@group(0) @binding(7) var<storage, read_write> built: array<V3>;
@group(0) @binding(8) var<storage, read_write> walls: array<Wall>;
@group(0) @binding(9) var<storage, read_write> sorted: array<u32>;
@group(0) @binding(10) var<storage, read_write> bucket_start: array<atomic<u32>>;
@group(0) @binding(11) var<storage, read_write> new_offsets: array<u32>;
@group(0) @binding(12) var<storage, read_write> offsets: array<u32>;
@group(0) @binding(13) var<storage, read_write> slots: array<vec4<u32>>;
@group(0) @binding(14) var<storage, read_write> slot_scratch: array<vec4<u32>>;
@group(0) @binding(15) var<storage, read> chunk_table: array<Chunk>;
// live slots of each chunk
@group(0) @binding(16) var<storage, read_write> chunk_slots: array<u32>;
@group(0) @binding(17) var<storage, read> chunk: Chunk;
@group(0) @binding(18) var<storage, read_write> overlaps: array<f32>;
@group(0) @binding(19) var<storage, read_write> overlap_scratch: array<f32>;

fn grid_point(i: u32) -> GridPoint {
    return grid_point_of(pos[i]);
}

fn position(i: u32) -> vec3<f32> {
    return grid_value(grid_point(i), scenes[particle_scene(particles[i])].quantum);
}

fn cell_of(x: vec3<f32>, cell: f32) -> vec3<i32> {
    return vec3<i32>(floor(x / cell));
}

fn bucket(c: vec3<i32>, scene: u32) -> u32 {
    let u = bitcast<vec3<u32>>(c);
    return ((u.x * 73856093u) ^ (u.y * 19349663u) ^ (u.z * 83492791u) ^ (scene * 2654435761u)) & control.bucket_mask;
}

fn bucket_of(i: u32) -> u32 {
    let s = particle_scene(particles[i]);
    return bucket(cell_of(position(i), scenes[s].domain_hi.w), s);
}

// Writes 0 into indirect slot k (a dispatch of no workgroups).
fn zero_args(k: u32) {
    args[3u * k] = 0u;
    args[3u * k + 1u] = 1u;
    args[3u * k + 2u] = 1u;
}

fn wall_travel(w: Wall) -> vec3<f32> {
    return grid_value(GridPoint(w.travel_grid.xyz, w.travel_off.xyz), scenes[w.scene].quantum);
}

// Raises the rebuild request when a particle moved, plus the farthest wall of its scene travelled,
// more than half the skin since the last build (the CPU's criterion).
@compute @workgroup_size(WG)
fn check_moved(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles || control.paused != 0u {
        return;
    }
    let s = particle_scene(particles[i]);
    if status[s].halted != 0u {
        return;
    }
    let sc = scenes[s];
    var wall_moved = 0.0;
    for (var w = sc.wall_base; w < sc.wall_base + sc.wall_count; w++) {
        wall_moved = max(wall_moved, length(wall_travel(walls[w]) - walls[w].built.xyz));
    }
    if length(position(i) - unpack3(built[i])) + wall_moved > 0.5 * sc.domain_lo.w {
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
}

// Over control.bucket_mask + 2 entries: empties the table.
@compute @workgroup_size(WG)
fn clear_buckets(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k <= control.bucket_mask + 1u {
        atomicStore(&bucket_start[k], 0u);
    }
}

@compute @workgroup_size(WG)
fn cell_hash(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles {
        return;
    }
    atomicAdd(&bucket_start[bucket_of(i) + 1u], 1u);
}

// After the scan of bucket_start: each particle takes a place in its bucket (order within a
// bucket is arbitrary; the lists are sorted afterwards, so it does not matter).
@compute @workgroup_size(WG)
fn scatter(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles {
        return;
    }
    sorted[atomicAdd(&bucket_start[bucket_of(i) + 1u], 1u)] = i;
}

// Partners j ≠ i of the same scene with |x_j − x_i| < r_i + r_j + skin, from the 27 cells around
// i. Counts them, or writes their codes into the scratch from `base` on when `write` is set.
fn walk(i: u32, write: bool, base: u32) -> u32 {
    let p = particles[i];
    let s = particle_scene(p);
    let sc = scenes[s];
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
                let key = bucket(cc, s);
                let end = atomicLoad(&bucket_start[key + 1u]);
                for (var q = atomicLoad(&bucket_start[key]); q < end; q++) {
                    let j = sorted[q];
                    if j == i || particle_scene(particles[j]) != s {
                        continue;
                    }
                    if any(cell_of(position(j), cell) != cc) {
                        continue;
                    }
                    let d = grid_sub(grid_point(j), x_i, h);
                    let reach = p.radius + particles[j].radius + skin;
                    if dot(d, d) < reach * reach {
                        if write {
                            slot_scratch[base + found] = vec4<u32>(j, 0u, 0u, 0u);
                        }
                        found++;
                    }
                }
            }
        }
    }
    return found;
}

// Whether wall w is within the skin of particle i's surface (the CPU's wall_within).
fn wall_candidate(w: Wall, i: u32) -> bool {
    let p = particles[i];
    let sc = scenes[w.scene];
    let reach = p.radius + sc.domain_lo.w;
    let rel = grid_sub(grid_point(i), GridPoint(w.point_grid.xyz, w.point_off.xyz), sc.quantum);
    var t: WallTouch;
    if w.kind == WALL_PLATE {
        var radius = w.normal.w;
        if radius > 0.0 {
            radius += reach;
        }
        t = plate(w.normal.xyz, radius, rel, reach);
    } else {
        // The cylinder lengthened by the reach at both ends.
        t = cylinder(w.normal.xyz, w.normal.w, w.velocity.w + 2.0 * reach, rel + reach * w.normal.xyz, reach);
    }
    return t.hit != 0u && t.overlap > 0.0;
}

@compute @workgroup_size(WG)
fn count(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    let n = control.particles;
    if i >= n {
        return;
    }
    var found = walk(i, false, 0u);
    let sc = scenes[particle_scene(particles[i])];
    for (var w = sc.wall_base; w < sc.wall_base + sc.wall_count; w++) {
        if wall_candidate(walls[w], i) {
            found += WALL_SLOTS;
        }
    }
    new_offsets[i] = found;
    if i == 0u {
        new_offsets[n] = 0u;
    }
}

// Slots the new lists of a chunk take.
fn chunk_need(ch: Chunk) -> u32 {
    return new_offsets[ch.first + ch.count] - new_offsets[ch.first];
}

// One thread, after the scan of new_offsets: either every chunk's new list fits its buffer, and
// the build goes on, or the device pauses until the host grows the lists.
@compute @workgroup_size(1)
fn plan_slots() {
    if control.building == 0u {
        return;
    }
    var fits = true;
    for (var c = 0u; c < control.chunks; c++) {
        fits = fits && chunk_need(chunk_table[c]) <= chunk_table[c].capacity;
    }
    if !fits {
        control.paused = 1u;
        control.building = 0u;
        for (var k = control.gated_b; k < control.gated_end; k++) {
            zero_args(k);
        }
        return;
    }
    for (var c = 0u; c < control.chunks; c++) {
        chunk_slots[c] = chunk_need(chunk_table[c]);
    }
    control.builds += 1u;
    for (var w = 0u; w < arrayLength(&walls); w++) {
        walls[w].built = vec4<f32>(wall_travel(walls[w]), 0.0);
    }
}

// The old slot of wall w in the list old[a0, a1), or NONE.
fn old_wall_slot(a0: u32, a1: u32, w: u32) -> u32 {
    var a = a0;
    while a < a1 && slot_is_wall(slots[a]) {
        if slot_index(slots[a]) == w {
            return a;
        }
        a += WALL_SLOTS;
    }
    return NONE;
}

// Per particle of one chunk: its new list into the scratch (wall candidates, then the partners
// sorted by partner_key), with ξ of the candidates that were in its old list.
@compute @workgroup_size(WG)
fn fill(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let local = linear_index(gid, nwg);
    if local >= chunk.count {
        return;
    }
    let i = chunk.first + local;
    let base = new_offsets[chunk.first];
    let b0 = new_offsets[i] - base;
    let b1 = new_offsets[i + 1u] - base;
    let a0 = offsets[chunk.csr + local];
    let a1 = offsets[chunk.csr + local + 1u];
    let sc = scenes[particle_scene(particles[i])];
    var k = b0;
    for (var w = sc.wall_base; w < sc.wall_base + sc.wall_count; w++) {
        if wall_candidate(walls[w], i) {
            let old = old_wall_slot(a0, a1, w);
            var xi = vec3<u32>(0u);
            var d_max = 0.0;
            if old != NONE {
                xi = slots[old].yzw;
                d_max = overlaps[old];
            }
            slot_scratch[k] = vec4<u32>(SLOT_WALL | w, xi);
            slot_scratch[k + 1u] = vec4<u32>(0u);
            slot_scratch[k + 2u] = vec4<u32>(0u);
            overlap_scratch[k] = d_max;
            overlap_scratch[k + 1u] = 0.0;
            overlap_scratch[k + 2u] = 0.0;
            k += WALL_SLOTS;
        }
    }
    let p0 = k;
    walk(i, true, p0);
    // Insertion sort by partner_key: a particle has a few dozen candidates at most.
    for (var m = p0 + 1u; m < b1; m++) {
        let v = slot_scratch[m].x;
        var q = m;
        while q > p0 && partner_key(slot_scratch[q - 1u].x, i) > partner_key(v, i) {
            slot_scratch[q].x = slot_scratch[q - 1u].x;
            q--;
        }
        slot_scratch[q].x = v;
    }
    // History: both partner runs are sorted by the same key, so one merge finds the survivors.
    var a = a0;
    while a < a1 && slot_is_wall(slots[a]) {
        a += WALL_SLOTS;
    }
    for (var m = p0; m < b1; m++) {
        let j = slot_scratch[m].x;
        while a < a1 && partner_key(slot_index(slots[a]), i) < partner_key(j, i) {
            a++;
        }
        overlap_scratch[m] = 0.0;
        if a < a1 && slot_index(slots[a]) == j {
            slot_scratch[m] = vec4<u32>(j, slots[a].yzw);
            overlap_scratch[m] = overlaps[a];
        }
    }
}

// Per particle of one chunk, after its fill: makes the new list current.
@compute @workgroup_size(WG)
fn commit(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let local = linear_index(gid, nwg);
    if local >= chunk.count {
        return;
    }
    let i = chunk.first + local;
    let base = new_offsets[chunk.first];
    let b0 = new_offsets[i] - base;
    let b1 = new_offsets[i + 1u] - base;
    for (var k = b0; k < b1; k++) {
        slots[k] = slot_scratch[k];
        overlaps[k] = overlap_scratch[k];
    }
    offsets[chunk.csr + local] = b0;
    if local + 1u == chunk.count {
        offsets[chunk.csr + chunk.count] = b1;
    }
    built[i] = pack3(position(i));
}
