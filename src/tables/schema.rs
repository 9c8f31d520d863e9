//! The names of every published table and of its columns, shared by the stage that writes a
//! table and the report that reads it: renaming a column is one edit here, and a writer and
//! a reader can no longer disagree on a spelling. One module per table; `TABLE` is its file
//! stem (`<TABLE>.parquet`). Tables whose name starts with [`RAW_PREFIX`] stay in the cache.

/// Tables whose name starts with this are stage-internal (the engine's raw records): cached,
/// read by measurements, not written to the report folder.
pub const RAW_PREFIX: &str = "raw_";

/// The column that says which sweep point a row belongs to (every per-point table).
pub const POINT: &str = "point";
/// The column that says which distinct bed a row of a bed table belongs to (the summary's
/// `bed` column maps each point to it).
pub const BED: &str = "bed";

/// One row per sweep point: the swept values, the bed index, every scalar result.
pub mod summary {
    pub const TABLE: &str = "summary";
    /// Seconds the point's stages took (not reproducible; `percolate diff` ignores it).
    pub const WALL_S: &str = "wall_s";
    // The bed stage.
    pub const BED_SPHERES: &str = "bed_spheres";
    pub const BED_SOLID_FRACTION_INTERIOR: &str = "bed_solid_fraction_interior";
    pub const BED_MAX_OVERLAP_D: &str = "bed_max_overlap_d";
    pub const BED_MEAN_CONTACTS: &str = "bed_mean_contacts";
    pub const BED_HEIGHT_DL: &str = "bed_height_dl";
    pub const BED_FABRIC_ANISOTROPY: &str = "bed_fabric_anisotropy";
    pub const BED_FABRIC_ZZ: &str = "bed_fabric_zz";
    // `critical_velocity`.
    pub const V_CR_MS: &str = "v_cr_ms";
    pub const V_CR_VG: &str = "v_cr_vg";
    // `collisions`.
    pub const K_DL: &str = "k_dl";
    pub const K_DL_DEBOUNCED: &str = "k_dl_debounced";
    // `contact_fraction`.
    pub const SINGLE_CONTACT_FRACTION: &str = "single_contact_fraction";
    // `horizontal_velocity`.
    pub const V_HOR_PEAK_VG: &str = "v_hor_peak_vg";
    // `trap_depth`.
    pub const LAMBDA_DL: &str = "lambda_dl";
    pub const INV_LAMBDA: &str = "inv_lambda";
    pub const INV_LAMBDA_ERR: &str = "inv_lambda_err";
    pub const LAMBDA_TRUNCATED_DL: &str = "lambda_truncated_dl";
    pub const TRAPPED: &str = "trapped";
    pub const EXITED: &str = "exited";
    pub const FREE: &str = "free";
    pub const TRAPPED_BELOW: &str = "trapped_below";
    // `trapping_probability`.
    pub const P_T: &str = "p_t";
    pub const COLLISION_PREDICTION: &str = "collision_prediction";
    // `outcome` (pair).
    pub const OUTCOME: &str = "outcome";
    pub const CONTACT_TIME_S: &str = "contact_time_s";
    pub const SLIDE_ANGLE_DEG: &str = "slide_angle_deg";
    pub const REST_ANGLE_DEG: &str = "rest_angle_deg";
    pub const SETTLED: &str = "settled";
    pub const OUTCOME_PAPER_DROP: &str = "outcome_paper_drop";
    // The percolation engine's counters.
    pub const CONTACT_STEPS: &str = "contact_steps";
    pub const FREE_FLIGHT_JUMPS: &str = "free_flight_jumps";
    pub const STEPS_SKIPPED: &str = "steps_skipped";
    pub const MAX_OVERLAP_DF: &str = "max_overlap_df";
    /// Worst energy created by the integrator, E − E_release, m_f g d_l (`measure energy`).
    pub const ENERGY_EXCESS_MAX: &str = "energy_excess_max";
    /// Worst |E + W_dissipated − E_release| of a fine, m_f g d_l (`measure energy`).
    pub const ENERGY_IMBALANCE_MAX: &str = "energy_imbalance_max";
}

