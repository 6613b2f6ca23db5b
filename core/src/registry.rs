//! The plugin registry: every model registers itself by name, and a case file selects it.
//!
//! Two registrations sit side by side in each plugin file:
//!
//! - `#[typetag::serde(name = "dem_exact")]` on the `impl` of the kind's config trait: the
//!   serde side, so that `type = "dem_exact"` in a case file deserializes into that config
//!   and a resolved case can be written back;
//! - `dusty_core::register_plugin!(CollisionDetector, "dem_exact", "one-line summary")`: an
//!   [`inventory`] record, so that `dusty plugins` can list what exists, lookup errors can
//!   name the known plugins and the nearest one, and duplicates are found at start-up.
//!
//! A test (`tests/registry.rs`) pins the exact set of names per kind and checks that every
//! record has its typetag twin. Registrations are linked only into binaries that name the
//! plugin crate in code (`use dusty_plugins as _;`), as with any inventory-based registry.

use serde::de::value::{
    MapAccessDeserializer, MapDeserializer, StrDeserializer, StringDeserializer,
};
use serde::de::{self, DeserializeSeed, Error as _, IntoDeserializer, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::BTreeMap;
use std::fmt;
use std::marker::PhantomData;

pub use inventory;

/// The kinds of plugin, one per trait of [`crate::plugin`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Kind {
    /// [`crate::plugin::DomainConfig`]: the simulation box and its boundaries.
    Domain,
    /// [`crate::plugin::GasFieldConfig`]: the carrying gas.
    GasField,
    /// [`crate::plugin::DragLawConfig`]: drag coefficient of a sphere.
    DragLaw,
    /// [`crate::plugin::HeatLawConfig`]: Nusselt number of a sphere.
    HeatLaw,
    /// [`crate::plugin::IntegratorConfig`]: advances particles over a step.
    Integrator,
    /// [`crate::plugin::CollisionDetectorConfig`]: finds and orders collisions.
    CollisionDetector,
    /// [`crate::plugin::NormalSamplerConfig`]: collision normal of a DSMC pair.
    NormalSampler,
    /// [`crate::plugin::CrossSectionConfig`]: the rate coefficient sigma g of a DSMC pair.
    CrossSection,
    /// [`crate::plugin::CollisionModelConfig`]: post-collision state of a pair.
    CollisionModel,
    /// [`crate::plugin::RestitutionLawConfig`]: restitution coefficient of an impact.
    RestitutionLaw,
    /// [`crate::plugin::ObstacleConfig`]: the body in the stream.
    Obstacle,
    /// [`crate::plugin::WallModelConfig`]: what a hit on the body does.
    WallModel,
    /// [`crate::plugin::DiagnosticConfig`]: what is measured and written.
    Diagnostic,
}

impl Kind {
    /// Every kind, in the order `dusty plugins` prints them.
    pub const ALL: [Kind; 13] = [
        Kind::Domain,
        Kind::GasField,
        Kind::DragLaw,
        Kind::HeatLaw,
        Kind::Integrator,
        Kind::CollisionDetector,
        Kind::NormalSampler,
        Kind::CrossSection,
        Kind::CollisionModel,
        Kind::RestitutionLaw,
        Kind::Obstacle,
        Kind::WallModel,
        Kind::Diagnostic,
    ];

    /// The kind in words, as error messages say it ("collision detector").
    pub fn label(self) -> &'static str {
        match self {
            Kind::Domain => "domain",
            Kind::GasField => "gas field",
            Kind::DragLaw => "drag law",
            Kind::HeatLaw => "heat law",
            Kind::Integrator => "integrator",
            Kind::CollisionDetector => "collision detector",
            Kind::NormalSampler => "normal sampler",
            Kind::CrossSection => "cross-section",
            Kind::CollisionModel => "collision model",
            Kind::RestitutionLaw => "restitution law",
            Kind::Obstacle => "obstacle",
            Kind::WallModel => "wall model",
            Kind::Diagnostic => "diagnostic",
        }
    }
}

impl fmt::Display for Kind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// The inventory record of one plugin.
#[derive(Debug)]
pub struct PluginInfo {
    /// Its kind.
    pub kind: Kind,
    /// The name a case file uses (`type = "..."`).
    pub name: &'static str,
    /// One line saying what it does.
    pub summary: &'static str,
    /// The Rust module that registered it.
    pub module: &'static str,
}

