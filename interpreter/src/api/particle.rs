//! Spheres: `s.add_sphere(#{...})` and particle handles `s.particle(i)`, whose properties read
//! and write the scene's particle columns.

use super::material::MaterialValue;
use super::scene::SceneRef;
use super::vec3::Vec3;
use crate::errors::{script_error, OrScript, ScriptResult};
use crate::options::OptionMap;
use dembpm_solver::DVec3;
use rhai::{CustomType, Map, NativeCallContext, TypeBuilder, INT};

#[derive(Clone)]
pub struct ParticleHandle {
    scene: SceneRef,
    index: usize,
}

impl ParticleHandle {
    fn get<T>(&self, column: impl FnOnce(&dembpm_solver::scene::Particles) -> &Vec<T>) -> T
    where
        T: Copy,
    {
        column(&self.scene.read().scene.particles)[self.index]
    }

    fn set<T>(&self, value: T, column: impl FnOnce(&mut dembpm_solver::scene::Particles) -> &mut Vec<T>) {
        column(&mut self.scene.write().scene.particles)[self.index] = value;
    }
}

fn finite(key: &str, v: Vec3) -> ScriptResult<DVec3> {
    if v.0.is_finite() {
        Ok(v.0)
    } else {
        Err(script_error(format!(
            "particle: `{key}` = {}: must be finite",
            v.0
        )))
    }
}

impl CustomType for ParticleHandle {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("particle")
            .on_print(|p: &mut ParticleHandle| format!("particle {}", p.index))
            .on_debug(|p: &mut ParticleHandle| format!("particle {}", p.index))
            .with_get("index", |p: &mut ParticleHandle| p.index as INT)
            .with_get("radius", |p: &mut ParticleHandle| p.get(|c| &c.radius))
            .with_get("mass", |p: &mut ParticleHandle| p.get(|c| &c.mass))
            .with_get("force", |p: &mut ParticleHandle| Vec3(p.get(|c| &c.force)))
            .with_get("torque", |p: &mut ParticleHandle| Vec3(p.get(|c| &c.torque)))
            .with_get_set(
                "position",
                |p: &mut ParticleHandle| Vec3(p.get(|c| &c.position)),
                |p: &mut ParticleHandle, v: Vec3| -> ScriptResult<()> {
                    p.set(finite("position", v)?, |c| &mut c.position);
                    Ok(())
                },
            )
            .with_get_set(
                "velocity",
                |p: &mut ParticleHandle| Vec3(p.get(|c| &c.velocity)),
                |p: &mut ParticleHandle, v: Vec3| -> ScriptResult<()> {
                    p.set(finite("velocity", v)?, |c| &mut c.velocity);
                    Ok(())
                },
            )
            .with_get_set(
                "angular_velocity",
                |p: &mut ParticleHandle| Vec3(p.get(|c| &c.angular_velocity)),
                |p: &mut ParticleHandle, v: Vec3| -> ScriptResult<()> {
                    p.set(finite("angular_velocity", v)?, |c| &mut c.angular_velocity);
                    Ok(())
                },
            )
            .with_get_set(
                "external_force",
                |p: &mut ParticleHandle| Vec3(p.get(|c| &c.external_force)),
                |p: &mut ParticleHandle, v: Vec3| -> ScriptResult<()> {
                    p.set(finite("external_force", v)?, |c| &mut c.external_force);
                    Ok(())
                },
            )
            .with_get_set(
                "fixed",
                |p: &mut ParticleHandle| p.get(|c| &c.fixed),
                |p: &mut ParticleHandle, fixed: bool| p.set(fixed, |c| &mut c.fixed),
            );
    }
}

pub fn add_sphere(ctx: NativeCallContext, s: &mut SceneRef, opts: Map) -> ScriptResult<INT> {
    let known = [
        "position",
        "radius",
        "material",
        "velocity",
        "angular_velocity",
        "fixed",
        "external_force",
    ];
    let o = OptionMap::new(ctx.engine(), "add_sphere", &opts, &known)?;
    // Everything is read before the scene changes, so a bad option adds nothing.
    let material = o.object::<MaterialValue>("material", "a material")?;
    let (position, radius) = (o.vec3("position")?, o.number("radius")?);
    let velocity = o.vec3_or("velocity", DVec3::ZERO)?;
    let angular_velocity = o.vec3_or("angular_velocity", DVec3::ZERO)?;
    let external_force = o.vec3_or("external_force", DVec3::ZERO)?;
    let fixed = o.flag_or("fixed", false)?;
    let mut st = s.write();
    let id = st.material_id(&material.0)?;
    let k = st.scene.add_sphere(position, radius, id).or_script()?.index();
    let p = &mut st.scene.particles;
    p.velocity[k] = velocity;
    p.angular_velocity[k] = angular_velocity;
    p.external_force[k] = external_force;
    p.fixed[k] = fixed;
    Ok(k as INT)
}

pub fn particle(s: &mut SceneRef, index: INT) -> ScriptResult<ParticleHandle> {
    let count = s.read().scene.particles.len();
    match usize::try_from(index) {
        Ok(k) if k < count => Ok(ParticleHandle {
            scene: s.clone(),
            index: k,
        }),
        _ => Err(script_error(format!(
            "particle: no particle {index} (the scene has {count})"
        ))),
    }
}
