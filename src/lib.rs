//! # percolate
//!
//! Declarative DEM experiments on cohesive fine particles percolating through a static bed.
//! The pipeline, in order, with each stage's entry point:
//!
//! 1. **Language** — [`dsl`]: [`dsl::load_file`] parses a `.scn` file
//!    ([`dsl::parse::parse_file`], grammar `grammar/scenario.pest`), checks its structure
//!    once ([`dsl::structure::structure`]) and builds every sweep point
//!    ([`dsl::points::points`]) with dimensional analysis ([`units`]: quantities, dimensions
//!    and units); models and measurements come from one [`dsl::registry`]. Problems come
//!    back as [`diag::Diagnostics`].
//! 2. **Scene** — [`scene`]: one plain, SI, serialisable [`scene::Scene`] per sweep point.
//! 3. **Physics** — [`physics`]: contact sub-models, frozen per scene by
//!    [`physics::contact::visit_contact_law`], and the 1-D normal-collision equation
//!    ([`physics::collision::NormalCollision::solve`]).
//! 4. **Bed** — [`bed`]: the static packing, [`bed::growth::generate`] (particle growth) or
//!    [`bed::import::load`].
//! 5. **Engine** — [`engine`]: fines against the static bed, [`engine::pair::run_pair`] and
//!    [`engine::percolation::run_percolation`].
//! 6. **Measurements** — [`measure`]: engine output → results
//!    ([`measure::MeasureOutput`]).
//! 7. **Tables** — [`tables`]: Arrow batches written as Parquet ([`tables::write_parquet`]).
//! 8. **Report** — [`report`]: MiniJinja templates and SVG figures
//!    ([`report::context::write_report`]).
//!
//! Around the stages, [`pipeline`] plans them ([`pipeline::plan`]), computes their blake3
//! keys and runs them through the content-addressed cache ([`pipeline::run_stages`]).
//! [`bench`] measures speed against error on paired settings ([`bench::run`], `percolate
//! bench`). [`export`] writes input decks for stock LAMMPS from a checked scene
//! ([`export::lammps::decks`], `percolate export lammps`). [`cli`] is the command line on top
//! ([`cli::main`]).
//!
//! Who imports whom (top-level modules; checked by `tests/it/layers.rs`, which also keeps
//! every folder's child modules free of cycles):
//!
//! - leaves: [`bed`], [`tables`], [`diag`], [`units`], [`scene`]
//! - [`physics`] → scene
//! - [`engine`] → bed, physics, scene (not measure: measurements observe through hooks)
//! - [`measure`] → bed, engine, physics, scene, tables
//! - [`dsl`] → bed, diag, engine, physics, scene, units
//! - [`pipeline`] → bed, dsl, engine, measure, physics, scene, tables
//! - [`report`] → physics, pipeline, scene, tables
//! - [`paper`] → pipeline, report, scene, tables
//! - [`bench`] → bed, dsl, engine, measure, physics, report, scene, tables
//! - [`export`] → diag, dsl, engine, physics, scene
//! - [`cli`] → bench, diag, dsl, export, paper, pipeline, report, scene, tables

pub mod bed;
pub mod bench;
pub mod cli;
pub mod diag;
pub mod dsl;
pub mod engine;
pub mod export;
pub mod measure;
pub mod paper;
pub mod physics;
pub mod pipeline;
pub mod report;
pub mod scene;
pub mod spec;
pub mod tables;
pub mod units;
