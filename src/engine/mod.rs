//! The engine: integrates fines against fixed large spheres.
//!
//! - [`fine`]: the state of one fine and its active contacts (fixed capacity, typed history).
//! - [`integrator`]: the single-fine step (velocity Verlet, synchronized by default, §7),
//!   generic over the frozen [`ContactLaw`](crate::physics::contact::ContactLaw) and fed by
//!   any neighbour structure; shared by the pair experiment and the percolation engine.
//! - [`grid`]: the static neighbour structure of the bed (candidate spheres per cell, and a
//!   conservative clearance for exact free flight).
//! - [`pair`]: the two-particle experiment (one fine dropped onto one fixed sphere, §10, §14.6).
//! - [`percolation`]: the percolation experiment (many independent fines through the bed,
//!   with exact free flight and retirement, §10, §14.5).
//! - [`hooks`]: the observer traits measurements implement (empty defaults, `()` observes
//!   nothing); the engine never imports `measure`.
//! - [`rest`]: the at-rest criterion's constants (§14.5), shared by integrator, pair and
//!   percolation.

pub mod adaptive;
pub mod calibrate;
pub mod fine;
pub mod grid;
pub mod hooks;
pub mod integrator;
pub mod pair;
pub mod percolation;
pub mod rest;
pub mod step;
