//! The plant crate's one integration-test binary.

mod bounds;
mod dynamics;
mod no_alloc;
mod properties;
mod sensors;
mod stopping;
mod surfaces;
mod util;
