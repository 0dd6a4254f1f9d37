// End of a step, one thread per scene (CPU: the end of cpu::advance and Wall::update_motion /
// translate): servo walls take their speed from this step's force, spring plates their velocity
// from the forces on them, walls move, the step counts, and a scene whose particles raised a
// health flag stops here for the host to report.
//
// A spring plate's lag is not summed step by step in f32 (that rounds to the ulp of the lag every
// step, a drift for a steady crosshead speed) but taken from the invariant
// lag = lag at upload + v_c · (steps since upload) · Δt − plate travel along the normal,
// whose travel is exact on the position grid. The steps are then those of Wall::update_motion.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read_write> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read_write> walls: array<Wall>;
@group(0) @binding(4) var<storage, read_write> trouble: array<atomic<u32>>;

@compute @workgroup_size(WG)
fn finish(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let s = linear_index(gid, nwg);
    if s >= arrayLength(&scenes) || control.paused != 0u || status[s].halted != 0u {
        return;
    }
    let sc = scenes[s];
    let dt = sc.gravity.w;
    for (var k = sc.wall_base; k < sc.wall_base + sc.wall_count; k++) {
        var w = walls[k];
        if w.motion == MOTION_SERVO && w.kind == WALL_PLATE {
            // Compressive force: the particles' push against the normal.
            let measured = -dot(w.force.xyz, w.normal.xyz);
            let p = w.motion_params;
            let speed = clamp(p.y * (p.x - measured), -p.z, p.z);
            w.velocity = vec4<f32>(w.normal.xyz * speed, w.velocity.w);
        }
        if w.motion == MOTION_SPRING && w.kind == WALL_PLATE {
            let n = w.normal.xyz;
            let measured = -dot(w.force.xyz, n);
            let k = w.motion_params.x;
            let mass = w.motion_params.y;
            let vc = w.motion_params.z;
            let travel = dot(grid_value(GridPoint(w.travel_grid.xyz, w.travel_off.xyz), sc.quantum), n);
            let lag = w.motion_params.w + vc * (f32(status[s].steps) * dt) - travel;
            let damping = 2.0 * sqrt(k * mass);
            var v = dot(w.velocity.xyz, n);
            v = v + dt * (k * lag + damping * (vc - v) - measured) / mass;
            w.lag = lag + (vc - v) * dt;
            w.velocity = vec4<f32>(n * v, w.velocity.w);
        }
        let d = w.velocity.xyz * dt;
        let p = grid_add(GridPoint(w.point_grid.xyz, w.point_off.xyz), d, sc.quantum);
        w.point_grid = vec4<i32>(p.grid, 0);
        w.point_off = vec4<f32>(p.off, 0.0);
        let tr = grid_add(GridPoint(w.travel_grid.xyz, w.travel_off.xyz), d, sc.quantum);
        w.travel_grid = vec4<i32>(tr.grid, 0);
        w.travel_off = vec4<f32>(tr.off, 0.0);
        walls[k] = w;
    }
    status[s].started = 1u;
    status[s].steps += 1u;
    if atomicLoad(&trouble[2u * s]) != 0u {
        status[s].halted = 1u;
    }
}
