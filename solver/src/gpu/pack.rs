//! Scenes to device arrays and back. K scenes are concatenated: the particles, walls, materials,
//! pair slots and bonds of scene s follow those of scene s − 1, and its `SceneParams` hold the
//! offsets. Positions become scene-local (minus the scene's origin, the centre of its particles'
//! bounding box at upload) and are stored on a grid of quanta plus an f32 offset (layout.wgsl).

use super::layout::{
    from_grid, to_grid, vec4, xyz, Bond, BondBreak, BondModel, PairConstants, Particle, ReduceBlock,
    SceneParams, Wall,
};
use super::shader::{
    FAILURE_MODES, MOTION_PRESCRIBED, MOTION_SERVO, REDUCE_CHUNK, WALL_CYLINDER, WALL_PLATE,
};
use crate::health;
use crate::scene::contacts::{PairList, WallList};
use crate::scene::{BreakRecord, Scene, WallMotion, WallShape};
use glam::DVec3;

/// Where one scene sits in the concatenated arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Span {
    pub origin: DVec3,
    /// Quantum h of the position grid [m].
    pub quantum: f64,
    pub particle_base: usize,
    pub particles: usize,
    pub wall_base: usize,
    pub walls: usize,
    /// First wall slot: wall w of the scene owns `particles` slots from
    /// `wall_slot_base + w · particles`.
    pub wall_slot_base: usize,
    pub material_base: usize,
    pub materials: usize,
    pub bond_base: usize,
    pub bonds: usize,
    pub bond_model_base: usize,
    pub bond_models: usize,
}

/// Lays out `scenes` one after another.
pub fn spans(scenes: &[&Scene]) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::with_capacity(scenes.len());
    let mut next = Span::default();
    for scene in scenes {
        let span = Span {
            origin: origin(scene),
            quantum: quantum(scene),
            particles: scene.particles.len(),
            walls: scene.walls.len(),
            materials: scene.materials.len(),
            bonds: scene.bonds.len(),
            bond_models: scene.bond_models.len(),
            ..next.clone()
        };
        next = Span {
            particle_base: span.particle_base + span.particles,
            wall_base: span.wall_base + span.walls,
            wall_slot_base: span.wall_slot_base + span.walls * span.particles,
            material_base: span.material_base + span.materials,
            bond_base: span.bond_base + span.bonds,
            bond_model_base: span.bond_model_base + span.bond_models,
            ..Span::default()
        };
        out.push(span);
    }
    out
}

/// Totals over all spans (the `particle_base` etc. one past the last scene).
pub fn totals(spans: &[Span]) -> Span {
    let mut t = Span::default();
    for s in spans {
        t.particles += s.particles;
        t.walls += s.walls;
        t.wall_slot_base += s.walls * s.particles;
        t.materials += s.materials;
        t.bonds += s.bonds;
        t.bond_models += s.bond_models;
    }
    t
}

