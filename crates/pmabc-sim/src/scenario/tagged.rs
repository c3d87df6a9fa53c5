//! Deserialising `kind`-tagged enums from either a table or a bare variant name.
//!
//! Every enum with data in the scenario schema (and in `pmabc-core`) is internally tagged:
//! `di = { kind = "e_modification", sigma = 10.0 }`. For variants without data that is
//! needlessly heavy, so the schema also accepts the bare name, `di = "off"`, which is read as
//! `{ kind = "off" }`. A bare name of a variant that has fields fails with serde's own
//! "missing field" message.
//!
//! serde ignores `deny_unknown_fields` for the *unit* variants of an internally tagged enum
//! (`{ kind = "off", sigma = 10.0 }` would silently drop `sigma`), so the table form is checked
//! here: every key given must appear when the parsed value is serialised back.

use serde::de::{self, Deserialize, Deserializer, MapAccess, Visitor};
use serde::Serialize;
use std::fmt;
use std::marker::PhantomData;

struct TaggedVisitor<T>(PhantomData<T>);

impl<'de, T: Deserialize<'de> + Serialize> Visitor<'de> for TaggedVisitor<T> {
    type Value = T;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a variant name (string) or an inline table with a `kind` key")
    }

    fn visit_str<E: de::Error>(self, s: &str) -> Result<T, E> {
        let map = de::value::MapDeserializer::<_, E>::new(std::iter::once(("kind", s.to_owned())));
        T::deserialize(map)
    }

    fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<T, A::Error> {
        let table = toml::Table::deserialize(de::value::MapAccessDeserializer::new(map))?;
        let value = T::deserialize(toml::Value::Table(table.clone()))
            .map_err(|e| de::Error::custom(e.message()))?;
        let back = toml::Value::try_from(&value).map_err(de::Error::custom)?;
        let kind = table.get("kind").and_then(|k| k.as_str()).unwrap_or("?");
        for key in table.keys() {
            if back.get(key).is_none() {
                let known: Vec<String> = back
                    .as_table()
                    .map(|t| {
                        t.keys()
                            .filter(|k| *k != "kind")
                            .map(|k| format!("`{k}`"))
                            .collect()
                    })
                    .unwrap_or_default();
                let expected = if known.is_empty() {
                    "no other keys".to_owned()
                } else {
                    known.join(", ")
                };
                return Err(de::Error::custom(format!(
                    "unknown field `{key}` for kind = \"{kind}\", expected {expected}"
                )));
            }
        }
        Ok(value)
    }
}

/// `deserialize_with` for a `kind`-tagged enum field.
pub(crate) fn tagged<'de, D: Deserializer<'de>, T: Deserialize<'de> + Serialize>(
    d: D,
) -> Result<T, D::Error> {
    d.deserialize_any(TaggedVisitor(PhantomData))
}

/// `deserialize_with` for an optional `kind`-tagged enum field (use with `#[serde(default)]`).
pub(crate) fn opt_tagged<'de, D: Deserializer<'de>, T: Deserialize<'de> + Serialize>(
    d: D,
) -> Result<Option<T>, D::Error> {
    tagged(d).map(Some)
}
