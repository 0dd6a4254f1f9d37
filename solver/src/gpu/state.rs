//! The device copy of a batch of scenes: its buffers, and the dispatches of one step in the CPU's
//! stage order (neighbours → pair contacts → wall contacts → bonds → gather + kick + drift →
//! wall sums → servo, wall motion, step count). Steps are recorded many at a time into one
//! command buffer; nothing comes back to the host until `read`.

use super::buffers::{cast, Buffers};
use super::device::GpuDevice;
use super::kernels::{groups, split_groups, Kernel, Kernels};
use super::layout::{BondBreak, Control, SceneStatus, Wall};
use super::pack::{totals, Columns, Readback, Settings, Span};
use super::scan::ScanPlan;
use super::shader::{ARGS_PAIRS_BUILD, ARGS_PAIRS_STEP, NONE, SCAN_BLOCK};
use crate::error::SolverError;
use crate::scene::Scene;

/// Steps recorded into one command buffer before it is submitted.
const STEPS_PER_SUBMIT: u64 = 64;

enum Size {
    Direct([u32; 3]),
    /// Arguments at this slot of the `args` buffer, written on the device.
    Indirect(u32),
}

struct Dispatch {
    pipeline: wgpu::ComputePipeline,
    group: wgpu::BindGroup,
    size: Size,
}

/// Indirect argument slots whose dispatches run only in a step that rebuilds the lists. The
/// `plan` kernel copies each template into its slot in such a step and zeroes it otherwise.
struct Gated {
    templates: Vec<[u32; 3]>,
    /// Slots from here on are needed only once the new list is known to fit.
    after_count: Option<usize>,
}

/// Slots before the gated ones: ARGS_PAIRS_STEP and ARGS_PAIRS_BUILD.
const FIXED_SLOTS: u32 = 2;

impl Gated {
    fn slot(&mut self, groups: [u32; 3]) -> u32 {
        self.templates.push(groups);
        FIXED_SLOTS + self.templates.len() as u32 - 1
    }
}

/// Where the device got to: the list builds and pauses, each scene's steps and halt, and each
/// scene's health flags with the first particle that raised one.
pub struct Progress {
    pub control: Control,
    pub status: Vec<SceneStatus>,
    pub trouble: Vec<[u32; 2]>,
}

pub struct DeviceState {
    pub buffers: Buffers,
    pub spans: Vec<Span>,
    pub particles: usize,
    pub bonds: usize,
    /// List builds the device had made when last read (Control::builds counts all of them).
    pub builds_seen: u32,
    /// Fingerprints of the host scenes this state was made from or last written back to.
    pub fingerprints: Vec<u64>,
    dispatches: Vec<Dispatch>,
}

/// Slots of the pair lists for `needed` pairs: room to grow before the device must pause.
pub fn capacity_for(needed: usize) -> usize {
    needed + needed / 2 + 1024
}