/// Centre of the particles' bounding box.
fn origin(scene: &Scene) -> DVec3 {
    let x = &scene.particles.position;
    if x.is_empty() {
        return DVec3::ZERO;
    }
    let (lo, hi) = x
        .iter()
        .fold((x[0], x[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    0.5 * (lo + hi)
}

/// h = 2^(⌊log₂ r_min⌋ − 16): a step's rounding error is then below 2⁻⁴¹ r_min (stiff bonds see
/// position noise as strain, k_n times it), and i32 quanta reach 2¹⁵ r_min from the origin.
fn quantum(scene: &Scene) -> f64 {
    let r_min = scene
        .particles
        .radius
        .iter()
        .cloned()
        .fold(f64::INFINITY, f64::min);
    if r_min.is_finite() {
        2f64.powi(r_min.log2().floor() as i32 - 16)
    } else {
        1.0
    }
}

/// Checks that every position of the scene fits the i32 grid.
pub fn check_grid(scene: &Scene, span: &Span) -> Result<(), crate::error::SolverError> {
    let limit = 2f64.powi(30) * span.quantum;
    match scene.particles.position.iter().position(|x| (*x - span.origin).abs().max_element() >= limit) {
        None => Ok(()),
        Some(i) => Err(crate::error::SolverError::Gpu(format!(
            "particle {i} lies {:.3e} m from its scene's centre, beyond the {limit:.3e} m the device's position grid reaches \
             (2^30 quanta of 1/65536 of the smallest radius)",
            (scene.particles.position[i] - span.origin).length()
        ))),
    }
}

/// Per-scene parameters, material tables and walls: small, so they are sent before every advance
/// (a script may change gravity, Δt, an interaction or a plate's velocity between advances).
pub struct Settings {
    pub scenes: Vec<SceneParams>,
    pub pair_constants: Vec<PairConstants>,
    pub speed_limit: Vec<f32>,
    pub walls: Vec<Wall>,
    pub bond_models: Vec<BondModel>,
    pub blocks: Vec<ReduceBlock>,
    /// Partial sums the first reduction level writes.
    pub partials: usize,
}

impl Settings {
    pub fn new(scenes: &[&Scene], spans: &[Span]) -> Settings {
        let mut out = Settings {
            scenes: Vec::new(),
            pair_constants: Vec::new(),
            speed_limit: Vec::new(),
            walls: Vec::new(),
            bond_models: Vec::new(),
            blocks: Vec::new(),
            partials: 0,
        };
        for (s, (scene, span)) in scenes.iter().zip(spans).enumerate() {
            out.scenes
                .push(scene_params(scene, span, out.pair_constants.len()));
            out.pair_constants.extend(
                scene
                    .pair_constants()
                    .iter()
                    .map(|c| c.as_ref().map(PairConstants::from).unwrap_or_default()),
            );
            out.speed_limit.extend(
                scene
                    .materials
                    .iter()
                    .map(|m| (0.1 * (m.youngs / m.density).sqrt()) as f32),
            );
            out.bond_models
                .extend(scene.bond_models.iter().map(BondModel::from));
            for (w, wall) in scene.walls.iter().enumerate() {
                let slot_base = span.wall_slot_base + w * span.particles;
                let global = out.walls.len() as u32;
                let partial_base = out.partials;
                // The wall's slots in blocks of REDUCE_CHUNK, each summed to one partial.
                let chunk = REDUCE_CHUNK as usize;
                let mut start = slot_base;
                while start < slot_base + span.particles {
                    let end = (start + chunk).min(slot_base + span.particles);
                    out.blocks.push(ReduceBlock {
                        wall: global,
                        start: start as u32,
                        end: end as u32,
                        out: out.partials as u32,
                    });
                    out.partials += 1;
                    start = end;
                }
                let mut gw = device_wall(wall, span);
                gw.scene = s as u32;
                gw.slot_base = slot_base as u32;
                gw.partial_base = partial_base as u32;
                gw.partial_count = (out.partials - partial_base) as u32;
                out.walls.push(gw);
            }
        }
        out
    }
}

/// Cell size of the neighbour grid: the largest candidate distance, with a margin against the
/// rounding of x / cell at cell borders.
fn cell_size(scene: &Scene, skin: f64) -> f32 {
    let r_max = scene.particles.radius.iter().cloned().fold(0.0, f64::max);
    ((2.0 * r_max + skin) * 1.001).max(1e-30) as f32
}

fn scene_params(scene: &Scene, span: &Span, pair_base: usize) -> SceneParams {
    let o = span.origin;
    let skin = scene.skin();
    let (lo, hi) = health::domain(scene);
    SceneParams {
        gravity: vec4(scene.options.gravity, scene.options.dt.unwrap_or(0.0) as f32),
        domain_lo: vec4(lo - o, skin as f32),
        domain_hi: vec4(hi - o, cell_size(scene, skin)),
        particle_base: span.particle_base as u32,
        particle_count: span.particles as u32,
        wall_base: span.wall_base as u32,
        wall_count: span.walls as u32,
        material_base: span.material_base as u32,
        material_count: span.materials as u32,
        pair_base: pair_base as u32,
        bond_base: span.bond_base as u32,
        bond_count: span.bonds as u32,
        local_damping: scene.options.local_damping as f32,
        attractive: scene.options.attractive_normal as u32,
        bonded_contact: scene.options.bonded_contact as u32,
        quantum: span.quantum as f32,
        seed_lo: scene.options.seed as u32,
        seed_hi: (scene.options.seed >> 32) as u32,
        ..SceneParams::default()
    }
}

/// A wall in local coordinates, with no travel yet.
fn device_wall(wall: &crate::scene::Wall, span: &Span) -> Wall {
    let (point, axis, w_normal, w_velocity, kind) = match wall.shape {
        WallShape::Plate {
            point,
            normal,
            radius,
        } => (point, normal, radius.unwrap_or(0.0), 0.0, WALL_PLATE),
        WallShape::Cylinder {
            base,
            axis,
            radius,
            height,
        } => (base, axis, radius, height, WALL_CYLINDER),
    };
    let (point_grid, point_off) = to_grid(point - span.origin, span.quantum);
    let (motion, target, gain, max_speed) = match wall.motion {
        WallMotion::Prescribed => (MOTION_PRESCRIBED, 0.0, 0.0, 0.0),
        WallMotion::Servo {
            target,
            gain,
            max_speed,
        } => (MOTION_SERVO, target, gain, max_speed),
    };
    Wall {
        point_grid,
        point_off,
        normal: vec4(axis, w_normal as f32),
        velocity: vec4(wall.velocity, w_velocity as f32),
        force: vec4(wall.force, 0.0),
        moment: vec4(wall.moment, 0.0),
        kind,
        motion,
        material: wall.material.0,
        servo_target: target as f32,
        servo_gain: gain as f32,
        servo_max_speed: max_speed as f32,
        ..Wall::default()
    }
}

/// The large per-particle, per-slot and per-bond arrays, sent when a scene is first uploaded or
/// has changed on the host.
#[derive(Default)]
pub struct Columns {
    pub particles: Vec<Particle>,
    pub pos_grid: Vec<[i32; 4]>,
    pub pos_off: Vec<[f32; 4]>,
    pub vel: Vec<[f32; 4]>,
    pub omega: Vec<[f32; 4]>,
    pub external_force: Vec<[f32; 4]>,
    pub built: Vec<[f32; 4]>,
    pub wall_slot_wall: Vec<u32>,
    pub wall_xi: Vec<[f32; 4]>,
    pub offsets: Vec<u32>,
    pub pair_i: Vec<u32>,
    pub pair_j: Vec<u32>,
    pub xi: Vec<[f32; 4]>,
    pub rev_offsets: Vec<u32>,
    pub rev_slots: Vec<u32>,
    pub bond_offsets: Vec<u32>,
    pub bond_list: Vec<u32>,
    pub bonds: Vec<Bond>,
    pub bond_axis: Vec<[f32; 4]>,
    pub bond_shear: Vec<[f32; 4]>,
    pub bond_torsion: Vec<[f32; 4]>,
    pub bond_bending: Vec<[f32; 4]>,
    pub bond_intact: Vec<u32>,
    pub bond_events: Vec<u32>,
    pub bond_evaluated: Vec<u32>,
}

impl Columns {
    /// Packs `scenes`; each must have valid contact lists and its bond index (the caller makes
    /// sure on the host).
    pub fn new(scenes: &[&Scene], spans: &[Span]) -> Columns {
        let mut c = Columns {
            offsets: vec![0],
            rev_offsets: vec![0],
            bond_offsets: vec![0],
            ..Default::default()
        };
        for (s, (scene, span)) in scenes.iter().zip(spans).enumerate() {
            c.push(s as u32, scene, span);
        }
        c
    }

    fn push(&mut self, s: u32, scene: &Scene, span: &Span) {
        let o = span.origin;
        let n = span.particles;
        let pb = span.particle_base as u32;
        let pt = &scene.particles;
        for i in 0..n {
            self.particles.push(Particle {
                radius: pt.radius[i] as f32,
                mass: pt.mass[i] as f32,
                inertia: pt.inertia[i] as f32,
                material: pt.material[i].0,
                scene: s,
                fixed: pt.fixed[i] as u32,
            });
            let (grid, off) = to_grid(pt.position[i] - o, span.quantum);
            self.pos_grid.push(grid);
            self.pos_off.push(off);
            self.vel.push(vec4(pt.velocity[i], 0.0));
            self.omega.push(vec4(pt.angular_velocity[i], 0.0));
            self.external_force.push(vec4(pt.external_force[i], 0.0));
            self.built.push(vec4(scene.contacts.built_at[i] - o, 0.0));
        }

        // Pair slots of this scene follow all earlier ones; particle indices shift by its base.
        let pairs = &scene.contacts.pairs;
        let slot_base = self.pair_j.len() as u32;
        self.offsets
            .extend(pairs.offsets[1..].iter().map(|&k| k + slot_base));
        self.rev_offsets
            .extend(pairs.reverse_offsets[1..].iter().map(|&k| k + slot_base));
        self.pair_i.extend(pairs.i.iter().map(|&i| i + pb));
        self.pair_j.extend(pairs.j.iter().map(|&j| j + pb));
        self.rev_slots
            .extend(pairs.reverse_slots.iter().map(|&k| k + slot_base));
        self.xi.extend(
            pairs
                .tangential
                .iter()
                .zip(&pairs.touching)
                .map(|(t, &on)| vec4(*t, on as u32 as f32)),
        );

        // Wall slots: one per (wall, particle), wall-major; history from the host's wall list.
        let first = self.wall_xi.len();
        for w in 0..span.walls {
            self.wall_slot_wall
                .extend(std::iter::repeat_n((span.wall_base + w) as u32, n));
        }
        self.wall_xi.resize(first + span.walls * n, [0.0; 4]);
        let wl = &scene.contacts.walls;
        for k in 0..wl.len() {
            let slot = first + wl.wall[k] as usize * n + wl.particle[k] as usize;
            self.wall_xi[slot] = vec4(wl.tangential[k], wl.touching[k] as u32 as f32);
        }

        let b = &scene.bonds;
        let bond_base = span.bond_base as u32;
        let list_base = self.bond_list.len() as u32;
        self.bond_offsets
            .extend(b.per_particle_offsets[1..].iter().map(|&k| k + list_base));
        self.bond_list
            .extend(b.per_particle.iter().map(|&k| k + bond_base));
        for k in 0..b.len() {
            // (L₀/h)² split into an integer (kept mod 2^32) and a fraction, for the stretch.
            let q2 = (b.length0[k] / span.quantum).powi(2);
            self.bonds.push(Bond {
                a: b.a[k] + pb,
                b: b.b[k] + pb,
                model: (span.bond_model_base + b.model[k].index()) as u32,
                scene: s,
                diameter: b.diameter[k] as f32,
                length0: b.length0[k] as f32,
                length0_q2_int: q2.floor() as u64 as u32,
                length0_q2_frac: (q2 - q2.floor()) as f32,
            });
            self.bond_axis.push(vec4(b.axis[k], b.plastic_strain[k] as f32));
            self.bond_shear.push(vec4(b.shear[k], 0.0));
            self.bond_torsion.push(vec4(b.torsion[k], 0.0));
            self.bond_bending.push(vec4(b.bending[k], 0.0));
        }
        self.bond_intact.extend(b.intact.iter().map(|&x| x as u32));
        self.bond_events.extend(b.events.iter().cloned());
        self.bond_evaluated.extend(b.evaluated.iter().map(|&x| x as u32));
    }
}

/// What the device sends back at the end of an advance, for all scenes.
pub struct Readback {
    pub pos_grid: Vec<[i32; 4]>,
    pub pos_off: Vec<[f32; 4]>,
    pub vel: Vec<[f32; 4]>,
    pub omega: Vec<[f32; 4]>,
    pub force: Vec<[f32; 4]>,
    pub torque: Vec<[f32; 4]>,
    pub built: Vec<[f32; 4]>,
    pub peak_overlap: Vec<f32>,
    pub walls: Vec<Wall>,
    pub wall_xi: Vec<[f32; 4]>,
    pub wall_force: Vec<[f32; 4]>,
    pub wall_moment: Vec<[f32; 4]>,
    pub wall_torque: Vec<[f32; 4]>,
    pub offsets: Vec<u32>,
    pub pair_j: Vec<u32>,
    pub xi: Vec<[f32; 4]>,
    pub force_on_j: Vec<[f32; 4]>,
    pub torque_on_i: Vec<[f32; 4]>,
    pub torque_on_j: Vec<[f32; 4]>,
    pub rev_offsets: Vec<u32>,
    pub rev_slots: Vec<u32>,
    pub bond_axis: Vec<[f32; 4]>,
    pub bond_shear: Vec<[f32; 4]>,
    pub bond_torsion: Vec<[f32; 4]>,
    pub bond_bending: Vec<[f32; 4]>,
    pub bond_intact: Vec<u32>,
    pub bond_events: Vec<u32>,
    pub bond_evaluated: Vec<u32>,
    pub bond_force_on_a: Vec<[f32; 4]>,
    pub bond_torque_on_a: Vec<[f32; 4]>,
    pub bond_torque_on_b: Vec<[f32; 4]>,
    pub bond_break: Vec<BondBreak>,
    pub bond_released: Vec<f32>,
}

impl Readback {
    /// Writes the device state of the scene at `span` into `scene` (positions back in global
    /// coordinates, walls moved by their travel, contact lists in the CPU's format).
    pub fn unpack(&self, scene: &mut Scene, span: &Span) {
        let (o, pb, n) = (span.origin, span.particle_base, span.particles);
        let p = &mut scene.particles;
        for i in 0..n {
            let g = pb + i;
            p.position[i] = o + from_grid(self.pos_grid[g], self.pos_off[g], span.quantum);
            p.velocity[i] = xyz(self.vel[g]);
            p.angular_velocity[i] = xyz(self.omega[g]);
            p.force[i] = xyz(self.force[g]);
            p.torque[i] = xyz(self.torque[g]);
        }
        for (w, wall) in scene.walls.iter_mut().enumerate() {
            let d = &self.walls[span.wall_base + w];
            wall.translate(from_grid(d.travel_grid, d.travel_off, span.quantum));
            wall.velocity = xyz(d.velocity);
            wall.force = xyz(d.force);
            wall.moment = xyz(d.moment);
        }
        self.unpack_bonds(scene, span);
        let c = &mut scene.contacts;
        let peak = self.peak_overlap[pb..pb + n]
            .iter()
            .fold(0.0f32, |a, &b| a.max(b));
        c.peak_overlap = c.peak_overlap.max(peak as f64);
        c.pairs = self.pairs(span);
        c.walls = self.wall_list(span);
        c.built_at = (0..n).map(|i| o + xyz(self.built[pb + i])).collect();
        c.walls_built_at = scene.walls.iter().map(|w| w.displacement).collect();
        c.valid = true;
    }

    /// Bond states and results; breaks of this advance go to the log in the CPU's order (by
    /// step, then bond), with the step and time they happened at (the scene's step counter and
    /// clock have not yet moved past this advance).
    fn unpack_bonds(&self, scene: &mut Scene, span: &Span) {
        let dt = scene.options.dt.unwrap_or(0.0);
        let b = &mut scene.bonds;
        let mut breaks = Vec::new();
        for k in 0..span.bonds {
            let g = span.bond_base + k;
            let axis = self.bond_axis[g];
            b.axis[k] = xyz(axis);
            b.plastic_strain[k] = axis[3] as f64;
            b.shear[k] = xyz(self.bond_shear[g]);
            b.torsion[k] = xyz(self.bond_torsion[g]);
            b.bending[k] = xyz(self.bond_bending[g]);
            b.microcracks += self.bond_events[g].wrapping_sub(b.events[k]) as u64;
            b.events[k] = self.bond_events[g];
            b.evaluated[k] = self.bond_evaluated[g] != 0;
            b.force_on_a[k] = xyz(self.bond_force_on_a[g]);
            b.torque_on_a[k] = xyz(self.bond_torque_on_a[g]);
            b.torque_on_b[k] = xyz(self.bond_torque_on_b[g]);
            b.microcrack_energy += self.bond_released[g] as f64;
            let intact = self.bond_intact[g] != 0;
            if b.intact[k] && !intact {
                breaks.push((self.bond_break[g], k));
            }
            b.intact[k] = intact;
        }
        breaks.sort_by_key(|(r, k)| (r.step, *k));
        for (r, k) in breaks {
            // The clock as the CPU advances it, one Δt at a time.
            let time = (0..r.step).fold(scene.time, |t, _| t + dt);
            b.breaks.push(BreakRecord {
                time,
                step: scene.steps + r.step as u64,
                bond: k as u32,
                a: b.a[k],
                b: b.b[k],
                midpoint: (span.origin + from_grid(r.midpoint_grid, r.midpoint_off, span.quantum)).to_array(),
                mode: FAILURE_MODES[r.mode as usize],
                ratio: r.ratio as f64,
            });
        }
    }

    fn pairs(&self, span: &Span) -> PairList {
        let (pb, n) = (span.particle_base, span.particles);
        let base = self.offsets[pb];
        let end = self.offsets[pb + n];
        let slots = (base as usize)..(end as usize);
        let local = |v: &[u32]| v.iter().map(|&k| k - base).collect::<Vec<u32>>();
        let offsets = local(&self.offsets[pb..=pb + n]);
        let mut i = Vec::with_capacity(slots.len());
        for p in 0..n {
            i.extend(std::iter::repeat_n(
                p as u32,
                (offsets[p + 1] - offsets[p]) as usize,
            ));
        }
        PairList {
            offsets,
            i,
            j: self.pair_j[slots.clone()]
                .iter()
                .map(|&j| j - pb as u32)
                .collect(),
            tangential: self.xi[slots.clone()].iter().map(|&v| xyz(v)).collect(),
            reverse_offsets: local(&self.rev_offsets[pb..=pb + n]),
            reverse_slots: local(&self.rev_slots[slots.clone()]),
            force_on_j: self.force_on_j[slots.clone()].iter().map(|&v| xyz(v)).collect(),
            torque_on_i: self.torque_on_i[slots.clone()].iter().map(|&v| xyz(v)).collect(),
            torque_on_j: self.torque_on_j[slots.clone()].iter().map(|&v| xyz(v)).collect(),
            touching: self.xi[slots].iter().map(|v| v[3] != 0.0).collect(),
        }
    }

    /// The dense wall slots as the CPU's wall list: every (particle, wall) pair is a candidate.
    fn wall_list(&self, span: &Span) -> WallList {
        let (n, nw) = (span.particles, span.walls);
        let mut l = WallList {
            offsets: Vec::with_capacity(n + 1),
            ..Default::default()
        };
        l.offsets.push(0);
        for i in 0..n {
            for w in 0..nw {
                let k = span.wall_slot_base + w * n + i;
                l.particle.push(i as u32);
                l.wall.push(w as u32);
                l.tangential.push(xyz(self.wall_xi[k]));
                l.touching.push(self.wall_xi[k][3] != 0.0);
                l.force_on_wall.push(xyz(self.wall_force[k]));
                l.moment_on_wall.push(xyz(self.wall_moment[k]));
                l.torque_on_particle.push(xyz(self.wall_torque[k]));
            }
            l.offsets.push(l.particle.len() as u32);
        }
        l
    }
}
