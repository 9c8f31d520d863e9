//! (stub)
pub mod grid;
