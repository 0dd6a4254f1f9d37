//! The one reader of script option maps (`#{ key: value, ... }`).
//!
//! Every constructor and rig reads its options through [`OptionMap`], so an unknown key (usually a
//! typo that would otherwise fall back to a default silently), a missing key, a wrong type or a
//! non-finite number is reported the same way everywhere: the function, the key and the value.
//! Rhai adds the script line. Range checks that the solver owns (Poisson ratio, restitution, …) are
//! left to the solver, whose messages name the key and the value as well.

use crate::api::vec3::Vec3;
use crate::errors::{script_error, OrScript, ScriptResult};
use dembpm_solver::error::{non_negative, positive};
use dembpm_solver::model::params::{Accepts, Input, Inputs, Param};
use dembpm_solver::DVec3;
use rhai::{Array, Dynamic, Engine, Map};
use std::any::Any;

/// A Rhai number (integer or float) as f64.
pub fn as_number(value: &Dynamic) -> Option<f64> {
    value
        .as_float()
        .ok()
        .or_else(|| value.as_int().ok().map(|i| i as f64))
}

/// A script array of numbers as `Vec<f64>`; a bad element is reported by its index.
pub fn numbers(engine: &Engine, what: &str, array: &Array) -> ScriptResult<Vec<f64>> {
    array
        .iter()
        .enumerate()
        .map(|(k, v)| match as_number(v) {
            Some(x) if x.is_finite() => Ok(x),
            _ => Err(script_error(format!(
                "{what}: element {k} must be a finite number, got {}",
                shown(engine, v)
            ))),
        })
        .collect()
}

/// A value as a message shows it: its script type name and its text.
pub fn shown(engine: &Engine, value: &Dynamic) -> String {
    let kind = engine.map_type_name(value.type_name());
    if value.is_string() {
        format!("string {value:?}")
    } else if value.is_unit() {
        "()".to_string()
    } else if value.is_int() || value.is_float() || value.is_bool() {
        format!("{kind} {value}")
    } else {
        with_article(kind)
    }
}

/// `a map`, `an array`: a noun as a sentence says it.
pub fn with_article(noun: &str) -> String {
    match noun.chars().next() {
        Some('a' | 'e' | 'i' | 'o' | 'u') => format!("an {noun}"),
        _ => format!("a {noun}"),
    }
}

/// An option map being read by function `what`.
pub struct OptionMap<'a> {
    engine: &'a Engine,
    what: &'a str,
    map: &'a Map,
}

impl<'a> OptionMap<'a> {
    /// Rejects keys outside `known` before anything is read.
    pub fn new(engine: &'a Engine, what: &'a str, map: &'a Map, known: &[&str]) -> ScriptResult<Self> {
        if let Some(key) = map.keys().find(|k| !known.contains(&k.as_str())) {
            return Err(script_error(format!(
                "{what}: unknown key `{key}` (known keys: {})",
                known.join(", ")
            )));
        }
        Ok(OptionMap { engine, what, map })
    }

    /// The function reading the map.
    pub fn what(&self) -> &str {
        self.what
    }

