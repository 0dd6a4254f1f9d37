//! The device copy of a batch of scenes: its buffers, and the dispatches of one step in the CPU's
//! stage order (neighbours → contacts → bonds → gather + kick + drift → wall sums → servo, wall
//! motion, step count). Steps are recorded many at a time into one command buffer; nothing comes
//! back to the host until `write_back`.
//!
//! Arrays larger than one binding are never bound whole (pack.rs, `Plan`): each chunk of particles
//! has its own slot buffer, and the bond arrays are bound per dispatch as a window — the bonds of
//! one chunk for the contacts and the gather, a run of bonds for the bond pass. The kernels that
//! touch them run once per chunk, with the chunk's parameters in a small binding of their own.

use super::buffers::{Bound, Buffers};
use super::device::GpuDevice;
use super::kernels::{groups, split_groups, Kernel, Kernels};
use super::layout::{
    from_v3, Bond, BondChunk, BondHistory, BondOut, Chunk, Control, Position, SceneStatus, Wall,
};
use super::pack::{
    bond_columns, chunk_bond_list, chunk_lists, log_breaks, totals, unpack_bonds, unpack_particles,
    unpack_walls, DeviceBonds, DeviceParticles, Limits, ListBuilder, ParticleColumns, Plan, Settings, Span,
};
use super::scan::ScanPlan;
use super::shader::{NONE, SCAN_BLOCK};
use super::{timed, AdvanceTimes};
use crate::error::SolverError;
use crate::scene::{BondLaw, Scene, Unsynced};
use std::mem::size_of;
use std::time::Instant;

/// Steps recorded into one command buffer before it is submitted.
const STEPS_PER_SUBMIT: u64 = 64;
/// Bonds packed, uploaded and read back at a time, to bound the host's staging copies.
const BOND_BATCH: usize = 1 << 20;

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
#[derive(Default)]
struct Gated {
    templates: Vec<[u32; 3]>,
}

impl Gated {
    fn slot(&mut self, groups: [u32; 3]) -> u32 {
        self.templates.push(groups);
        self.templates.len() as u32 - 1
    }
}

/// Where the device got to: the list builds and pauses, each scene's steps and halt, and each
/// scene's health flags with the first particle that raised one.
pub struct Progress {
    pub control: Control,
    pub status: Vec<SceneStatus>,
    pub trouble: Vec<[u32; 2]>,
    /// Live slots of each chunk.
    pub chunk_slots: Vec<u32>,
}

pub struct DeviceState {
    pub buffers: Buffers,
    pub spans: Vec<Span>,
    pub plan: Plan,
    pub particles: usize,
    /// List builds the device had made when last read (Control::builds counts all of them).
    pub builds_seen: u32,
    /// Fingerprints of the host scenes this state was made from or last written back to.
    pub fingerprints: Vec<u64>,
    /// Stride of the per-dispatch parameters in their uniform buffers.
    param_stride: u64,
    dispatches: Vec<Dispatch>,
}

fn slot_buffer(c: usize) -> String {
    format!("slots.{c}")
}

/// The δ_max beside chunk c's slots.
fn overlap_buffer(c: usize) -> String {
    format!("overlaps.{c}")
}

