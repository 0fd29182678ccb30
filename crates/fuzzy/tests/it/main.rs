//! Integration tests of absbench-fuzzy (one test binary): MATLAB conformance fixtures, error
//! cases, round trips, properties and the no-allocation guarantee.

mod conformance;
mod errors;
mod no_alloc;
mod properties;
