//! The shipped `.fis` files (docs/model.md §3, Tables III and IV, reconstructed: defaults, not truths).
//!
//! They are embedded in the binary with `include_str!`; the same files live in
//! `crates/control/fis/` for users to copy and edit.

/// Road-type block, slip variant (paper Fig. 8(a)): inputs `adhesion` (µ̂, [0 1.5]) and `slip`
/// ([0 1]); output `road` ([0 1], 0 = low adherence, 1 = high).
pub const ROAD_TYPE_FIS: &str = include_str!("../fis/road_type.fis");

/// Road-type block, slope variant (paper Fig. 8(b)): inputs `adhesion` (µ̂) and `slope` (dµ/ds,
/// [−10 40], terms negative / zero / positive); output `road`.
///
/// The slope ranges are a design choice (the reconstruction gives none): on the Burckhardt curves of
/// `docs/model.md` §2 dµ/ds is 18–31 at s = 0 (zone A), passes 0 at the peak s* (zone B) and settles at −0.1 to
/// −0.7 beyond it (zone C). `zero` is trimf [−2 0 2] so that zone B is a band around the peak,
/// `positive` reaches 1 at 3 and `negative` at −2.
pub const ROAD_TYPE_SLOPE_FIS: &str = include_str!("../fis/road_type_slope.fis");

/// Pressure block (paper Fig. 10–12): inputs `error` e ([−1 0.3]) and `derror` de ([−1 1], per
/// sample); output `pressure`, an absolute command in **bar** ([−5 120]); the controller converts
/// it to Pa and clips it to [0, min(driver demand, max pressure)].
pub const PRESSURE_FIS: &str = include_str!("../fis/pressure.fis");

/// File names of the shipped files, as used in error messages (`<shipped NAME>`).
pub const ROAD_TYPE_FIS_NAME: &str = "road_type.fis";
/// See [`ROAD_TYPE_FIS_NAME`].
pub const ROAD_TYPE_SLOPE_FIS_NAME: &str = "road_type_slope.fis";
/// See [`ROAD_TYPE_FIS_NAME`].
pub const PRESSURE_FIS_NAME: &str = "pressure.fis";

/// Road-type block of `fuzzy-tuned`: the paper's structure (same inputs, terms and rules as
/// [`ROAD_TYPE_FIS`]) with membership functions tuned by `absbench tune`
/// (`scenarios/tune/paper-fuzzy.toml`).
pub const TUNED_ROAD_TYPE_FIS: &str = include_str!("../fis/road_type_tuned.fis");

/// Pressure block of `fuzzy-tuned`: the structure of [`PRESSURE_FIS`] with tuned membership
/// functions.
pub const TUNED_PRESSURE_FIS: &str = include_str!("../fis/pressure_tuned.fis");

/// See [`ROAD_TYPE_FIS_NAME`].
pub const TUNED_ROAD_TYPE_FIS_NAME: &str = "road_type_tuned.fis";
/// See [`ROAD_TYPE_FIS_NAME`].
pub const TUNED_PRESSURE_FIS_NAME: &str = "pressure_tuned.fis";
