//! # percolate
//!
//! Declarative DEM experiments on cohesive fine particles percolating through a static bed.
//! The pipeline, in order, with each stage's entry point:
//!
//! 1. **Language** — [`dsl`]: [`dsl::load_file`] parses a `.scn` file
//!    ([`dsl::parse::parse_file`], grammar `grammar/scenario.pest`), checks its structure
//!    once ([`dsl::structure::structure`]) and builds every sweep point
//!    ([`dsl::points::points`]) with dimensional analysis ([`units`]: quantities, dimensions
//!    and units). What it accepts is plain data ([`spec`]): the rows of the blocks
//!    ([`dsl::registry`]), of the experiments ([`experiment`]), of the contact models and of
//!    the measurements, each declared in its own file. Problems come back as
//!    [`diag::Diagnostics`].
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
//! Around the stages, [`pipeline`] plans them (each experiment's stages in its file under
//! `src/pipeline/experiments/`, [`pipeline::plan`]), computes their blake3 keys and runs
//! them through the content-addressed cache ([`pipeline::run_stages`]). [`bench`] measures
//! speed against error on paired settings ([`bench::run`], `percolate bench`). [`paper`] is
//! the study's report. [`export`] writes input decks for stock LAMMPS from a checked scene
//! ([`export::lammps::decks`], `percolate export lammps`). [`cli`] is the command line on top
//! ([`cli::main`]).
//!
//! Who imports whom at the top level is the table in `tests/it/layers.rs`, which the suite
//! checks (no cycle, no import it does not list), with every folder's child modules free of
//! cycles. From the leaves up: [`bed`], [`diag`], [`tables`], [`units`], [`scene`];
//! [`spec`]; [`physics`]; [`engine`]; [`measure`]; [`experiment`]; [`dsl`]; [`pipeline`];
//! [`report`]; [`paper`], [`bench`], [`export`]; [`cli`].

pub mod bed;
pub mod bench;
pub mod cli;
pub mod cpu;
pub mod diag;
pub mod dsl;
pub mod engine;
pub mod experiment;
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
