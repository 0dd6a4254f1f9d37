//! Two-body impact scenes and the probe that measures an impact: contact start and end, largest
//! overlap and force, and the velocities after separation.

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::{Interaction, Material, ParticleId, Scene, WallId, WallShape};
use dembpm_solver::{DVec3, SolverError};

/// A material of validation.md; the tests' inputs are valid, so a rejection is a test failure.
pub fn material(name: &str, density: f64, youngs: f64, poisson: f64) -> Material {
    Material::new(name, density, youngs, poisson).expect("valid test material")
}

/// A rigid wall material: E = ∞, so its compliance drops out of E* and G* (validation.md: a rigid
/// plane gives E* = E/(1−ν²), G* = G/(2−ν) of the sphere alone).
pub fn rigid(name: &str) -> Material {
    material(name, 7850.0, f64::INFINITY, 0.3)
}

pub fn interaction(restitution: f64, sliding: f64, rolling: f64) -> Interaction {
    Interaction::new(restitution, sliding, rolling).expect("valid test interaction")
}

/// Initial state of one sphere.
#[derive(Copy, Clone, Debug)]
pub struct Body {
    pub position: DVec3,
    pub radius: f64,
    pub velocity: DVec3,
    pub angular_velocity: DVec3,
}

impl Body {
    pub fn at(position: DVec3, radius: f64) -> Self {
        Body {
            position,
            radius,
            velocity: DVec3::ZERO,
            angular_velocity: DVec3::ZERO,
        }
    }

    pub fn moving(mut self, velocity: DVec3) -> Self {
        self.velocity = velocity;
        self
    }

    pub fn spinning(mut self, angular_velocity: DVec3) -> Self {
        self.angular_velocity = angular_velocity;
        self
    }
}

fn add_body(scene: &mut Scene, body: &Body, material: &Material) -> ParticleId {
    let m = scene.add_material(material.clone());
    let id = scene
        .add_sphere(body.position, body.radius, m)
        .expect("valid test sphere");
    scene.particles.velocity[id.index()] = body.velocity;
    scene.particles.angular_velocity[id.index()] = body.angular_velocity;
    id
}

/// Two spheres (of materials `a` and `b`, which may be the same) with interaction `inter`, no
/// gravity, time step `dt`.
pub fn sphere_pair(a: &Material, b: &Material, inter: Interaction, bodies: [Body; 2], dt: f64) -> Scene {
    let mut scene = Scene::new();
    let ia = add_body(&mut scene, &bodies[0], a);
    let ib = add_body(&mut scene, &bodies[1], b);
    let (ma, mb) = (
        scene.particles.material[ia.index()],
        scene.particles.material[ib.index()],
    );
    for (x, y) in [(ma, ma), (ma, mb), (mb, mb)] {
        scene.set_interaction(x, y, inter).expect("materials exist");
    }
    scene.options.dt = Some(dt);
    scene
}

/// One sphere and an infinite plate through the origin with unit normal `normal` facing it.
pub fn sphere_on_plate(
    particle: &Material,
    wall: &Material,
    inter: Interaction,
    body: Body,
    normal: DVec3,
    dt: f64,
) -> Scene {
    let mut scene = Scene::new();
    let ip = add_body(&mut scene, &body, particle);
    let mw = scene.add_material(wall.clone());
    let mp = scene.particles.material[ip.index()];
    scene.set_interaction(mp, mp, inter).expect("materials exist");
    scene.set_interaction(mp, mw, inter).expect("materials exist");
    scene
        .add_wall(
            WallShape::Plate {
                point: DVec3::ZERO,
                normal,
                radius: None,
            },
            mw,
        )
        .expect("valid plate");
    scene.options.dt = Some(dt);
    scene
}

/// Overlap r_i + r_j − |x_j − x_i| of two particles at the scene's current positions.
pub fn pair_overlap(i: ParticleId, j: ParticleId) -> impl Fn(&Scene) -> f64 {
    move |s: &Scene| {
        let p = &s.particles;
        p.radius[i.index()] + p.radius[j.index()] - (p.position[j.index()] - p.position[i.index()]).length()
    }
}

/// Overlap r − (x − point)·normal of a particle with a plate.
pub fn plate_overlap(i: ParticleId, w: WallId) -> impl Fn(&Scene) -> f64 {
    move |s: &Scene| match s.walls[w.index()].shape {
        WallShape::Plate { point, normal, .. } => {
            s.particles.radius[i.index()] - (s.particles.position[i.index()] - point).dot(normal)
        }
        WallShape::Cylinder { .. } => panic!("plate_overlap needs a plate"),
    }
}

/// Magnitude of the total force on a particle in the last step.
pub fn particle_force(i: ParticleId) -> impl Fn(&Scene) -> f64 {
    move |s: &Scene| s.particles.force[i.index()].length()
}

