//! Measurements: each turns physics or engine output into tables and summary scalars.
//! One file per measurement; every one returns a plain [`MeasureOutput`].

pub mod recording;

use crate::engine::fine::FineState;
use crate::engine::hooks::{ContactStart, FineHooks, Flight, Frame, Step};
use crate::engine::percolation::{EngineSettings, FinalState, FineRecord};
use crate::scene::{Measure, Scene};
use crate::spec::MeasureRow;
use crate::tables::Table;

/// A percolation measurement: its file implements this trait, and its line in
/// [`measurements!`] wires it into the engine run ([`recording`]), the engine
/// stage's tables, its own measurement stage and the work estimate, so none of those names
/// it. What it records is optional: a measurement that reads only the engine's `fines`
/// table asks for nothing ([`Observed::request`] is `None`), and a scene that does not
/// declare a recording measurement builds no recorder and keeps its stage keys.
pub trait Observed {
    /// Its row in the language: `measure NAME { PARAMS }` in a percolation block.
    const ROW: MeasureRow;
    /// What the engine must record for it (hashed into the percolation stage's key).
    type Request: Clone + std::fmt::Debug + PartialEq + serde::Serialize;
    /// One fine's recorder (`()` for a measurement that records nothing).
    type Fine: FineHooks + Clone + std::fmt::Debug + PartialEq;
    /// What the engine records for it in `scene`; `None` when it records nothing there (not
    /// declared, nor needed by a declared measurement, or it reads only the `fines` table).
    fn request(scene: &Scene, settings: &EngineSettings) -> Option<Self::Request>;
    /// The recorder of fine `index`.
    fn recorder(request: &Self::Request, index: u32) -> Self::Fine;
    /// The engine stage's tables made from its records (`raw_…` ones are stage-internal),
    /// from every fine's record and recorder in fine order; `top` is the bed top, m (z = 0
    /// of the tables).
    fn raw_tables(
        request: &Self::Request,
        scene: &Scene,
        top: f64,
        fines: &[FineRecord],
        recorders: Vec<Self::Fine>,
    ) -> Vec<(String, Table)>;
    /// Bytes of [`Self::raw_tables`] for `fines` fines in a bed `height_dl` tall: (published
    /// and kept until the report, stage-internal), for the work estimate.
    fn raw_bytes(_request: &Self::Request, _fines: f64, _height_dl: f64) -> (f64, f64) {
        (0.0, 0.0)
    }
    /// The `summary.parquet` columns its measurement stage writes: a `let` cannot take these
    /// names (the checker reads them from here), and a scalar not listed is an error.
    const SUMMARY: &'static [&'static str];
    /// The measurement stage: published tables and summary scalars from what it reads.
    fn measure(measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String>;
    /// What is wrong with `measure` in `scene` that its row's ranges cannot say (the
    /// checker reports it before any work, at the parameter named): `None` when nothing is.
    fn check(_measure: &Measure, _scene: &Scene) -> Option<(&'static str, String)> {
        None
    }
    /// The measurement stage's own output for `fines` fines, for the work estimate: bytes,
    /// what drives them and the keys that set them (`None`: a few scalars).
    fn stage_bytes(_measure: &Measure, _fines: f64) -> Option<StageBytes> {
        None
    }
}

/// Bytes per histogram bin, for the work estimate: the count, the table columns and the
/// report's plot data.
pub const BIN_BYTES: f64 = 100.0;

/// A measurement stage's own output size ([`Observed::stage_bytes`]).
pub struct StageBytes {
    pub bytes: f64,
    /// What drives them, e.g. `bins = 40`.
    pub drivers: String,
    /// The scenario keys that set them, most direct first.
    pub keys: &'static [&'static str],
}

/// What a percolation measurement stage reads: the bed and engine stages' outputs, and the
/// frame of its input.
pub struct StageReads<'a> {
    pub bed: &'a MeasureOutput,
    pub run: &'a MeasureOutput,
    /// d_l, m.
    pub d_l: f64,
    /// z0 in d_l (the scene's `trap_depth { below }`, or the default).
    pub z0_dl: f64,
    /// Δt, s.
    pub dt: f64,
}