/// The bed's spheres (one copy per distinct bed).
pub mod bed {
    pub const TABLE: &str = "bed";
    pub const X_M: &str = "x_m";
    pub const Y_M: &str = "y_m";
    pub const Z_M: &str = "z_m";
    pub const DIAMETER_M: &str = "diameter_m";
}

/// The bed's radial distribution function g(r).
pub mod bed_rdf {
    pub const TABLE: &str = "bed_rdf";
    pub const R_D: &str = "r_d";
    pub const G: &str = "g";
}

/// The bed's solid fraction against height φ(z).
pub mod bed_phi {
    pub const TABLE: &str = "bed_phi";
    pub const Z_D: &str = "z_d";
    pub const PHI: &str = "phi";
}

/// Every fine's final state (percolation).
pub mod fines {
    pub const TABLE: &str = "fines";
    pub const FINE: &str = "fine";
    pub const X_DL: &str = "x_dl";
    pub const Y_DL: &str = "y_dl";
    pub const Z_DL: &str = "z_dl";
    pub const STATE: &str = "state";
    pub const T_END_S: &str = "t_end_s";
    pub const COLLISIONS: &str = "collisions";
    pub const CONTACTS_AT_END: &str = "contacts_at_end";
    pub const Z_RELEASE_DL: &str = "z_release_dl";
    /// Values of `state`.
    pub const TRAPPED: &str = "trapped";
    pub const EXITED: &str = "exited";
    pub const FREE: &str = "free";
}

/// One event per collision of a fine with a bed sphere (streamed, not combined).
pub mod collisions {
    pub const TABLE: &str = "collisions";
    pub const FINE: &str = "fine";
    pub const T_S: &str = "t_s";
    pub const Z_DL: &str = "z_dl";
    pub const BED_SPHERE: &str = "bed_sphere";
    pub const V_NORMAL_VG: &str = "v_normal_vg";
    pub const V_TANGENTIAL_VG: &str = "v_tangential_vg";
    pub const REBOUNDED: &str = "rebounded";
    pub const FREE_BEFORE_S: &str = "free_before_s";
}

/// The engine's v_hor samples (stage-internal).
pub mod raw_horizontal_samples {
    pub const TABLE: &str = "raw_horizontal_samples";
    pub const FINE: &str = "fine";
    pub const T_S: &str = "t_s";
    pub const Z_DL: &str = "z_dl";
    pub const V_HOR_VG: &str = "v_hor_vg";
    pub const IN_CONTACT: &str = "in_contact";
}

/// Snapshots of the fines: the engine's `raw_positions`, published as `positions`.
pub mod positions {
    pub const TABLE: &str = "positions";
    pub const RAW_TABLE: &str = "raw_positions";
    pub const TIME_S: &str = "time_s";
    pub const TIME_TG: &str = "time_tg";
    pub const FINE: &str = "fine";
    pub const X_DL: &str = "x_dl";
    pub const Y_DL: &str = "y_dl";
    pub const Z_DL: &str = "z_dl";
    pub const STATE: &str = "state";
    pub const VX_VG: &str = "vx_vg";
    pub const VY_VG: &str = "vy_vg";
    pub const VZ_VG: &str = "vz_vg";
    pub const CONTACTS: &str = "contacts";
    /// Values of `state`.
    pub const MOVING: &str = "moving";
    pub const TRAPPED: &str = "trapped";
}

/// The trap-height PDF below z0 with its exponential fit.
pub mod trap_depth {
    pub const TABLE: &str = "trap_depth";
    pub const Z_DL: &str = "z_dl";
    pub const PDF: &str = "pdf";
    pub const FIT: &str = "fit";
}