/// Compressive normal force on a plate in the last step.
pub fn plate_normal_force(w: WallId) -> impl Fn(&Scene) -> f64 {
    move |s: &Scene| s.walls[w.index()].normal_force()
}

/// What one impact did.
#[derive(Clone, Debug)]
pub struct Impact {
    pub dt: f64,
    /// Time the free approach reaches zero overlap (interpolated on the free-flight line).
    pub t_start: f64,
    /// Time the free rebound line crosses zero overlap (extrapolated back from after separation).
    pub t_end: f64,
    /// Peak overlap, refined by a parabola through the three samples around the largest one.
    pub max_overlap: f64,
    /// Peak force, refined the same way.
    pub max_force: f64,
    /// Steps whose positions overlapped.
    pub contact_steps: u64,
    /// Velocities and spins of every particle a few steps after separation: leap-frog velocities
    /// live at half steps, but once no force acts they are constant, so these are the rebound.
    pub velocity: Vec<DVec3>,
    pub angular_velocity: Vec<DVec3>,
}

impl Impact {
    /// Contact duration t_end − t_start.
    pub fn duration(&self) -> f64 {
        self.t_end - self.t_start
    }
}

/// Steps taken after separation before the rebound velocities are read.
const SETTLE_STEPS: usize = 3;

/// Peak of sampled values: the largest sample, refined by the vertex of the parabola through it
/// and its two neighbours (samples are one step apart). Removes the sampling error of a step
/// grid, so what is left is the integration error.
pub fn peak(y: &[f64]) -> f64 {
    let (k, &b) = y.iter().enumerate().fold(
        (0, &f64::NEG_INFINITY),
        |acc, (k, v)| if *v > *acc.1 { (k, v) } else { acc },
    );
    if k == 0 || k + 1 == y.len() {
        return b;
    }
    let (a, c) = (y[k - 1], y[k + 1]);
    let den = a - 2.0 * b + c;
    if den < 0.0 {
        b - (c - a) * (c - a) / (8.0 * den)
    } else {
        b
    }
}

/// Zero of the straight line through (t0, y0) and (t1, y1).
fn line_zero((t0, y0): (f64, f64), (t1, y1): (f64, f64)) -> f64 {
    t0 - y0 * (t1 - t0) / (y1 - y0)
}

/// Runs `scene` one step at a time through one impact. `overlap` is evaluated on the positions a
/// step starts from, `force` after the step (the force computed from those positions);
/// `each_step` sees the scene after every step. The scene must start with a gap of at least two
/// steps of travel. Fails if the contact has not ended after `max_steps`.
pub fn run_impact(
    backend: &CpuBackend,
    scene: &mut Scene,
    overlap: impl Fn(&Scene) -> f64,
    force: impl Fn(&Scene) -> f64,
    each_step: impl FnMut(&Scene),
    max_steps: u64,
) -> Result<Impact, SolverError> {
    run_impact_with(
        |s| backend.advance(s, 1),
        scene,
        overlap,
        force,
        each_step,
        max_steps,
    )
}

/// `run_impact` with any way of advancing the scene by one step (the GPU backend, for one).
pub fn run_impact_with(
    mut step: impl FnMut(&mut Scene) -> Result<(), SolverError>,
    scene: &mut Scene,
    overlap: impl Fn(&Scene) -> f64,
    force: impl Fn(&Scene) -> f64,
    mut each_step: impl FnMut(&Scene),
    max_steps: u64,
) -> Result<Impact, SolverError> {
    let dt = scene.dt()?;
    let mut approach: Vec<(f64, f64)> = Vec::new();
    let mut overlaps = Vec::new();
    let mut forces = Vec::new();
    let mut after: Vec<(f64, f64)> = Vec::new();
    for _ in 0..max_steps {
        let (t, d) = (scene.time, overlap(scene));
        step(scene)?;
        let f = force(scene);
        each_step(scene);
        if overlaps.is_empty() && d <= 0.0 {
            approach.push((t, d));
        } else if after.is_empty() && d > 0.0 {
            overlaps.push(d);
            forces.push(f);
        } else {
            assert!(
                d <= 0.0,
                "the bodies touched again after separating at t = {t:e} s"
            );
            assert_eq!(f, 0.0, "a force acts after separation at t = {t:e} s");
            after.push((t, d));
            if after.len() > SETTLE_STEPS {
                assert!(
                    approach.len() >= 2,
                    "start the impact with a gap of at least two steps of travel"
                );
                let n = approach.len();
                return Ok(Impact {
                    dt,
                    t_start: line_zero(approach[n - 2], approach[n - 1]),
                    t_end: line_zero(after[0], after[1]),
                    max_overlap: peak(&overlaps),
                    max_force: peak(&forces),
                    contact_steps: overlaps.len() as u64,
                    velocity: scene.particles.velocity.clone(),
                    angular_velocity: scene.particles.angular_velocity.clone(),
                });
            }
        }
    }
    panic!("the impact did not end within {max_steps} steps");
}
