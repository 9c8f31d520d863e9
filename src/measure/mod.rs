//! Measurements: each turns physics or engine output into tables and summary scalars.
//! One file per measurement; every one returns a plain [`MeasureOutput`].

pub mod collisions;
pub mod contact_fraction;
pub mod critical_velocity;
pub mod energy;
pub mod force_curve;
pub mod horizontal_velocity;
pub mod positions;
pub mod recording;
pub mod restitution;
pub mod trap_depth;
pub mod trapping_probability;

use crate::engine::hooks::FineHooks;
use crate::engine::percolation::FineRecord;
use crate::scene::{Measure, Scene};
use crate::tables::Table;

/// A percolation measurement that watches the engine with its own recorder. Its
/// file implements this trait; its line in [`observed_measurements!`] wires it into the
/// engine run ([`recording`]), the engine stage's raw tables and its own measurement stage
/// (`pipeline::stages`), so neither of those names it. A scene that does not declare it
/// builds no recorder and keeps its stage keys.
pub trait Observed {
    /// `measure KEYWORD`, as in its registry row.
    const KEYWORD: &'static str;
    /// What the engine must record for it (hashed into the percolation stage's key).
    type Request: Clone + std::fmt::Debug + PartialEq + serde::Serialize;
    /// One fine's recorder.
    type Fine: FineHooks + Clone + std::fmt::Debug + PartialEq;
    /// The request of the declared `measure`.
    fn request(measure: &Measure, scene: &Scene) -> Self::Request;
    /// The recorder of fine `index`.
    fn recorder(request: &Self::Request, index: u32) -> Self::Fine;
    /// The engine stage's stage-internal tables (`raw_…`), from every fine's record and
    /// recorder in fine order; `top` is the bed top, m (z = 0 of the tables).
    fn raw_tables(
        request: &Self::Request,
        scene: &Scene,
        top: f64,
        fines: &[FineRecord],
        recorders: Vec<Self::Fine>,
    ) -> Vec<(String, Table)>;
    /// The `summary.parquet` columns its measurement stage writes: a `let` cannot take these
    /// names (the checker reads them from here), and a scalar not listed is an error.
    const SUMMARY: &'static [&'static str];
    /// The measurement stage: published tables and summary scalars from the engine stage's
    /// output `run`.
    fn measure(measure: &Measure, run: &MeasureOutput) -> Result<MeasureOutput, String>;
}

