//! The autonomous rescue catamaran of thesis chapter 4: a 4 m × 2.7 m twin-hull craft
//! driven by two electric waterjets with steerable nozzles and thrust reversers, in the
//! 3-DOF manoeuvring model of eq 119-123.
//!
//! The builder's data were under NDA (Table 5 is empty), so every number is ours,
//! sourced from public craft, simulators and data sheets, or marked assumed: the table
//! is in `docs/models/catamaran.md`. Where the thesis's equations slip (no Coriolis
//! terms, no lever arms in the yaw row, ω₁ in the second pump's torque, a jet velocity
//! never defined, 1/ω at standstill), `docs/theory.md` §23 derives what we write.

pub mod baseline;
pub mod campaign;
pub mod flight;
pub mod mission;
pub mod plant;

pub use plant::{Catamaran, CatamaranParams, CatamaranStates};

/// The craft's states by name, for `x[S.psi]` rather than `x[2]`.
pub(crate) const S: CatamaranStates = Catamaran::STATE;
