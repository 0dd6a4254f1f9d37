// Exclusive prefix sum of u32 in place, in levels: `scan_blocks` scans SCAN_BLOCK elements per
// workgroup and writes each block's total to `sums` (the next level's data); once the top level is
// a single block, `add_offsets` adds each block's scanned total back, level by level downwards.
// Array lengths come from the bound ranges, so one pair of kernels serves every level.

@group(0) @binding(0) var<storage, read_write> data: array<u32>;
@group(0) @binding(1) var<storage, read_write> sums: array<u32>;

var<workgroup> totals: array<u32, WG>;

@compute @workgroup_size(WG)
fn scan_blocks(@builtin(local_invocation_id) lid: vec3<u32>, @builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let n = arrayLength(&data);
    let block = linear_group(wid, nwg);
    let first = block * SCAN_BLOCK + lid.x * 4u;
    var v: array<u32, 4>;
    var run = 0u;
    for (var k = 0u; k < 4u; k++) {
        var x = 0u;
        if first + k < n {
            x = data[first + k];
        }
        v[k] = run;
        run += x;
    }
    totals[lid.x] = run;
    workgroupBarrier();
    // Hillis–Steele inclusive scan of the thread totals.
    for (var step = 1u; step < WG; step *= 2u) {
        var add = 0u;
        if lid.x >= step {
            add = totals[lid.x - step];
        }
        workgroupBarrier();
        totals[lid.x] += add;
        workgroupBarrier();
    }
    let before = totals[lid.x] - run;
    for (var k = 0u; k < 4u; k++) {
        if first + k < n {
            data[first + k] = before + v[k];
        }
    }
    if lid.x == WG - 1u && block < arrayLength(&sums) {
        sums[block] = totals[WG - 1u];
    }
}

@compute @workgroup_size(WG)
fn add_offsets(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k < arrayLength(&data) {
        data[k] += sums[k / SCAN_BLOCK];
    }
}