/// The PDF of the horizontal speed below z0.
pub mod horizontal_velocity {
    pub const TABLE: &str = "horizontal_velocity";
    pub const V_HOR_VG: &str = "v_hor_vg";
    pub const PDF: &str = "pdf";
    pub const PDF_WITH_CONTACTS: &str = "pdf_with_contacts";
}

/// e_eff of a head-on impact per impact speed (collision).
pub mod restitution {
    pub const TABLE: &str = "restitution";
    pub const V0_MS: &str = "v0_ms";
    pub const V0_VG: &str = "v0_vg";
    pub const E_EFF: &str = "e_eff";
    pub const STUCK: &str = "stuck";
    pub const CONTACT_TIME_S: &str = "contact_time_s";
    pub const MAX_OVERLAP_M: &str = "max_overlap_m";
    pub const SOLVER_STEPS: &str = "solver_steps";
}

/// The static normal force against overlap (collision).
pub mod force_curve {
    pub const TABLE: &str = "force_curve";
    pub const OVERLAP_M: &str = "overlap_m";
    pub const OVERLAP_DF: &str = "overlap_df";
    pub const FORCE_N: &str = "force_n";
    pub const FORCE_OVER_WEIGHT: &str = "force_over_weight";
    pub const BRANCH: &str = "branch";
    /// Values of `branch`.
    pub const LOADING: &str = "loading";
    pub const UNLOADING: &str = "unloading";
}

/// The normal-collision solver's error against its tolerance (collision).
pub mod solver_accuracy {
    pub const TABLE: &str = "solver_accuracy";
    pub const RTOL: &str = "rtol";
    pub const STEPS_PER_SOLVE: &str = "steps_per_solve";
    pub const ERROR_E_EFF_BO0: &str = "error_e_eff_bo0";
    /// Its wall-clock seconds per solve: not reproducible, so stage-internal.
    pub const TIMING_TABLE: &str = "raw_solver_timing";
    pub const SECONDS_PER_SOLVE: &str = "seconds_per_solve";
}

/// The outcome of each pair case in both geometries.
pub mod pair_outcomes {
    pub const TABLE: &str = "pair_outcomes";
    pub const GEOMETRY: &str = "geometry";
    pub const DROP_M: &str = "drop_m";
    pub const IMPACT_SPEED_MS: &str = "impact_speed_ms";
    pub const IMPACT_NORMAL_MS: &str = "impact_normal_ms";
    /// The critical velocity of the 1-D normal-collision equation with the fine's mass (the
    /// target is fixed, docs/physics.md §14.2): a head-on impact slower than it sticks.
    pub const V_CR_MS: &str = "v_cr_ms";
    pub const OUTCOME: &str = "outcome";
    pub const CONTACT_TIME_S: &str = "contact_time_s";
    pub const SLIDE_ANGLE_DEG: &str = "slide_angle_deg";
    pub const REST_ANGLE_DEG: &str = "rest_angle_deg";
    /// Values of `geometry`.
    pub const SCENARIO: &str = "scenario";
    pub const PAPER: &str = "paper";
}

/// The fine's path in a pair case: `trajectory` at the scenario's fall, `trajectory_paper`
/// at the paper's fall of 2 d_f.
pub mod trajectory {
    pub const TABLE: &str = "trajectory";
    pub const PAPER_TABLE: &str = "trajectory_paper";
    pub const T_S: &str = "t_s";
    pub const X_M: &str = "x_m";
    pub const Y_M: &str = "y_m";
    pub const Z_M: &str = "z_m";
    pub const VX: &str = "vx";
    pub const VY: &str = "vy";
    pub const VZ: &str = "vz";
    pub const WX: &str = "wx";
    pub const WY: &str = "wy";
    pub const WZ: &str = "wz";
    pub const OVERLAP_M: &str = "overlap_m";
    pub const IN_CONTACT: &str = "in_contact";
}