inventory::collect!(PluginInfo);

/// Registers a plugin's inventory record: `register_plugin!(Kind, "name", "summary")`.
/// Put it beside the `#[typetag::serde(name = "name")]` impl of the kind's config trait.
#[macro_export]
macro_rules! register_plugin {
    ($kind:ident, $name:literal, $summary:literal) => {
        $crate::registry::inventory::submit! {
            $crate::registry::PluginInfo {
                kind: $crate::registry::Kind::$kind,
                name: $name,
                summary: $summary,
                module: module_path!(),
            }
        }
    };
}

/// Sort key: `none` first, then by name.
fn order(name: &str) -> (bool, &str) {
    (name != "none", name)
}

/// Every registered plugin, grouped by kind in [`Kind::ALL`] order, `none` first in a
/// kind and the rest by name.
pub fn plugins() -> Vec<&'static PluginInfo> {
    let mut v: Vec<&'static PluginInfo> = inventory::iter::<PluginInfo>.into_iter().collect();
    v.sort_by(|a, b| (a.kind, order(a.name)).cmp(&(b.kind, order(b.name))));
    v
}

/// The registered names of one kind, in listing order.
pub fn names(kind: Kind) -> Vec<&'static str> {
    plugins()
        .into_iter()
        .filter(|p| p.kind == kind)
        .map(|p| p.name)
        .collect()
}

/// Checks the registry at start-up: a name registered twice for one kind is an error
/// naming both modules.
pub fn check() -> Result<(), String> {
    let mut seen: BTreeMap<(Kind, &str), &PluginInfo> = BTreeMap::new();
    let mut errors = Vec::new();
    for p in inventory::iter::<PluginInfo> {
        if let Some(first) = seen.insert((p.kind, p.name), p) {
            errors.push(format!(
                "the {} name `{}` is registered twice: by {} and by {}",
                p.kind, p.name, first.module, p.module
            ));
        }
    }
    if errors.is_empty() {
        Ok(())
    } else {
        errors.sort();
        Err(errors.join("\n"))
    }
}

/// The message for an unknown name: `unknown collision detector `dsmc_ntcc`; did you mean
/// `dsmc_ntc`? known: none, dem_exact, dem_probe, dsmc_ntc`. The loader inserts the file
/// and line before the first `;`.
pub fn unknown_message(kind: Kind, name: &str) -> String {
    let known = names(kind);
    let near = crate::math::nearest(name, known.iter().copied())
        .map(|n| format!("did you mean `{n}`? "))
        .unwrap_or_default();
    let list = if known.is_empty() {
        "none are registered (is the plugin crate linked?)".to_string()
    } else {
        known.join(", ")
    };
    format!("unknown {kind} `{name}`; {near}known: {list}")
}

/// Implemented by each kind's config trait object (`dyn GasFieldConfig`, ...), to tie it
/// to its [`Kind`].
pub trait PluginConfig {
    /// The kind.
    const KIND: Kind;
}

/// A plugin selected by name in a case file: a table with a `type` key and the plugin's
/// own parameters. Deserialization goes through typetag; an unknown name becomes
/// [`unknown_message`]. A plain string `"name"` is accepted for a plugin whose
/// parameters all have defaults.
pub struct Plugin<T: ?Sized>(pub Box<T>);

impl<T: ?Sized> std::ops::Deref for Plugin<T> {
    type Target = T;
    fn deref(&self) -> &T {
        &self.0
    }
}

impl<T: ?Sized + fmt::Debug> fmt::Debug for Plugin<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        self.0.fmt(f)
    }
}

impl<T: ?Sized> Serialize for Plugin<T>
where
    Box<T>: Serialize,
{
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        self.0.serialize(s)
    }
}

impl<'de, T: ?Sized + PluginConfig> Deserialize<'de> for Plugin<T>
where
    for<'a> Box<T>: Deserialize<'a>,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(PluginVisitor::<T>(PhantomData))
    }
}

struct PluginVisitor<T: ?Sized>(PhantomData<fn() -> Box<T>>);