impl DeviceState {
    /// Uploads `scenes` (contact lists valid, bond index built), cut into chunks within `limits`.
    pub fn new(
        gpu: &GpuDevice,
        kernels: &Kernels,
        scenes: &[&Scene],
        spans: Vec<Span>,
        limits: &Limits,
    ) -> Result<Self, SolverError> {
        let plan = super::pack::plan(scenes, &spans, limits)?;
        let settings = Settings::new(scenes, &spans, &plan);
        let t = totals(&spans);
        let n = t.particles;
        let chunks = plan.chunks.len();
        let buckets = n.next_power_of_two().max(1024);
        let align = (gpu.limits.min_storage_buffer_offset_alignment as u64 / 4).max(1);
        let scan_buckets = ScanPlan::new(buckets as u64 + 1, align);
        let scan_counts = ScanPlan::new(n as u64 + 1, align);

        let mut gated = Gated::default();
        let g_buckets = gated.slot(groups(buckets as u32 + 1));
        let g_particles = gated.slot(groups(n as u32));
        let scan_buckets_slots = scan_slots(&mut gated, &scan_buckets);
        let scan_counts_slots = scan_slots(&mut gated, &scan_counts);
        let gated_b = gated.templates.len() as u32;
        let g_chunks: Vec<u32> = plan.chunks.iter().map(|c| gated.slot(groups(c.count))).collect();
        let gated_end = gated.templates.len() as u32;
        let mut args: Vec<[u32; 3]> = vec![[0, 1, 1]; gated.templates.len()];
        args.extend(gated.templates.iter().cloned());
        let control = Control {
            particles: n as u32,
            chunks: chunks as u32,
            bucket_mask: buckets as u32 - 1,
            gated_a: 0,
            gated_b,
            gated_end,
            templates: gated_end,
            ..Control::default()
        };

        let mut b = Buffers::default();
        let w = Bound::Whole;
        b.create_from(gpu, "control", &[control], w)?;
        b.create_from(gpu, "rebuild_request", &[0u32], w)?;
        b.create_from(gpu, "args", &args, w)?;
        b.create_from(gpu, "scenes", &settings.scenes, w)?;
        b.create_zeroed::<SceneStatus>(gpu, "status", scenes.len(), w)?;
        b.create_zeroed::<[u32; 2]>(gpu, "trouble", scenes.len(), w)?;
        b.create_from(gpu, "pair_constants", &settings.pair_constants, w)?;
        b.create_from(gpu, "speed_limit", &settings.speed_limit, w)?;
        b.create_from(gpu, "walls", &settings.walls, w)?;
        b.create_from(gpu, "bond_models", &settings.bond_models, w)?;
        b.create_from(gpu, "blocks", &plan.blocks, w)?;
        b.create_zeroed::<[f32; 4]>(gpu, "partial_force", plan.partial_count, w)?;
        b.create_zeroed::<[f32; 4]>(gpu, "partial_moment", plan.partial_count, w)?;
        {
            let c = ParticleColumns::new(scenes, &spans);
            b.create_from(gpu, "particles", &c.particles, w)?;
            b.create_from(gpu, "pos", &c.pos, w)?;
            b.create_from(gpu, "vel", &c.vel, w)?;
            b.create_from(gpu, "omega", &c.omega, w)?;
            b.create_from(gpu, "built", &c.built, w)?;
            b.create_from(gpu, "external_force", &c.external_force, w)?;
        }
        b.create_zeroed::<[f32; 3]>(gpu, "force", n, w)?;
        b.create_zeroed::<[f32; 3]>(gpu, "torque", n, w)?;
        b.create_zeroed::<f32>(gpu, "peak_overlap", n, w)?;
        b.create_zeroed::<u32>(gpu, "sorted", n, w)?;
        b.create_zeroed::<u32>(gpu, "bucket_start", buckets + 1, w)?;
        b.create_zeroed::<u32>(gpu, "new_offsets", n + 1, w)?;
        b.create_zeroed::<u32>(gpu, "scan_buckets", scan_buckets.scratch as usize, w)?;
        b.create_zeroed::<u32>(gpu, "scan_counts", scan_counts.scratch as usize, w)?;

        // Per chunk: its slots and CSR, its run of the bond list.
        let mut offsets = Vec::with_capacity(n + chunks);
        let mut bond_offsets = Vec::with_capacity(n + chunks);
        let list_len = plan
            .lists
            .iter()
            .map(|&(start, len)| start + len.max(1))
            .max()
            .unwrap_or(1);
        b.create_zeroed::<u32>(gpu, "bond_list", list_len, Bound::Windows)?;
        for (c, ch) in plan.chunks.iter().enumerate() {
            let lists = chunk_lists(scenes, &spans, ch);
            let name = slot_buffer(c);
            b.create_zeroed::<[u32; 4]>(gpu, &name, ch.capacity as usize, w)?;
            b.write(gpu, &name, &lists.slots);
            let name = overlap_buffer(c);
            b.create_zeroed::<f32>(gpu, &name, ch.capacity as usize, w)?;
            b.write(gpu, &name, &lists.overlaps);
            offsets.extend(lists.offsets);
            let (list, csr) = chunk_bond_list(scenes, &spans, ch);
            b.write_at(gpu, "bond_list", plan.lists[c].0 as u64 * 4, &list);
            bond_offsets.extend(csr);
        }
        b.create_from(gpu, "offsets", &offsets, w)?;
        b.create_from(gpu, "bond_offsets", &bond_offsets, w)?;
        b.create_zeroed::<[u32; 4]>(gpu, "slot_scratch", plan.max_capacity(), w)?;
        b.create_zeroed::<f32>(gpu, "overlap_scratch", plan.max_capacity(), w)?;
        b.create_from(gpu, "chunk_table", &plan.chunks, w)?;
        b.create_from(gpu, "chunk_slots", &plan.live, w)?;

        // Bonds, in batches so the host never holds all of them packed at once.
        let nb = t.bonds;
        b.create_zeroed::<Bond>(gpu, "bonds", nb, Bound::Windows)?;
        b.create_zeroed::<BondHistory>(gpu, "bond_history", nb, Bound::Windows)?;
        b.create_zeroed::<BondOut>(gpu, "bond_out", nb, Bound::Windows)?;
        b.create_zeroed::<f32>(gpu, "bond_released", nb, Bound::Windows)?;
        b.create_zeroed::<u32>(gpu, "bond_breaks", scenes.len(), w)?;
        for first in (0..nb).step_by(BOND_BATCH) {
            let (bonds, history) = bond_columns(scenes, &spans, first..(first + BOND_BATCH).min(nb));
            b.write_at(gpu, "bonds", (first * size_of::<Bond>()) as u64, &bonds);
            b.write_at(
                gpu,
                "bond_history",
                (first * size_of::<BondHistory>()) as u64,
                &history,
            );
        }

        // Per-dispatch parameters, each at an offset the adapter accepts for a binding.
        let param_stride =
            (gpu.limits.min_storage_buffer_offset_alignment as u64).max(size_of::<Chunk>() as u64);
        let padded = |items: Vec<&[u8]>| {
            let mut out = vec![0u8; items.len().max(1) * param_stride as usize];
            for (k, item) in items.iter().enumerate() {
                out[k * param_stride as usize..][..item.len()].copy_from_slice(item);
            }
            out
        };
        b.create_from(
            gpu,
            "chunk_params",
            &padded(plan.chunks.iter().map(bytemuck::bytes_of).collect()),
            w,
        )?;
        b.create_from(
            gpu,
            "bond_chunk_params",
            &padded(plan.bond_chunks.iter().map(bytemuck::bytes_of).collect()),
            w,
        )?;

        let mut state = DeviceState {
            buffers: b,
            spans,
            plan,
            particles: n,
            builds_seen: 0,
            fingerprints: Vec::new(),
            param_stride,
            dispatches: Vec::new(),
        };
        let slots = Slots {
            buckets: g_buckets,
            particles: g_particles,
            scan_buckets: scan_buckets_slots,
            scan_counts: scan_counts_slots,
            chunks: g_chunks,
        };
        state.dispatches = state.record(gpu, kernels, &scan_buckets, &scan_counts, &slots, scenes.len())?;
        Ok(state)
    }

