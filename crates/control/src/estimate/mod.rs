//! Estimators: the scalar RLS friction estimate (paper eq. 4–5), the belt-speed estimate (eq. 6) and
//! the [`Observer`] that chains them with the slip of eq. 1, as in the first part of the paper's Fig. 5.

mod belt_speed;
mod observer;
mod rls;

pub use belt_speed::BeltSpeedEstimator;
pub use observer::{Observer, ObserverOutput, ObserverParams};
pub use rls::{Rls, RlsVariant};
