//! The controller unit: a `ControllerConfig` of any kind behind the [`crate::Model`] trait.