/// The observed measurements, one line each: `module::Type` (the type implements
/// [`Observed`]). A line declares the file and generates the recording plumbing:
/// [`ObservedRequests`] (what to record; left out of the engine stage's key when empty),
/// [`ObservedFine`] (the per-fine recorders as one hook) and [`observed_measure`] (the
/// measurement stage's dispatch).
macro_rules! observed_measurements {
    ($($module:ident :: $ty:ident),* $(,)?) => {
        $(pub mod $module;)*

        /// What the declared observed measurements ask the engine to record.
        #[derive(Clone, Debug, Default, PartialEq, serde::Serialize)]
        pub struct ObservedRequests {
            $(pub $module: Option<<$module::$ty as Observed>::Request>,)*
        }

        /// The per-fine recorders of the declared observed measurements (`None`: not declared).
        #[derive(Clone, Debug, PartialEq)]
        pub struct ObservedFine {
            $(pub $module: Option<<$module::$ty as Observed>::Fine>,)*
        }

        impl ObservedRequests {
            /// The requests of the scene's declared measurements.
            pub fn of(scene: &Scene) -> Self {
                ObservedRequests {
                    $($module: scene
                        .measures
                        .iter()
                        .find(|m| m.keyword() == <$module::$ty as Observed>::KEYWORD)
                        .map(|m| <$module::$ty as Observed>::request(m, scene)),)*
                }
            }

            /// Nothing to record (the engine stage's key leaves the field out).
            pub fn is_empty(&self) -> bool {
                true $(&& self.$module.is_none())*
            }

            /// The recorders of fine `index`.
            pub fn fine(&self, index: u32) -> ObservedFine {
                ObservedFine {
                    $($module: self
                        .$module
                        .as_ref()
                        .map(|r| <$module::$ty as Observed>::recorder(r, index)),)*
                }
            }

            /// Every declared measurement's raw tables, in list order.
            #[allow(unused_mut, unused_variables)]
            pub fn raw_tables(
                &self,
                scene: &Scene,
                top: f64,
                fines: &[FineRecord],
                mut recorders: Vec<ObservedFine>,
            ) -> Vec<(String, Table)> {
                let mut tables = Vec::new();
                $(if let Some(request) = &self.$module {
                    let each = recorders
                        .iter_mut()
                        .map(|r| r.$module.take().expect("every fine has the declared recorder"))
                        .collect();
                    tables.extend(<$module::$ty as Observed>::raw_tables(
                        request, scene, top, fines, each,
                    ));
                })*
                tables
            }
        }

        /// The measurement stage of an observed measurement; `None` when `measure` is not one.
        #[allow(unused_variables)]
        pub fn observed_measure(
            measure: &Measure,
            run: &MeasureOutput,
        ) -> Option<Result<MeasureOutput, String>> {
            $(if measure.keyword() == <$module::$ty as Observed>::KEYWORD {
                let summary = <$module::$ty as Observed>::SUMMARY;
                let out = <$module::$ty as Observed>::measure(measure, run).and_then(|out| {
                    match out.scalars.iter().find(|(n, _)| !summary.contains(&n.as_str())) {
                        Some((n, _)) => Err(format!(
                            "measure {}: summary column `{n}` is not in its SUMMARY list",
                            <$module::$ty as Observed>::KEYWORD
                        )),
                        None => Ok(out),
                    }
                });
                return Some(out);
            })*
            None
        }

        /// The `summary.parquet` columns of every observed measurement.
        pub fn observed_summary_columns() -> Vec<&'static str> {
            let mut out = Vec::new();
            $(out.extend_from_slice(<$module::$ty as Observed>::SUMMARY);)*
            out
        }

        impl FineHooks for ObservedFine {
            #[inline]
            fn on_release(&mut self, frame: &Frame, fine: &FineState) {
                $(self.$module.on_release(frame, fine);)*
            }
            #[inline]
            fn on_flight(&mut self, frame: &Frame, flight: &Flight, fine: &FineState) {
                $(self.$module.on_flight(frame, flight, fine);)*
            }
            #[inline]
            fn on_contact_start(&mut self, frame: &Frame, start: &ContactStart, fine: &FineState) {
                $(self.$module.on_contact_start(frame, start, fine);)*
            }
            #[inline]
            fn on_contact_end(&mut self, frame: &Frame, n: u64) {
                $(self.$module.on_contact_end(frame, n);)*
            }
            #[inline]
            fn on_step(&mut self, frame: &Frame, step: &Step, fine: &FineState) {
                $(self.$module.on_step(frame, step, fine);)*
            }
            #[inline]
            fn on_end(
                &mut self,
                frame: &Frame,
                n: u64,
                ending: FinalState,
                fine: &FineState,
                contacts: usize,
            ) {
                $(self.$module.on_end(frame, n, ending, fine, contacts);)*
            }
        }
    };
}

use crate::engine::fine::FineState;
use crate::engine::hooks::{ContactStart, Flight, Frame, Step};
use crate::engine::percolation::FinalState;

observed_measurements! {
    residence::Residence,
}

/// A scalar result for `summary.parquet` (one column per name).
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum Scalar {
    Number(f64),
    /// A count (fines, spheres, steps): an unsigned integer column, never a float.
    Count(u64),
    Text(String),
}

/// What a measurement produces for one sweep point.
#[derive(Clone, Debug, Default)]
pub struct MeasureOutput {
    /// Named tables, e.g. `("restitution", …)`; rows carry a `point` column.
    pub tables: Vec<(String, Table)>,
    /// Summary scalars in column order, e.g. `("v_cr_ms", …)`.
    pub scalars: Vec<(String, Scalar)>,
}
