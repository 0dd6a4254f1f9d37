//! Walls: `s.add_plate(#{...})`, `s.add_cylinder(#{...})` and wall handles, with prescribed
//! velocity or a force servo.

use super::material::MaterialValue;
use super::scene::SceneRef;
use super::vec3::Vec3;
use crate::errors::{script_error, OrScript, ScriptResult};
use crate::options::OptionMap;
use dembpm_solver::scene::{Wall, WallMotion, WallShape};
use dembpm_solver::DVec3;
use rhai::{CustomType, Map, NativeCallContext, TypeBuilder};

#[derive(Clone)]
pub struct WallHandle {
    scene: SceneRef,
    index: usize,
}

impl WallHandle {
    fn get<T>(&self, read: impl FnOnce(&Wall) -> T) -> T {
        read(&self.scene.read().scene.walls[self.index])
    }
}

fn set_velocity(w: &mut WallHandle, v: Vec3) -> ScriptResult<()> {
    if !v.0.is_finite() {
        return Err(script_error(format!(
            "wall: `velocity` = {}: must be finite",
            v.0
        )));
    }
    let mut st = w.scene.write();
    let wall = &mut st.scene.walls[w.index];
    // Prescribing a velocity ends a servo: the two are alternatives.
    wall.motion = WallMotion::Prescribed;
    wall.velocity = v.0;
    Ok(())
}

fn servo(ctx: NativeCallContext, w: &mut WallHandle, opts: Map) -> ScriptResult<()> {
    let o = OptionMap::new(ctx.engine(), "servo", &opts, &["force", "gain", "max_speed"])?;
    let motion = WallMotion::Servo {
        target: o.number("force")?,
        gain: o.positive("gain")?,
        max_speed: o.positive("max_speed")?,
    };
    let mut st = w.scene.write();
    let wall = &mut st.scene.walls[w.index];
    if !matches!(wall.shape, WallShape::Plate { .. }) {
        return Err(script_error(
            "servo: only a plate can hold a force (this wall is a cylinder)",
        ));
    }
    wall.motion = motion;
    Ok(())
}

fn text(w: &mut WallHandle) -> String {
    let kind = w.get(|wall| match wall.shape {
        WallShape::Plate { .. } => "plate",
        WallShape::Cylinder { .. } => "cylinder",
    });
    format!("{kind} {}", w.index)
}

impl CustomType for WallHandle {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("wall")
            .on_print(text)
            .on_debug(text)
            .with_get_set(
                "velocity",
                |w: &mut WallHandle| Vec3(w.get(|x| x.velocity)),
                set_velocity,
            )
            .with_get("force", |w: &mut WallHandle| Vec3(w.get(|x| x.force)))
            .with_get("normal_force", |w: &mut WallHandle| w.get(|x| x.normal_force()))
            .with_get("position", |w: &mut WallHandle| {
                Vec3(w.get(|x| x.reference_point()))
            })
            .with_get("displacement", |w: &mut WallHandle| {
                Vec3(w.get(|x| x.displacement))
            })
            .with_fn("servo", servo);
    }
}

/// Adds the wall with its material and optional starting velocity, and returns its handle.
fn add(
    s: &SceneRef,
    shape: WallShape,
    material: &MaterialValue,
    velocity: DVec3,
) -> ScriptResult<WallHandle> {
    let mut st = s.write();
    let id = st.material_id(&material.0)?;
    let w = st.scene.add_wall(shape, id).or_script()?;
    st.scene.walls[w.index()].velocity = velocity;
    Ok(WallHandle {
        scene: s.clone(),
        index: w.index(),
    })
}

pub fn add_plate(ctx: NativeCallContext, s: &mut SceneRef, opts: Map) -> ScriptResult<WallHandle> {
    let known = ["point", "normal", "material", "radius", "velocity"];
    let o = OptionMap::new(ctx.engine(), "add_plate", &opts, &known)?;
    let radius = o.positive_opt("radius")?;
    let shape = WallShape::Plate {
        point: o.vec3("point")?,
        normal: o.vec3("normal")?,
        radius,
    };
    let material = o.object::<MaterialValue>("material", "a material")?;
    add(s, shape, &material, o.vec3_or("velocity", DVec3::ZERO)?)
}

pub fn add_cylinder(ctx: NativeCallContext, s: &mut SceneRef, opts: Map) -> ScriptResult<WallHandle> {
    let known = ["base", "axis", "radius", "height", "material", "velocity"];
    let o = OptionMap::new(ctx.engine(), "add_cylinder", &opts, &known)?;
    let shape = WallShape::Cylinder {
        base: o.vec3("base")?,
        axis: o.vec3("axis")?,
        radius: o.number("radius")?,
        height: o.number("height")?,
    };
    let material = o.object::<MaterialValue>("material", "a material")?;
    add(s, shape, &material, o.vec3_or("velocity", DVec3::ZERO)?)
}
