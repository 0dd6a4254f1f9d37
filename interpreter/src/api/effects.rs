//! The `effects` option of scenes and rigs (`effects: #{ compliance: #{ stiffness: 2.0e5 } }`)
//! and `effect_names()`. Names, keys and checks come from the solver's registry (effects/mod.rs).

use crate::errors::{script_error, ScriptResult};
use crate::options::{shown, OptionMap};
use dembpm_solver::effects::{effect_entry, Effects, EFFECTS};
use dembpm_solver::model::params::keys;
use rhai::{Array, Dynamic, Engine, Map};

/// Reads an effects map for function `what`: each key an effect name, each value the map of its
/// parameters.
pub fn read_effects(engine: &Engine, what: &str, map: &Map) -> ScriptResult<Effects> {
    let mut effects = Effects::default();
    for (name, value) in map {
        let entry = effect_entry(name).map_err(|_| {
            script_error(format!(
                "{what}: unknown effect `{name}` (known effects: {})",
                EFFECTS.map(|e| e.name).join(", ")
            ))
        })?;
        let params = value.clone().try_cast::<Map>().ok_or_else(|| {
            script_error(format!(
                "{what}: effect `{name}` must be a map of its parameters, e.g. #{{ {}: ... }}, got {}",
                entry.params[0].key,
                shown(engine, value)
            ))
        })?;
        let label = format!("{what} effect `{name}`");
        let o = OptionMap::new(engine, &label, &params, &keys(entry.params))?;
        effects
            .set(name, &o.inputs(entry.params)?)
            .map_err(|e| script_error(format!("{label}: {e}")))?;
    }
    Ok(effects)
}

/// The effects switched on, as the manifest and scripts see them: `#{ name: #{ key: value } }`.
pub fn effects_json(effects: &Effects) -> serde_json::Value {
    let map = effects
        .active()
        .into_iter()
        .map(|(name, values)| {
            let params = values
                .into_iter()
                .map(|(k, v)| (k.to_string(), serde_json::json!(v)))
                .collect::<serde_json::Map<_, _>>();
            (name.to_string(), serde_json::Value::Object(params))
        })
        .collect::<serde_json::Map<_, _>>();
    serde_json::Value::Object(map)
}

/// The registered effect names, in registry order.
pub fn effect_names() -> Array {
    EFFECTS
        .iter()
        .map(|e| Dynamic::from(e.name.to_string()))
        .collect()
}
