//! Plugin selections from TOML values: a bare name or a table with `type`, for defaults
//! of the case file, for tests and for tables whose `type` is not their first key. The
//! TOML side of [`Plugin`]; the registry itself (`crate::registry`) knows only serde.

use crate::registry::{Plugin, PluginConfig, check_name, missing_type, plugin_message};
use serde::Deserialize;
use serde::de::{Error as _, MapAccess};

impl<T: ?Sized + PluginConfig> Plugin<T>
where
    for<'de> Box<T>: Deserialize<'de>,
{
    /// The plugin from a TOML value: a table with `type`, or a bare name.
    pub fn from_value(v: toml::Value) -> Result<Self, String> {
        let table = match v {
            toml::Value::String(name) => {
                let mut t = toml::Table::new();
                t.insert("type".into(), toml::Value::String(name));
                t
            }
            toml::Value::Table(t) => t,
            other => {
                return Err(format!(
                    "expected a {} (a table with `type = \"...\"`, or a name), found {}",
                    T::KIND,
                    other.type_str()
                ));
            }
        };
        let name = match table.get("type") {
            Some(toml::Value::String(s)) => s.clone(),
            Some(other) => {
                return Err(format!(
                    "`type` of a {} must be a name, found {}",
                    T::KIND,
                    other.type_str()
                ));
            }
            None => return Err(missing_type(T::KIND)),
        };
        check_name::<toml::de::Error>(T::KIND, &name).map_err(|e| e.message().to_string())?;
        Box::<T>::deserialize(table)
            .map(Plugin)
            .map_err(|e| plugin_message(T::KIND, &name, e.message()))
    }

    /// The plugin named `name` with all its defaults (for defaults of the case file).
    pub fn default_named(name: &str) -> Result<Self, String> {
        Self::from_value(toml::Value::String(name.to_string()))
    }
}

/// A plugin table read from `map` whose first key, `first`, is not `type`: the table is
/// collected whole, then read as [`Plugin::from_value`] does (errors then lose their
/// position in the file; the case loader puts `type` first, so only other sources come
/// here).
pub(crate) fn plugin_from_unordered_map<'de, T, A>(
    first: &str,
    mut map: A,
) -> Result<Plugin<T>, A::Error>
where
    T: ?Sized + PluginConfig,
    for<'a> Box<T>: Deserialize<'a>,
    A: MapAccess<'de>,
{
    let mut t = toml::Table::new();
    t.insert(first.to_string(), map.next_value::<toml::Value>()?);
    while let Some((k, v)) = map.next_entry::<String, toml::Value>()? {
        t.insert(k, v);
    }
    Plugin::from_value(toml::Value::Table(t)).map_err(A::Error::custom)
}
