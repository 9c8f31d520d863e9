//! Physics: contact sub-models and the 1-D normal-collision equation (docs/physics.md §2–§8, §12).

pub mod collision;
pub mod contact;
pub mod pair_start;
pub mod params;
pub mod stability;
