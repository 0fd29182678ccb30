//! Unit conversions at the edge, for the `serde` feature: files give pressures in bar, the
//! parameter structs hold pascals.

/// A field held in Pa (or Pa/s, Pa per unit slip, …) and written in bar (bar/s, …) in files.
pub(crate) mod bar {
    use absbench_core::units::BAR_TO_PA;
    use serde::{Deserialize, Deserializer, Serializer};

    pub(crate) fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(*v / BAR_TO_PA)
    }

    pub(crate) fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        f64::deserialize(d).map(|bar| bar * BAR_TO_PA)
    }
}

/// The fields whose file key differs from the field name: `(field, key, file unit per SI unit)`.
/// A [`crate::ControlError::InvalidParam`] names the field; a scenario reader maps it to the key
/// (and the value to the file's unit) with this table.
pub const RENAMED_FIELDS: &[(&str, &str, f64)] = &[
    ("kp_pa", "kp_bar", 1e-5),
    ("ki_pa_per_s", "ki_bar_per_s", 1e-5),
    ("rate_pa_per_s", "rate_bar_per_s", 1e-5),
    ("build_rate_pa_per_s", "build_rate_bar_per_s", 1e-5),
    ("dump_rate_pa_per_s", "dump_rate_bar_per_s", 1e-5),
    ("step_pa", "step_bar", 1e-5),
];
