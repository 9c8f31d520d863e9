//! The at-rest criterion of docs/physics.md §14.5, shared by the integrator (which reports
//! whether every spring is below its cap), the pair experiment and the percolation engine.

/// Relative margin below the Coulomb caps for "at rest" (§14.5).
pub const REST_CAP_MARGIN: f64 = 1e-3;
/// Radius of the anchor ball of the at-rest test, in d_f (§14.5).
pub const REST_RADIUS_DF: f64 = 0.01;