impl DeviceState {
    /// Uploads `scenes` (contact lists valid, bond index built) with room for `capacity` pairs.
    pub fn new(
        gpu: &GpuDevice,
        kernels: &Kernels,
        scenes: &[&Scene],
        spans: Vec<Span>,
        capacity: usize,
    ) -> Result<Self, SolverError> {
        let c = Columns::new(scenes, &spans);
        let settings = Settings::new(scenes, &spans);
        let t = totals(&spans);
        let n = t.particles;
        let pairs = c.pair_j.len();
        let capacity = capacity.max(pairs);
        let buckets = (2 * n).next_power_of_two().max(1024);
        let align = (gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
        let scan_buckets = ScanPlan::new(buckets as u64 + 1, align);
        let scan_pairs = ScanPlan::new(n as u64 + 1, align);
        let scan_reverse = ScanPlan::new(n as u64 + 1, align);

        let mut gated = Gated {
            templates: Vec::new(),
            after_count: None,
        };
        let g_buckets = gated.slot(groups(buckets as u32 + 1));
        let g_particles_a = gated.slot(groups(n as u32));
        let scan_buckets_slots = scan_slots(&mut gated, &scan_buckets);
        let scan_pairs_slots = scan_slots(&mut gated, &scan_pairs);
        gated.after_count = Some(gated.templates.len());
        let g_particles_b = gated.slot(groups(n as u32));
        let scan_reverse_slots = scan_slots(&mut gated, &scan_reverse);

        let gated_a = FIXED_SLOTS;
        let gated_b = FIXED_SLOTS + gated.after_count.unwrap_or(0) as u32;
        let gated_end = FIXED_SLOTS + gated.templates.len() as u32;
        let mut args: Vec<[u32; 3]> = vec![groups(pairs as u32), [0, 1, 1]];
        args.extend(std::iter::repeat_n([0, 1, 1], gated.templates.len()));
        args.extend(gated.templates.iter().cloned());
        let control = Control {
            paused: 0,
            building: 0,
            pairs: pairs as u32,
            capacity: capacity as u32,
            needed: 0,
            builds: 0,
            particles: n as u32,
            bucket_mask: buckets as u32 - 1,
            gated_a,
            gated_b,
            gated_end,
            templates: gated_end,
        };

        let mut b = Buffers::default();
        b.create_from(gpu, "control", &[control])?;
        b.create_from(gpu, "rebuild_request", &[0u32])?;
        b.create_from(gpu, "args", &args)?;
        b.create_from(gpu, "scenes", &settings.scenes)?;
        b.create_zeroed::<SceneStatus>(gpu, "status", scenes.len())?;
        b.create_zeroed::<[u32; 2]>(gpu, "trouble", scenes.len())?;
        b.create_from(gpu, "pair_constants", &settings.pair_constants)?;
        b.create_from(gpu, "speed_limit", &settings.speed_limit)?;
        b.create_from(gpu, "particles", &c.particles)?;
        b.create_from(gpu, "pos_grid", &c.pos_grid)?;
        b.create_from(gpu, "pos_off", &c.pos_off)?;
        b.create_from(gpu, "vel", &c.vel)?;
        b.create_from(gpu, "omega", &c.omega)?;
        b.create_from(gpu, "external_force", &c.external_force)?;
        b.create_from(gpu, "built", &c.built)?;
        b.create_zeroed::<[f32; 4]>(gpu, "force", n)?;
        b.create_zeroed::<[f32; 4]>(gpu, "torque", n)?;
        b.create_zeroed::<f32>(gpu, "peak_overlap", n)?;
        b.create_zeroed::<u32>(gpu, "cell_key", n)?;
        b.create_zeroed::<u32>(gpu, "sorted", n)?;
        b.create_zeroed::<u32>(gpu, "bucket_start", buckets + 1)?;
        b.create_zeroed::<u32>(gpu, "bucket_fill", buckets)?;
        b.create_from(gpu, "offsets", &c.offsets)?;
        b.create_zeroed::<u32>(gpu, "new_offsets", n + 1)?;
        b.create_from(gpu, "rev_offsets", &c.rev_offsets)?;
        b.create_zeroed::<u32>(gpu, "rev_fill", n)?;
        // Pair-slot arrays hold `capacity` slots; the host lists fill the start.
        let slots = |v: &[u32]| {
            let mut out = v.to_vec();
            out.resize(capacity, 0);
            out
        };
        let slots4 = |v: &[[f32; 4]]| {
            let mut out = v.to_vec();
            out.resize(capacity, [0.0; 4]);
            out
        };
        b.create_from(gpu, "pair_i", &slots(&c.pair_i))?;
        b.create_from(gpu, "pair_j", &slots(&c.pair_j))?;
        b.create_from(gpu, "rev_slots", &slots(&c.rev_slots))?;
        b.create_from(gpu, "xi", &slots4(&c.xi))?;
        b.create_zeroed::<u32>(gpu, "new_j", capacity)?;
        for name in ["new_xi", "force_on_j", "torque_on_i", "torque_on_j"] {
            b.create_zeroed::<[f32; 4]>(gpu, name, capacity)?;
        }
        b.create_from(gpu, "walls", &settings.walls)?;
        b.create_from(gpu, "wall_slot_wall", &c.wall_slot_wall)?;
        b.create_from(gpu, "wall_xi", &c.wall_xi)?;
        for name in ["wall_force", "wall_moment", "wall_torque"] {
            b.create_zeroed::<[f32; 4]>(gpu, name, c.wall_xi.len())?;
        }
        b.create_from(gpu, "blocks", &settings.blocks)?;
        b.create_zeroed::<[f32; 4]>(gpu, "partial_force", settings.partials)?;
        b.create_zeroed::<[f32; 4]>(gpu, "partial_moment", settings.partials)?;
        b.create_from(gpu, "bond_offsets", &c.bond_offsets)?;
        b.create_from(gpu, "bond_list", &c.bond_list)?;
        b.create_from(gpu, "bonds", &c.bonds)?;
        b.create_from(gpu, "bond_models", &settings.bond_models)?;
        b.create_from(gpu, "bond_axis", &c.bond_axis)?;
        b.create_from(gpu, "bond_shear", &c.bond_shear)?;
        b.create_from(gpu, "bond_torsion", &c.bond_torsion)?;
        b.create_from(gpu, "bond_bending", &c.bond_bending)?;
        b.create_from(gpu, "bond_intact", &c.bond_intact)?;
        b.create_from(gpu, "bond_events", &c.bond_events)?;
        b.create_from(gpu, "bond_evaluated", &c.bond_evaluated)?;
        for name in ["bond_force_on_a", "bond_torque_on_a", "bond_torque_on_b"] {
            b.create_zeroed::<[f32; 4]>(gpu, name, t.bonds)?;
        }
        b.create_zeroed::<BondBreak>(gpu, "bond_break", t.bonds)?;
        b.create_zeroed::<f32>(gpu, "bond_released", t.bonds)?;
        b.create_zeroed::<u32>(gpu, "scan_buckets", scan_buckets.scratch as usize)?;
        b.create_zeroed::<u32>(gpu, "scan_pairs", scan_pairs.scratch as usize)?;
        b.create_zeroed::<u32>(gpu, "scan_reverse", scan_reverse.scratch as usize)?;

        let mut d = Recorder {
            gpu,
            kernels,
            buffers: &b,
            list: Vec::new(),
        };
        let one = Size::Direct([1, 1, 1]);
        let per_particle = Size::Direct(groups(n as u32));
        d.add("neighbours", "check_moved", per_particle)?;
        d.add("neighbours", "plan", one)?;
        d.add("neighbours", "clear_buckets", Size::Indirect(g_buckets))?;
        d.add("neighbours", "cell_hash", Size::Indirect(g_particles_a))?;
        d.scan("bucket_start", "scan_buckets", &scan_buckets, &scan_buckets_slots)?;
        d.add("neighbours", "scatter", Size::Indirect(g_particles_a))?;
        d.add("neighbours", "count_pairs", Size::Indirect(g_particles_a))?;
        d.scan("new_offsets", "scan_pairs", &scan_pairs, &scan_pairs_slots)?;
        d.add("neighbours", "plan_pairs", Size::Direct([1, 1, 1]))?;
        d.add("neighbours", "fill_pairs", Size::Indirect(g_particles_b))?;
        d.add("neighbours", "count_reverse", Size::Indirect(ARGS_PAIRS_BUILD))?;
        d.scan("rev_offsets", "scan_reverse", &scan_reverse, &scan_reverse_slots)?;
        d.add("neighbours", "fill_reverse", Size::Indirect(ARGS_PAIRS_BUILD))?;
        d.add("neighbours", "commit", Size::Indirect(g_particles_b))?;
        d.add("contact", "pairs", Size::Indirect(ARGS_PAIRS_STEP))?;
        if !c.wall_slot_wall.is_empty() {
            d.add(
                "wall",
                "slots",
                Size::Direct(groups(c.wall_slot_wall.len() as u32)),
            )?;
        }
        if t.bonds > 0 {
            d.add("bond", "bonds_step", Size::Direct(groups(t.bonds as u32)))?;
        }
        d.add("integrate", "step", Size::Direct(groups(n as u32)))?;
        if !settings.walls.is_empty() {
            if !settings.blocks.is_empty() {
                d.add(
                    "wall_sum",
                    "sum_blocks",
                    Size::Direct(split_groups(settings.blocks.len() as u32)),
                )?;
            }
            d.add(
                "wall_sum",
                "sum_walls",
                Size::Direct(split_groups(settings.walls.len() as u32)),
            )?;
        }
        d.add("step_end", "finish", Size::Direct(groups(scenes.len() as u32)))?;
        let dispatches = d.list;

        Ok(DeviceState {
            buffers: b,
            spans,
            particles: n,
            bonds: t.bonds,
            builds_seen: 0,
            fingerprints: Vec::new(),
            dispatches,
        })
    }

    /// Sends the small per-advance data (parameters, material tables, walls) and resets the
    /// per-advance progress of every scene.
    /// Scenes marked in `halted` stay stopped (they failed a health check earlier in the advance).
    pub fn send_settings(&self, gpu: &GpuDevice, scenes: &[&Scene], halted: &[bool]) {
        let settings = Settings::new(scenes, &self.spans);
        let b = &self.buffers;
        b.write(gpu, "scenes", &settings.scenes);
        b.write(gpu, "pair_constants", &settings.pair_constants);
        b.write(gpu, "speed_limit", &settings.speed_limit);
        b.write(gpu, "walls", &settings.walls);
        b.write(gpu, "bond_models", &settings.bond_models);
        let status: Vec<SceneStatus> = scenes
            .iter()
            .zip(halted)
            .map(|(s, &h)| SceneStatus {
                started: s.started as u32,
                halted: h as u32,
                ..Default::default()
            })
            .collect();
        b.write(gpu, "status", &status);
        let trouble: Vec<[u32; 2]> = scenes.iter().map(|_| [0, NONE]).collect();
        b.write(gpu, "trouble", &trouble);
    }

    /// Records and submits `steps` steps.
    pub fn run(&self, gpu: &GpuDevice, steps: u64) -> Result<(), SolverError> {
        let args = self.buffers.buffer("args");
        let mut left = steps;
        let mut first = true;
        while left > 0 {
            let now = left.min(STEPS_PER_SUBMIT);
            gpu.checked("recording steps", || {
                let mut encoder = gpu.device.create_command_encoder(&Default::default());
                if first {
                    // Per-advance accumulators start from zero.
                    encoder.clear_buffer(self.buffers.buffer("peak_overlap"), 0, None);
                    encoder.clear_buffer(self.buffers.buffer("bond_released"), 0, None);
                }
                {
                    let mut pass = encoder.begin_compute_pass(&Default::default());
                    for _ in 0..now {
                        for d in &self.dispatches {
                            pass.set_pipeline(&d.pipeline);
                            pass.set_bind_group(0, &d.group, &[]);
                            match d.size {
                                Size::Direct([x, y, z]) => pass.dispatch_workgroups(x, y, z),
                                Size::Indirect(slot) => {
                                    pass.dispatch_workgroups_indirect(args, slot as u64 * 12)
                                }
                            }
                        }
                    }
                }
                gpu.queue.submit([encoder.finish()]);
            })?;
            left -= now;
            first = false;
        }
        Ok(())
    }

    /// Control block, per-scene status and trouble words.
    pub fn read_progress(&self, gpu: &GpuDevice) -> Result<Progress, SolverError> {
        let k = self.spans.len();
        let out = self.buffers.read(
            gpu,
            &[
                ("control", std::mem::size_of::<Control>()),
                ("status", k * std::mem::size_of::<SceneStatus>()),
                ("trouble", k * 8),
            ],
        )?;
        Ok(Progress {
            control: cast::<Control>(&out[0])[0],
            status: cast(&out[1]),
            trouble: cast(&out[2]),
        })
    }

    /// Everything the host scenes need, for `pairs` live pair slots.
    pub fn read_state(&self, gpu: &GpuDevice, pairs: usize) -> Result<Readback, SolverError> {
        let n = self.particles;
        let t = totals(&self.spans);
        let slots = t.wall_slot_base;
        let nb = self.bonds;
        let v = 16;
        let names: Vec<(&str, usize)> = vec![
            ("pos_grid", n * v),
            ("pos_off", n * v),
            ("vel", n * v),
            ("omega", n * v),
            ("force", n * v),
            ("torque", n * v),
            ("built", n * v),
            ("peak_overlap", n * 4),
            ("walls", t.walls * std::mem::size_of::<Wall>()),
            ("wall_xi", slots * v),
            ("wall_force", slots * v),
            ("wall_moment", slots * v),
            ("wall_torque", slots * v),
            ("offsets", (n + 1) * 4),
            ("pair_j", pairs * 4),
            ("xi", pairs * v),
            ("force_on_j", pairs * v),
            ("torque_on_i", pairs * v),
            ("torque_on_j", pairs * v),
            ("rev_offsets", (n + 1) * 4),
            ("rev_slots", pairs * 4),
            ("bond_axis", nb * v),
            ("bond_shear", nb * v),
            ("bond_torsion", nb * v),
            ("bond_bending", nb * v),
            ("bond_intact", nb * 4),
            ("bond_events", nb * 4),
            ("bond_evaluated", nb * 4),
            ("bond_force_on_a", nb * v),
            ("bond_torque_on_a", nb * v),
            ("bond_torque_on_b", nb * v),
            ("bond_break", nb * std::mem::size_of::<BondBreak>()),
            ("bond_released", nb * 4),
        ];
        let mut out = self.buffers.read(gpu, &names)?.into_iter();
        let mut next = || out.next().expect("one result per request");
        Ok(Readback {
            pos_grid: cast(&next()),
            pos_off: cast(&next()),
            vel: cast(&next()),
            omega: cast(&next()),
            force: cast(&next()),
            torque: cast(&next()),
            built: cast(&next()),
            peak_overlap: cast(&next()),
            walls: cast(&next()),
            wall_xi: cast(&next()),
            wall_force: cast(&next()),
            wall_moment: cast(&next()),
            wall_torque: cast(&next()),
            offsets: cast(&next()),
            pair_j: cast(&next()),
            xi: cast(&next()),
            force_on_j: cast(&next()),
            torque_on_i: cast(&next()),
            torque_on_j: cast(&next()),
            rev_offsets: cast(&next()),
            rev_slots: cast(&next()),
            bond_axis: cast(&next()),
            bond_shear: cast(&next()),
            bond_torsion: cast(&next()),
            bond_bending: cast(&next()),
            bond_intact: cast(&next()),
            bond_events: cast(&next()),
            bond_evaluated: cast(&next()),
            bond_force_on_a: cast(&next()),
            bond_torque_on_a: cast(&next()),
            bond_torque_on_b: cast(&next()),
            bond_break: cast(&next()),
            bond_released: cast(&next()),
        })
    }

    /// Bytes this state holds on the device.
    pub fn bytes(&self) -> u64 {
        self.buffers.bytes()
    }
}

/// Gated slots of one scan: (scan_blocks per scanned level, add_offsets per level that gets one).
fn scan_slots(gated: &mut Gated, plan: &ScanPlan) -> (Vec<u32>, Vec<u32>) {
    let levels = &plan.levels[..plan.scanned()];
    let blocks = levels
        .iter()
        .map(|l| gated.slot(split_groups(l.count.div_ceil(SCAN_BLOCK as u64) as u32)))
        .collect();
    let adds = levels
        .iter()
        .take(levels.len() - 1)
        .map(|l| gated.slot(groups(l.count as u32)))
        .collect();
    (blocks, adds)
}

struct Recorder<'a> {
    gpu: &'a GpuDevice,
    kernels: &'a Kernels,
    buffers: &'a Buffers,
    list: Vec<Dispatch>,
}

