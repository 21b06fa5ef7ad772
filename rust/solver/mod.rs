//! How it is integrated: the ESDIRK methods (third order, the default, and fourth order) and the
//! Rosenbrock method Rodas5P (fifth order) behind one method seam, and the simulator: a driver
//! loop over small policies (step control, Jacobian reuse, event location, stick-slip modes, the
//! initial state, the energy ledger, output sampling).

pub mod esdirk;
pub mod esdirk43;
pub(crate) mod events;
pub(crate) mod initial;
pub(crate) mod jacobian;
pub(crate) mod ledger;
pub mod linear;
pub(crate) mod method;
pub(crate) mod modes;
pub mod options;
pub mod problem;
pub mod rodas5p;
pub(crate) mod sampling;
pub mod simulate;
pub(crate) mod step_control;
