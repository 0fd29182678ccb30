//! The plant crate's one integration-test binary.

mod bounds;
mod combined;
mod dynamics;
mod no_alloc;
mod properties;
mod sensors;
mod stopping;
mod straight;
mod surfaces;
mod util;
