//! The integration tests, one crate (one link) with a module per topic: each module drives
//! the library or the real binary (`env!("CARGO_BIN_EXE_percolate")`) the way a user does.

mod engine_support;
mod physics_support;

mod accuracy;
mod adaptive_speed;
mod bed_generate;
mod bed_grid;
mod bed_load;
mod bed_stats;
mod bench_accuracy;
mod bench_kernel;
mod bench_run;
mod cache_differential;
mod cli;
mod cluster;
mod determinism;
mod dsl_broken;
mod dsl_scenarios;
mod engine_percolation;
mod engine_quickstart;
mod hard_cases;
mod input_limits;
mod layers;
mod near_threshold;
mod outputs_concurrency;
mod pair_outcomes;
mod paper;
mod percolation_physics;
mod physics_caps;
mod physics_collision;
mod physics_contact_3d;
mod pipeline_cache;
mod report_figures;
mod report_pair;
mod report_percolation;
mod report_plot;
mod report_reader;
mod report_render;
mod tables_parquet;
mod worked_measurement;
mod worked_model;