impl StageReads<'_> {
    /// Table `name` of the engine stage.
    pub fn run_table(&self, name: &str) -> Result<&Table, String> {
        table(self.run, name)
    }
    /// Float column `column` of the engine stage's table `name`.
    pub fn run_f64s(&self, name: &str, column: &str) -> Result<&[f64], String> {
        f64s(self.run_table(name)?, column)
    }
    /// The bed bottom in d_l below the bed top (negative).
    pub fn z_bottom_dl(&self) -> Result<f64, String> {
        Ok(-scalar(
            &[self.bed],
            crate::tables::schema::summary::BED_HEIGHT_DL,
        )?)
    }
}

/// Table `name` of a stage's output.
pub fn table<'a>(output: &'a MeasureOutput, name: &str) -> Result<&'a Table, String> {
    output
        .tables
        .iter()
        .find(|(n, _)| n == name)
        .map(|(_, t)| t)
        .ok_or_else(|| format!("input table `{name}` missing"))
}

/// Numeric scalar `name` of the first of `outputs` that has it.
pub fn scalar(outputs: &[&MeasureOutput], name: &str) -> Result<f64, String> {
    outputs
        .iter()
        .flat_map(|o| o.scalars.iter())
        .find_map(|(n, v)| match v {
            Scalar::Number(x) if n == name => Some(*x),
            _ => None,
        })
        .ok_or_else(|| format!("input scalar `{name}` missing"))
}

/// Float column `name` of `t`.
pub fn f64s<'a>(t: &'a Table, name: &str) -> Result<&'a [f64], String> {
    t.column_f64(name)
        .ok_or_else(|| format!("column `{name}` missing"))
}

/// Whether `scene` declares a measurement with keyword `keyword`.
pub fn declares(scene: &Scene, keyword: &str) -> bool {
    scene.measures.iter().any(|m| m.keyword() == keyword)
}

/// The [`Observed`] items of a measurement that reads only the engine's `fines` table: no
/// request (so declaring it never changes the engine stage's key), no recorder, no tables.
macro_rules! records_nothing {
    () => {
        type Request = ();
        type Fine = ();
        fn request(
            _scene: &crate::scene::Scene,
            _settings: &crate::engine::percolation::EngineSettings,
        ) -> Option<()> {
            None
        }
        fn recorder(_request: &(), _index: u32) {}
        fn raw_tables(
            _request: &(),
            _scene: &crate::scene::Scene,
            _top: f64,
            _fines: &[crate::engine::percolation::FineRecord],
            _recorders: Vec<()>,
        ) -> Vec<(String, crate::tables::Table)> {
            Vec::new()
        }
    };
}