    /// The binding of `name` for chunk `c`: its slot buffer, its parameters, its bond window or
    /// its run of the bond list; None for whole arrays.
    fn chunk_binding(&self, c: usize, name: &str) -> Option<wgpu::BindingResource<'_>> {
        let b = &self.buffers;
        let ch = &self.plan.chunks[c];
        let window = |elem: usize| {
            let count = self.plan.windows[c].max(1) as u64;
            b.range(name, ch.bond_window as u64 * elem as u64, count * elem as u64)
        };
        match name {
            "slots" => b.binding(&slot_buffer(c)),
            "overlaps" => b.binding(&overlap_buffer(c)),
            "chunk" => Some(b.range(
                "chunk_params",
                c as u64 * self.param_stride,
                size_of::<Chunk>() as u64,
            )),
            "bond_list" => {
                let (start, len) = self.plan.lists[c];
                Some(b.range(name, start as u64 * 4, len.max(1) as u64 * 4))
            }
            "bonds" => Some(window(size_of::<Bond>())),
            "bond_history" => Some(window(size_of::<BondHistory>())),
            "bond_out" => Some(window(size_of::<BondOut>())),
            _ => None,
        }
    }

    /// The binding of `name` for bond chunk `c`: its run of the bond arrays or its parameters.
    fn bond_chunk_binding(&self, c: usize, name: &str) -> Option<wgpu::BindingResource<'_>> {
        let b = &self.buffers;
        let bc = &self.plan.bond_chunks[c];
        let run = |elem: usize| b.range(name, bc.first as u64 * elem as u64, bc.count as u64 * elem as u64);
        match name {
            "bond_chunk" => Some(b.range(
                "bond_chunk_params",
                c as u64 * self.param_stride,
                size_of::<BondChunk>() as u64,
            )),
            "bonds" => Some(run(size_of::<Bond>())),
            "bond_history" => Some(run(size_of::<BondHistory>())),
            "bond_out" => Some(run(size_of::<BondOut>())),
            "bond_released" => Some(run(size_of::<f32>())),
            _ => None,
        }
    }

    fn record(
        &self,
        gpu: &GpuDevice,
        kernels: &Kernels,
        scan_buckets: &ScanPlan,
        scan_counts: &ScanPlan,
        slots: &Slots,
        scenes: usize,
    ) -> Result<Vec<Dispatch>, SolverError> {
        let n = self.particles as u32;
        let mut d = Recorder {
            gpu,
            kernels,
            buffers: &self.buffers,
            list: Vec::new(),
        };
        let whole = |_: &str| None;
        let one = || Size::Direct([1, 1, 1]);
        d.add("neighbours", "check_moved", Size::Direct(groups(n)), whole)?;
        d.add("neighbours", "plan", one(), whole)?;
        d.add(
            "neighbours",
            "clear_buckets",
            Size::Indirect(slots.buckets),
            whole,
        )?;
        d.add("neighbours", "cell_hash", Size::Indirect(slots.particles), whole)?;
        d.scan("bucket_start", "scan_buckets", scan_buckets, &slots.scan_buckets)?;
        d.add("neighbours", "scatter", Size::Indirect(slots.particles), whole)?;
        d.add("neighbours", "count", Size::Indirect(slots.particles), whole)?;
        d.scan("new_offsets", "scan_counts", scan_counts, &slots.scan_counts)?;
        d.add("neighbours", "plan_slots", one(), whole)?;
        for (c, &g) in slots.chunks.iter().enumerate() {
            d.add("neighbours", "fill", Size::Indirect(g), |name| {
                self.chunk_binding(c, name)
            })?;
            d.add("neighbours", "commit", Size::Indirect(g), |name| {
                self.chunk_binding(c, name)
            })?;
        }
        for (c, ch) in self.plan.chunks.iter().enumerate() {
            d.add("contact", "contacts", Size::Direct(groups(ch.count)), |name| {
                self.chunk_binding(c, name)
            })?;
        }
        for c in 0..self.plan.bond_chunks.len() {
            let count = self.plan.bond_chunks[c].count;
            d.add("bond", "bonds_step", Size::Direct(groups(count)), |name| {
                self.bond_chunk_binding(c, name)
            })?;
        }
        for (c, ch) in self.plan.chunks.iter().enumerate() {
            d.add("integrate", "step", Size::Direct(groups(ch.count)), |name| {
                self.chunk_binding(c, name)
            })?;
        }
        if self.plan.partials.iter().any(|&(_, count)| count > 0) {
            for (c, ch) in self.plan.chunks.iter().enumerate() {
                if ch.block_count > 0 {
                    let size = Size::Direct(split_groups(ch.block_count));
                    d.add("wall_sum", "sum_blocks", size, |name| self.chunk_binding(c, name))?;
                }
            }
        }
        if !self.plan.partials.is_empty() {
            let size = Size::Direct(split_groups(self.plan.partials.len() as u32));
            d.add("wall_sum", "sum_walls", size, whole)?;
        }
        d.add("step_end", "finish", Size::Direct(groups(scenes as u32)), whole)?;
        Ok(d.list)
    }

    /// Sends the small per-advance data (parameters, material tables, walls) and resets the
    /// per-advance progress of every scene.
    /// Scenes marked in `halted` stay stopped (they failed a health check earlier in the advance).
    pub fn send_settings(&self, gpu: &GpuDevice, scenes: &[&Scene], halted: &[bool]) {
        let settings = Settings::new(scenes, &self.spans, &self.plan);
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
                // Lean advances (GpuBackend::advance_lean) keep this below u32::MAX.
                before: s.unsynced.map_or(0, |u| (s.steps - u.steps) as u32),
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
                    encoder.clear_buffer(self.buffers.buffer("bond_breaks"), 0, None);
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

    /// Control block, per-scene status and trouble words, per-chunk slot counts.
    pub fn read_progress(&self, gpu: &GpuDevice) -> Result<Progress, SolverError> {
        let b = &self.buffers;
        let k = self.spans.len();
        Ok(Progress {
            control: b.read::<Control>(gpu, "control", 0, 1)?[0],
            status: b.read(gpu, "status", 0, k)?,
            trouble: b.read(gpu, "trouble", 0, k)?,
            chunk_slots: b.read(gpu, "chunk_slots", 0, self.plan.chunks.len())?,
        })
    }

    /// Writes the walls into the host scenes not marked in `skip`, as every advance does first.
    /// False when one is not finite: a lean advance then reads the whole state back for the
    /// host's health check.
    pub fn read_walls(
        &self,
        gpu: &GpuDevice,
        scenes: &mut [Scene],
        skip: &[bool],
        times: &mut AdvanceTimes,
    ) -> Result<bool, SolverError> {
        let walls = timed(&mut times.read, || {
            self.buffers
                .read::<Wall>(gpu, "walls", 0, totals(&self.spans).walls)
        })?;
        timed(&mut times.convert, || {
            for (k, (scene, span)) in scenes.iter_mut().zip(&self.spans).enumerate() {
                if !skip[k] {
                    unpack_walls(scene, span, &walls[span.wall_base..span.wall_base + span.walls]);
                }
            }
        });
        Ok(walls.iter().all(Wall::is_finite))
    }

    /// The rest of a lean advance's read-back, for the scenes not marked in `skip`: the bonds
    /// broken and the micro-crack energy released in this advance, and the kinetic energy from the
    /// velocities. Particles, contacts and bonds stay on the device; `Scene::unsynced` records
    /// what the host lacks until `write_back`.
    pub fn read_tallies(
        &self,
        gpu: &GpuDevice,
        scenes: &mut [Scene],
        skip: &[bool],
        times: &mut AdvanceTimes,
    ) -> Result<(), SolverError> {
        let b = &self.buffers;
        let breaks = timed(&mut times.read, || {
            b.read::<u32>(gpu, "bond_breaks", 0, self.spans.len())
        })?;
        for (k, (scene, span)) in scenes.iter_mut().zip(&self.spans).enumerate() {
            if skip[k] {
                continue;
            }
            let r = span.particle_base..span.particle_base + span.particles;
            let [vel, omega] = timed(&mut times.read, || -> Result<_, SolverError> {
                Ok([
                    b.read::<[f32; 3]>(gpu, "vel", r.start, r.len())?,
                    b.read::<[f32; 3]>(gpu, "omega", r.start, r.len())?,
                ])
            })?;
            let kinetic_energy = timed(&mut times.convert, || {
                let at = |i: usize| (from_v3(vel[i]), from_v3(omega[i]));
                scene.particles.kinetic_energy_at(at)
            });
            let (time, steps) = (scene.time, scene.steps);
            let u = scene.unsynced.get_or_insert(Unsynced {
                time,
                steps,
                breaks: 0,
                kinetic_energy,
            });
            u.breaks += breaks[k] as u64;
            u.kinetic_energy = kinetic_energy;
            // Only micro-cracking bonds release energy without breaking.
            let cracking = scene
                .bond_models
                .iter()
                .any(|m| matches!(m.law, BondLaw::Microcracking(_)));
            for first in (0..span.bonds).step_by(BOND_BATCH).filter(|_| cracking) {
                let len = BOND_BATCH.min(span.bonds - first);
                let released: Vec<f32> = timed(&mut times.read, || {
                    b.read(gpu, "bond_released", span.bond_base + first, len)
                })?;
                // Summed in bond order, as `write_back` sums it.
                timed(&mut times.convert, || {
                    let e = &mut scene.bonds.microcrack_energy;
                    released.iter().for_each(|&r| *e += r as f64);
                });
            }
        }
        // Counted now: a later write_back must not add this advance's energy again.
        gpu.checked("clearing the released energy", || {
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            encoder.clear_buffer(b.buffer("bond_released"), 0, None);
            gpu.queue.submit([encoder.finish()]);
        })
    }

    /// Writes the device state into the host scenes, except those marked in `skip`: particles,
    /// contact lists in the CPU's format, and bonds with the breaks since the last write-back
    /// logged. `live` holds each chunk's slot count. `times` gains the seconds spent reading and
    /// converting.
    pub fn write_back(
        &self,
        gpu: &GpuDevice,
        scenes: &mut [Scene],
        skip: &[bool],
        live: &[u32],
        times: &mut AdvanceTimes,
    ) -> Result<(), SolverError> {
        let b = &self.buffers;
        let n = self.particles;
        let v3 = |name: &str| b.read::<[f32; 3]>(gpu, name, 0, n);
        let (pos, peak, [vel, omega, force, torque, built]) =
            timed(&mut times.read, || -> Result<_, SolverError> {
                Ok((
                    b.read::<Position>(gpu, "pos", 0, n)?,
                    b.read::<f32>(gpu, "peak_overlap", 0, n)?,
                    [
                        v3("vel")?,
                        v3("omega")?,
                        v3("force")?,
                        v3("torque")?,
                        v3("built")?,
                    ],
                ))
            })?;
        timed(&mut times.convert, || {
            for (k, (scene, span)) in scenes.iter_mut().zip(&self.spans).enumerate() {
                if skip[k] {
                    continue;
                }
                let r = span.particle_base..span.particle_base + span.particles;
                let d = DeviceParticles {
                    pos: &pos[r.clone()],
                    vel: &vel[r.clone()],
                    omega: &omega[r.clone()],
                    force: &force[r.clone()],
                    torque: &torque[r.clone()],
                    built: &built[r.clone()],
                    peak_overlap: &peak[r],
                };
                unpack_particles(scene, span, &d);
            }
        });
        drop((pos, vel, omega, force, torque, built, peak));

        let offsets: Vec<u32> = timed(&mut times.read, || {
            b.read(gpu, "offsets", 0, n + self.plan.chunks.len())
        })?;
        let mut lists: Vec<ListBuilder> = self.spans.iter().map(|s| ListBuilder::new(s.particles)).collect();
        let mut scene_of = 0;
        for (c, ch) in self.plan.chunks.iter().enumerate() {
            let (slots, overlaps): (Vec<[u32; 4]>, Vec<f32>) =
                timed(&mut times.read, || -> Result<_, SolverError> {
                    let live = live[c] as usize;
                    Ok((
                        b.read(gpu, &slot_buffer(c), 0, live)?,
                        b.read(gpu, &overlap_buffer(c), 0, live)?,
                    ))
                })?;
            let start = Instant::now();
            for local in 0..ch.count as usize {
                let g = ch.first as usize + local;
                while g >= self.spans[scene_of].particle_base + self.spans[scene_of].particles {
                    scene_of += 1;
                }
                if skip[scene_of] {
                    continue;
                }
                let at = ch.csr as usize + local;
                let span = &self.spans[scene_of];
                let own = offsets[at] as usize..offsets[at + 1] as usize;
                lists[scene_of].push(span, g - span.particle_base, &slots[own.clone()], &overlaps[own]);
            }
            times.convert += start.elapsed().as_secs_f64();
        }
        timed(&mut times.convert, || {
            for (k, (scene, list)) in scenes.iter_mut().zip(lists).enumerate() {
                if skip[k] {
                    continue;
                }
                let c = &mut scene.contacts;
                (c.pairs, c.walls) = list.finish(self.spans[k].particles);
                c.valid = true;
            }
        });

        let mut breaks: Vec<Vec<_>> = vec![Vec::new(); scenes.len()];
        for (k, (scene, span)) in scenes.iter_mut().zip(&self.spans).enumerate() {
            if skip[k] {
                continue;
            }
            for first in (0..span.bonds).step_by(BOND_BATCH) {
                let local = first..(first + BOND_BATCH).min(span.bonds);
                let (g, len) = (span.bond_base + first, local.len());
                let (bonds, history, out, released) =
                    timed(&mut times.read, || -> Result<_, SolverError> {
                        Ok((
                            b.read(gpu, "bonds", g, len)?,
                            b.read(gpu, "bond_history", g, len)?,
                            b.read(gpu, "bond_out", g, len)?,
                            b.read(gpu, "bond_released", g, len)?,
                        ))
                    })?;
                let d = DeviceBonds {
                    bonds: &bonds,
                    history: &history,
                    out: &out,
                    released: &released,
                };
                timed(&mut times.convert, || {
                    unpack_bonds(scene, span, local, &d, &mut breaks[k])
                });
            }
        }
        timed(&mut times.convert, || {
            for (k, (scene, list)) in scenes.iter_mut().zip(breaks).enumerate() {
                if !skip[k] {
                    log_breaks(scene, list);
                    scene.unsynced = None;
                }
            }
        });
        Ok(())
    }

    /// Bytes this state holds on the device.
    pub fn bytes(&self) -> u64 {
        self.buffers.bytes()
    }
}

/// The gated indirect slots of the list build.
struct Slots {
    buckets: u32,
    particles: u32,
    scan_buckets: (Vec<u32>, Vec<u32>),
    scan_counts: (Vec<u32>, Vec<u32>),
    /// Per chunk: fill and commit.
    chunks: Vec<u32>,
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

impl<'a> Recorder<'a> {
    fn push(&mut self, kernel: &Kernel, group: wgpu::BindGroup, size: Size) {
        self.list.push(Dispatch {
            pipeline: kernel.pipeline.clone(),
            group,
            size,
        });
    }

    /// One dispatch of `pass::entry`; `special` binds what is particular to it, the rest are the
    /// whole buffers of the same names.
    fn add<'b>(
        &mut self,
        pass: &str,
        entry: &str,
        size: Size,
        special: impl Fn(&str) -> Option<wgpu::BindingResource<'b>>,
    ) -> Result<(), SolverError>
    where
        'a: 'b,
    {
        let kernel = self.kernels.get(pass, entry);
        let buffers = self.buffers;
        let group = kernel.bind(self.gpu, |name| special(name).or_else(|| buffers.binding(name)))?;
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