    /// The value of `key`; a key set to `()` counts as absent, so `args.x ?? ()`-style values work.
    fn get(&self, key: &str) -> Option<&'a Dynamic> {
        self.map.get(key).filter(|v| !v.is_unit())
    }

    pub fn has(&self, key: &str) -> bool {
        self.get(key).is_some()
    }

    fn missing(&self, key: &str) -> Box<rhai::EvalAltResult> {
        script_error(format!("{}: missing key `{key}`", self.what))
    }

    fn wrong(&self, key: &str, expected: &str, value: &Dynamic) -> Box<rhai::EvalAltResult> {
        script_error(format!(
            "{}: `{key}` must be {expected}, got {}",
            self.what,
            shown(self.engine, value)
        ))
    }

    fn optional<T>(
        &self,
        key: &str,
        read: impl FnOnce(&Dynamic) -> ScriptResult<T>,
    ) -> ScriptResult<Option<T>> {
        self.get(key).map(read).transpose()
    }

    fn required<T>(&self, key: &str, read: impl FnOnce(&Dynamic) -> ScriptResult<T>) -> ScriptResult<T> {
        self.optional(key, read)?.ok_or_else(|| self.missing(key))
    }

    fn read_number(&self, key: &str, value: &Dynamic) -> ScriptResult<f64> {
        match as_number(value) {
            Some(x) if x.is_finite() => Ok(x),
            Some(x) => Err(script_error(format!(
                "{}: `{key}` = {x}: must be a finite number",
                self.what
            ))),
            None => Err(self.wrong(key, "a number", value)),
        }
    }

    pub fn number(&self, key: &str) -> ScriptResult<f64> {
        self.required(key, |v| self.read_number(key, v))
    }

    pub fn number_or(&self, key: &str, default: f64) -> ScriptResult<f64> {
        Ok(self
            .optional(key, |v| self.read_number(key, v))?
            .unwrap_or(default))
    }

    pub fn positive(&self, key: &str) -> ScriptResult<f64> {
        positive(key, self.number(key)?).or_script()
    }

    pub fn positive_or(&self, key: &str, default: f64) -> ScriptResult<f64> {
        positive(key, self.number_or(key, default)?).or_script()
    }

    pub fn non_negative_or(&self, key: &str, default: f64) -> ScriptResult<f64> {
        non_negative(key, self.number_or(key, default)?).or_script()
    }

    /// A positive number, or nothing when the key is absent.
    pub fn positive_opt(&self, key: &str) -> ScriptResult<Option<f64>> {
        self.optional(key, |v| positive(key, self.read_number(key, v)?).or_script())
    }

    fn read_count(&self, key: &str, value: &Dynamic) -> ScriptResult<u64> {
        match value.as_int() {
            Ok(i) if i >= 0 => Ok(i as u64),
            _ => Err(self.wrong(key, "a whole number >= 0", value)),
        }
    }

    /// A whole number ≥ 0 (indices, seeds, counts).
    pub fn count(&self, key: &str) -> ScriptResult<u64> {
        self.required(key, |v| self.read_count(key, v))
    }

    pub fn count_or(&self, key: &str, default: u64) -> ScriptResult<u64> {
        Ok(self
            .optional(key, |v| self.read_count(key, v))?
            .unwrap_or(default))
    }

    pub fn flag_or(&self, key: &str, default: bool) -> ScriptResult<bool> {
        let read = |v: &Dynamic| v.as_bool().map_err(|_| self.wrong(key, "true or false", v));
        Ok(self.optional(key, read)?.unwrap_or(default))
    }

    fn read_text(&self, key: &str, value: &Dynamic) -> ScriptResult<String> {
        value
            .clone()
            .into_string()
            .map_err(|_| self.wrong(key, "a string", value))
    }

    pub fn text(&self, key: &str) -> ScriptResult<String> {
        self.required(key, |v| self.read_text(key, v))
    }

    pub fn text_opt(&self, key: &str) -> ScriptResult<Option<String>> {
        self.optional(key, |v| self.read_text(key, v))
    }

    fn read_vec3(&self, key: &str, value: &Dynamic) -> ScriptResult<DVec3> {
        match value.clone().try_cast::<Vec3>() {
            Some(v) if v.0.is_finite() => Ok(v.0),
            Some(v) => Err(script_error(format!(
                "{}: `{key}` = {}: must be finite",
                self.what, v.0
            ))),
            None => Err(self.wrong(key, "a vec3", value)),
        }
    }

    pub fn vec3(&self, key: &str) -> ScriptResult<DVec3> {
        self.required(key, |v| self.read_vec3(key, v))
    }

    pub fn vec3_or(&self, key: &str, default: DVec3) -> ScriptResult<DVec3> {
        Ok(self.optional(key, |v| self.read_vec3(key, v))?.unwrap_or(default))
    }

    fn read_object<T: Any + Clone>(&self, key: &str, kind: &str, value: &Dynamic) -> ScriptResult<T> {
        value
            .clone()
            .try_cast::<T>()
            .ok_or_else(|| self.wrong(key, kind, value))
    }

    /// A value of a registered type, e.g. a material; `kind` names it in messages.
    pub fn object<T: Any + Clone>(&self, key: &str, kind: &str) -> ScriptResult<T> {
        self.required(key, |v| self.read_object(key, kind, v))
    }

    pub fn object_opt<T: Any + Clone>(&self, key: &str, kind: &str) -> ScriptResult<Option<T>> {
        self.optional(key, |v| self.read_object(key, kind, v))
    }

    /// A nested option map, e.g. a gap window `#{ min, max }`.
    pub fn map_opt(&self, key: &str) -> ScriptResult<Option<Map>> {
        self.optional(key, |v| self.read_object::<Map>(key, "a map", v))
    }

    /// A number, `()` for "none", or the default when the key is absent.
    pub fn number_or_none(&self, key: &str, default: Option<f64>) -> ScriptResult<Option<f64>> {
        match self.map.get(key) {
            None => Ok(default),
            Some(v) if v.is_unit() => Ok(None),
            Some(v) => self.read_number(key, v).map(Some),
        }
    }

    /// The values of a model's parameters as given (numbers and flags, by key), for the solver's
    /// registry to check and default: `params` is the model's own list, so no key is kept here.
    pub fn inputs(&self, params: &[Param]) -> ScriptResult<Inputs> {
        let mut given = Inputs::new();
        for p in params {
            let Some(v) = self.get(p.key) else { continue };
            let input = if let Ok(b) = v.as_bool() {
                Input::Flag(b)
            } else if let Some(x) = as_number(v) {
                Input::Number(x)
            } else if p.accepts == Accepts::Flag {
                return Err(self.wrong(p.key, "true or false", v));
            } else {
                return Err(self.wrong(p.key, "a number", v));
            };
            given.insert(p.key.to_string(), input);
        }
        Ok(given)
    }

    pub fn engine(&self) -> &'a Engine {
        self.engine
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn map(pairs: &[(&str, Dynamic)]) -> Map {
        pairs.iter().map(|(k, v)| ((*k).into(), v.clone())).collect()
    }

    fn message<T>(r: ScriptResult<T>) -> String {
        match r {
            Ok(_) => panic!("expected an error"),
            Err(e) => e.to_string(),
        }
    }

    #[test]
    fn unknown_keys_are_named_with_the_known_ones() {
        let engine = Engine::new_raw();
        let m = map(&[("densty", Dynamic::from(1.0))]);
        let text = message(OptionMap::new(&engine, "material", &m, &["density", "youngs"]));
        assert!(text.contains("material: unknown key `densty`"), "{text}");
        assert!(text.contains("density, youngs"), "{text}");
    }

    #[test]
    fn numbers_accept_integers_and_reject_nan_and_strings() {
        let engine = Engine::new_raw();
        let m = map(&[
            ("a", Dynamic::from(3_i64)),
            ("b", Dynamic::from(f64::NAN)),
            ("c", Dynamic::from("x")),
            ("d", Dynamic::from(-1.0)),
        ]);
        let o = OptionMap::new(&engine, "f", &m, &["a", "b", "c", "d", "e"]).unwrap();
        assert_eq!(o.number("a").unwrap(), 3.0);
        assert!(message(o.number("b")).contains("`b` = NaN"));
        assert!(message(o.number("c")).contains("`c` must be a number, got string \"x\""));
        assert!(message(o.positive("d")).contains("`d`: -1"));
        assert!(message(o.number("e")).contains("missing key `e`"));
        assert_eq!(o.number_or("e", 2.0).unwrap(), 2.0);
    }

    #[test]
    fn unit_means_absent_except_where_it_means_none() {
        let engine = Engine::new_raw();
        let m = map(&[("a", Dynamic::UNIT)]);
        let o = OptionMap::new(&engine, "f", &m, &["a"]).unwrap();
        assert_eq!(o.number_or("a", 5.0).unwrap(), 5.0);
        assert_eq!(o.number_or_none("a", Some(1.0)).unwrap(), None);
    }

    #[test]
    fn arrays_report_the_bad_index() {
        let engine = Engine::new_raw();
        let a: Array = vec![Dynamic::from(1.0), Dynamic::from(2_i64), Dynamic::from(true)];
        let text = message(numbers(&engine, "curve", &a));
        assert!(
            text.contains("element 2 must be a finite number, got bool true"),
            "{text}"
        );
    }
}