/// The measurements, one line each. A line declares the file and its row in the language
/// ([`ROWS`]: the checker, `percolate list` and the did-you-mean hints read it).
///
/// `experiment:` lists the measurements that their experiment's stages compute (collision,
/// pair) or that combine other measurements (`trapping_probability`); each file holds its
/// `ROW`. `observed:` lists the percolation measurements, `module::Type` with the type
/// implementing [`Observed`], and a line there also generates the plumbing:
/// [`ObservedRequests`] (what to record; left out of the engine stage's key when empty),
/// [`ObservedFine`] (the per-fine recorders as one hook), [`observed_measure`] (the
/// measurement stage's dispatch) and the estimate's questions.
macro_rules! measurements {
    (
        experiment: [$($plain:ident),* $(,)?],
        observed: [$($module:ident :: $ty:ident),* $(,)?] $(,)?
    ) => {
        $(pub mod $plain;)*
        $(pub mod $module;)*

        /// Every measurement's row, in listing order.
        pub const ROWS: &[&MeasureRow] = &[
            $(&$plain::ROW,)*
            $(&<$module::$ty as Observed>::ROW,)*
        ];

        /// What the declared percolation measurements ask the engine to record. Serialized
        /// into the engine stage's key with only the fields that record something.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct ObservedRequests {
            $(pub $module: Option<<$module::$ty as Observed>::Request>,)*
        }

        impl serde::Serialize for ObservedRequests {
            fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
                use serde::ser::SerializeMap;
                let len = 0 $(+ usize::from(self.$module.is_some()))*;
                let mut map = serializer.serialize_map(Some(len))?;
                $(if let Some(r) = &self.$module {
                    map.serialize_entry(stringify!($module), r)?;
                })*
                map.end()
            }
        }

        /// The per-fine recorders of the percolation measurements (`None`: nothing recorded).
        #[derive(Clone, Debug, PartialEq)]
        pub struct ObservedFine {
            $(pub $module: Option<<$module::$ty as Observed>::Fine>,)*
        }

        impl ObservedRequests {
            /// The requests of the scene's measurements.
            pub fn of(scene: &Scene, settings: &EngineSettings) -> Self {
                ObservedRequests {
                    $($module: <$module::$ty as Observed>::request(scene, settings),)*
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

            /// Every recording measurement's tables, in list order.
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

            /// Bytes of the recorded tables: (published, stage-internal).
            pub fn raw_bytes(&self, fines: f64, height_dl: f64) -> (f64, f64) {
                let mut total = (0.0, 0.0);
                $(if let Some(request) = &self.$module {
                    let (published, raw) =
                        <$module::$ty as Observed>::raw_bytes(request, fines, height_dl);
                    total.0 += published;
                    total.1 += raw;
                })*
                total
            }
        }

        /// The measurement stage of a percolation measurement; `None` when `measure` is not
        /// one of the list.
        #[allow(unused_variables)]
        pub fn observed_measure(
            measure: &Measure,
            reads: &StageReads,
        ) -> Option<Result<MeasureOutput, String>> {
            $(if measure.keyword() == <$module::$ty as Observed>::ROW.name {
                let summary = <$module::$ty as Observed>::SUMMARY;
                let out = <$module::$ty as Observed>::measure(measure, reads).and_then(|out| {
                    match out.scalars.iter().find(|(n, _)| !summary.contains(&n.as_str())) {
                        Some((n, _)) => Err(format!(
                            "measure {}: summary column `{n}` is not in its SUMMARY list",
                            <$module::$ty as Observed>::ROW.name
                        )),
                        None => Ok(out),
                    }
                });
                return Some(out);
            })*
            None
        }

        /// What is wrong with `measure` in `scene` ([`Observed::check`]): the parameter to
        /// blame and the message.
        #[allow(unused_variables)]
        pub fn check(measure: &Measure, scene: &Scene) -> Option<(&'static str, String)> {
            $(if measure.is(<$module::$ty as Observed>::ROW.name) {
                return <$module::$ty as Observed>::check(measure, scene);
            })*
            None
        }

        /// The measurement stage's own output size of a percolation measurement.
        #[allow(unused_variables)]
        pub fn observed_stage_bytes(measure: &Measure, fines: f64) -> Option<StageBytes> {
            $(if measure.keyword() == <$module::$ty as Observed>::ROW.name {
                return <$module::$ty as Observed>::stage_bytes(measure, fines);
            })*
            None
        }

        /// The `summary.parquet` columns of the percolation measurement `keyword`.
        pub fn summary_columns_of(keyword: &str) -> Option<&'static [&'static str]> {
            $(if keyword == <$module::$ty as Observed>::ROW.name {
                return Some(<$module::$ty as Observed>::SUMMARY);
            })*
            None
        }

        /// The `summary.parquet` columns of every percolation measurement.
        pub fn observed_summary_columns() -> Vec<&'static str> {
            let mut out = Vec::new();
            $(out.extend_from_slice(<$module::$ty as Observed>::SUMMARY);)*
            out
        }

        impl FineHooks for ObservedFine {
            #[inline]
            fn nonconservative_work(&self) -> bool {
                false $(|| self.$module.nonconservative_work())*
            }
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

measurements! {
    experiment: [
        restitution,
        critical_velocity,
        force_curve,
        trajectory,
        outcome,
        trapping_probability,
    ],
    // The order is the engine stage's table order.
    observed: [
        trap_depth::TrapDepthMeasure,
        collisions::Collisions,
        contact_fraction::ContactFraction,
        horizontal_velocity::HorizontalVelocity,
        positions::Positions,
        energy::Energy,
        residence::Residence,
        impact_speed::ImpactSpeed,
        transport::Transport,
    ],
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
