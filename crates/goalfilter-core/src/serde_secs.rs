//! `Duration`s in configuration files as seconds (a float), for `#[serde(with = ...)]`: the
//! field is renamed with an `_s` suffix so the unit is in the key.

use std::time::Duration;

use serde::{Deserialize, Deserializer, Serializer, de::Error as _};

/// Writes a duration as seconds.
///
/// # Errors
/// As the serializer's.
pub fn serialize<S: Serializer>(d: &Duration, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_f64(d.as_secs_f64())
}

/// Reads seconds: a finite number, not negative, below about 584 years.
///
/// # Errors
/// Naming what was expected, when it is not that.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Duration, D::Error> {
    let secs = f64::deserialize(d)?;
    Duration::try_from_secs_f64(secs)
        .map_err(|_| D::Error::custom(format!("{secs}: expected a number of seconds ≥ 0")))
}