impl<'de, T: ?Sized + PluginConfig> Visitor<'de> for PluginVisitor<T>
where
    for<'a> Box<T>: Deserialize<'a>,
{
    type Value = Plugin<T>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "a {} (a table with `type = \"...\"`, or a name)",
            T::KIND
        )
    }

    fn visit_str<E: de::Error>(self, name: &str) -> Result<Self::Value, E> {
        check_name::<E>(T::KIND, name)?;
        let map = MapDeserializer::<_, E>::new(std::iter::once(("type", name)));
        Box::<T>::deserialize(map)
            .map(Plugin)
            .map_err(|e| rewrite(T::KIND, name, e))
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
        let first: Option<String> = map.next_key()?;
        match first.as_deref() {
            Some("type") => {
                let name: String = map.next_value().map_err(|_: A::Error| {
                    A::Error::custom(format!("`type` of a {} must be a name", T::KIND))
                })?;
                check_name::<A::Error>(T::KIND, &name)?;
                let rest = Prepend {
                    name: Some(name.clone()),
                    key_given: false,
                    map,
                };
                Box::<T>::deserialize(MapAccessDeserializer::new(rest))
                    .map(Plugin)
                    .map_err(|e| rewrite(T::KIND, &name, e))
            }
            None => Err(A::Error::custom(missing_type(T::KIND))),
            Some(other) => {
                // `type` is not the first key (the case loader puts it first; other
                // sources may not): collect the table and go the slow way.
                crate::input::plugin_from_unordered_map(other, map)
            }
        }
    }
}

/// A map that yields `type = name` first, then the rest of `map`: typetag then reads the
/// tag first and deserializes the plugin's own keys straight from the file, so that
/// errors keep their position.
struct Prepend<A> {
    name: Option<String>,
    key_given: bool,
    map: A,
}

impl<'de, A: MapAccess<'de>> MapAccess<'de> for Prepend<A> {
    type Error = A::Error;

    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, A::Error> {
        if self.name.is_some() && !self.key_given {
            self.key_given = true;
            let key: StrDeserializer<'_, A::Error> = "type".into_deserializer();
            return seed.deserialize(key).map(Some);
        }
        self.map.next_key_seed(seed)
    }

    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, A::Error> {
        if let Some(name) = self.name.take() {
            let v: StringDeserializer<A::Error> = name.into_deserializer();
            return seed.deserialize(v);
        }
        self.map.next_value_seed(seed)
    }
}

pub(crate) fn missing_type(kind: Kind) -> String {
    format!(
        "missing key `type`; choose a {kind}: {}",
        names(kind).join(", ")
    )
}

pub(crate) fn check_name<E: de::Error>(kind: Kind, name: &str) -> Result<(), E> {
    if names(kind).contains(&name) {
        Ok(())
    } else {
        Err(E::custom(unknown_message(kind, name)))
    }
}

/// Rewrites serde's messages about a plugin's own keys so that they name the plugin; other
/// errors pass unchanged (and keep their position in the file).
fn rewrite<E: de::Error>(kind: Kind, name: &str, e: E) -> E {
    let full = e.to_string();
    let (msg, rel) = crate::input::split_key_lines(&full);
    if rel.is_none() && (msg.starts_with("unknown field `") || msg.starts_with("missing field `")) {
        E::custom(plugin_message(kind, name, &msg))
    } else {
        e
    }
}

/// Rewrites serde's messages about a plugin's own keys so that they name the plugin.
pub(crate) fn plugin_message(kind: Kind, name: &str, msg: &str) -> String {
    let whose = format!("{kind} `{name}`");
    if let Some(rest) = msg.strip_prefix("unknown field `") {
        let (key, tail) = rest.split_once('`').unwrap_or((rest, ""));
        let allowed = allowed_list(tail);
        return format!("unknown key `{key}` for {whose}; allowed keys: {allowed}");
    }
    if let Some(rest) = msg.strip_prefix("missing field `") {
        let key = rest.split('`').next().unwrap_or(rest);
        return format!("missing key `{key}` for {whose}");
    }
    msg.to_string()
}

/// Turns serde's ", expected one of `a`, `b`" into "a, b".
pub(crate) fn allowed_list(tail: &str) -> String {
    if tail.contains("there are no fields") {
        return "none (this plugin takes no parameters)".into();
    }
    let list: Vec<&str> = tail
        .split('`')
        .enumerate()
        .filter(|(i, _)| i % 2 == 1)
        .map(|(_, s)| s)
        .collect();
    list.join(", ")
}