impl Recorder<'_> {
    fn push(&mut self, kernel: &Kernel, group: wgpu::BindGroup, size: Size) {
        self.list.push(Dispatch {
            pipeline: kernel.pipeline.clone(),
            group,
            size,
        });
    }

    fn add(&mut self, pass: &str, entry: &str, size: Size) -> Result<(), SolverError> {
        let kernel = self.kernels.get(pass, entry);
        let group = kernel.bind(self.gpu, |name| self.buffers.binding(name))?;
        self.push(kernel, group, size);
        Ok(())
    }

    /// The dispatches of one scan of `target` with scratch buffer `scratch`.
    fn scan(
        &mut self,
        target: &str,
        scratch: &str,
        plan: &ScanPlan,
        slots: &(Vec<u32>, Vec<u32>),
    ) -> Result<(), SolverError> {
        let b = self.buffers;
        let range = |level: usize| {
            let l = &plan.levels[level];
            if level == 0 {
                b.range(target, 0, l.count * 4)
            } else {
                b.range(scratch, l.offset * 4, l.count * 4)
            }
        };
        let bind = |kernel: &Kernel, level: usize| {
            kernel.bind(self.gpu, |name| match name {
                "data" => Some(range(level)),
                "sums" => Some(range(level + 1)),
                _ => None,
            })
        };
        let scan_blocks = self.kernels.get("scan", "scan_blocks");
        for level in 0..plan.scanned() {
            let group = bind(scan_blocks, level)?;
            self.push(scan_blocks, group, Size::Indirect(slots.0[level]));
        }
        let add = self.kernels.get("scan", "add_offsets");
        for level in (0..plan.scanned() - 1).rev() {
            let group = bind(add, level)?;
            self.push(add, group, Size::Indirect(slots.1[level]));
        }
        Ok(())
    }
}
