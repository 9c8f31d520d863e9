//! `measure impact_speed`: how fast fines hit bed spheres, against the critical sticking
//! velocity v_cr (docs/physics.md §11.8). The study explains trapping by impacts slower than
//! v_cr (§12): this measurement says how many impacts below z0 are that slow, and where the
//! impact speeds lie, without keeping every collision event.
//!
//! An impact is a free → contact transition below z0 (the events of `collisions`, §11.3);
//! its speed is the normal approach speed `−v·n` on the first sphere touched. v_cr is the
//! head-on value on a fixed bed sphere (the fine's own mass, §12), the same law's.

use super::residence::median;
use super::{MeasureOutput, Observed, Scalar, StageReads, declares};
use crate::engine::fine::FineState;
use crate::engine::hooks::{ContactStart, FineHooks, Frame};
use crate::engine::percolation::{EngineSettings, FineRecord};
use crate::physics::collision::NormalCollision;
use crate::scene::{Measure, Scene};
use crate::spec::MeasureRow;
use crate::tables::Table;

/// Table and column names, shared by the stages that write them and the report that reads
/// them.
pub mod schema {
    /// The histogram of impact speeds: `impact_speed.parquet`.
    pub const TABLE: &str = "impact_speed";
    /// The engine stage's copy (stage-internal), which the measurement publishes.
    pub const RAW_TABLE: &str = "raw_impact_speed";
    /// The engine stage's exact totals (stage-internal, one row).
    pub const RAW_TOTALS: &str = "raw_impact_speed_totals";
    /// Bin edges of the normal impact speed, v_g (the first bin starts at 0; the last has no
    /// upper edge: null).
    pub const V_LO_VG: &str = "v_lo_vg";
    pub const V_HI_VG: &str = "v_hi_vg";
    /// Impacts in the bin, and their share of all impacts below z0.
    pub const COUNT: &str = "count";
    pub const SHARE: &str = "share";
    /// Summary: impacts below z0.
    pub const IMPACTS: &str = "impacts_below_z0";
    /// Summary: the share of them slower than v_cr (head-on, they would stick; a touch that
    /// does not approach, v_n ≤ 0, is slower than any v_cr).
    pub const SLOW_SHARE: &str = "impact_slower_than_v_cr";
    /// Summary: the median normal impact speed, v_g.
    pub const MEDIAN_VG: &str = "impact_speed_median_vg";
    /// Summary: the median normal impact speed over v_cr (null without cohesion: v_cr = 0).
    pub const MEDIAN_VCR: &str = "impact_speed_median_vcr";
}

/// The histogram's bins: four per decade of v_n/v_g up to 10, the first from 0 to 10^-3.75
/// and the last from 10 up (a fixed grid, so the engine stage's key holds no bin choice).
const DECADES: (i32, i32) = (-4, 1);
const PER_DECADE: i32 = 4;

fn edges() -> Vec<f64> {
    let n = (DECADES.1 - DECADES.0) * PER_DECADE;
    let mut e: Vec<f64> = (0..=n)
        .map(|i| 10f64.powf(DECADES.0 as f64 + i as f64 / PER_DECADE as f64))
        .collect();
    e[0] = 0.0;
    e
}

/// v_cr of a head-on impact on a fixed bed sphere, m/s (§12: the 1-D equation with the
/// fine's mass; 0 without cohesion).
pub fn v_cr_fixed(scene: &Scene) -> f64 {
    NormalCollision::fixed_sphere(scene).critical_velocity().v_cr
}

/// The measurement (its [`Observed`] implementation).
pub struct ImpactSpeed;

/// What the recorder needs: z0 below the bed top and v_cr, m and m/s.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Request {
    pub z0: f64,
    pub v_cr: f64,
}

/// One fine's normal impact speeds below z0, m/s.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ImpactRecorder {
    z0: f64,
    speeds: Vec<f64>,
}

impl FineHooks for ImpactRecorder {
    /// The normal of the first sphere touched, as `collisions` records it.
    fn on_contact_start(&mut self, frame: &Frame, start: &ContactStart, fine: &FineState) {
        if fine.position.z >= frame.top + self.z0 {
            return;
        }
        let normal = start.normal(frame, fine.position);
        self.speeds.push(-start.v_before.dot(normal));
    }
}

impl Observed for ImpactSpeed {
    const ROW: MeasureRow = MeasureRow {
        name: "impact_speed",
        experiment: "percolation",
        params: &[],
        doc: "normal impact speeds below z0 against v_cr (§11.8)",
    };
    type Request = Request;
    type Fine = ImpactRecorder;

    fn request(scene: &Scene, _settings: &EngineSettings) -> Option<Request> {
        declares(scene, Self::ROW.name).then(|| Request {
            z0: scene.z0(),
            v_cr: v_cr_fixed(scene),
        })
    }

    fn recorder(request: &Request, _index: u32) -> ImpactRecorder {
        ImpactRecorder {
            z0: request.z0,
            speeds: Vec::new(),
        }
    }

    /// The histogram and the exact totals, in fine order (independent of the thread count).
    fn raw_tables(
        request: &Request,
        scene: &Scene,
        _top: f64,
        _fines: &[FineRecord],
        recorders: Vec<ImpactRecorder>,
    ) -> Vec<(String, Table)> {
        let v_g = scene.scales.v_g;
        let speeds: Vec<f64> = recorders.into_iter().flat_map(|r| r.speeds).collect();
        let edges = edges();
        let mut counts = vec![0u64; edges.len()];
        for v in &speeds {
            // Bins are [lo, hi); a speed at or below 0 (a grazing touch) is in the first.
            counts[edges[1..].partition_point(|&hi| hi <= v / v_g)] += 1;
        }
        let n = speeds.len() as f64;
        let histogram = Table::new()
            .f64(schema::V_LO_VG, edges.clone())
            // The last bin has no upper edge (null).
            .opt_f64(
                schema::V_HI_VG,
                edges[1..].iter().map(|&e| Some(e)).chain([None]).collect(),
            )
            .u64(schema::COUNT, counts.clone())
            .f64(
                schema::SHARE,
                counts.iter().map(|&c| c as f64 / n.max(1.0)).collect(),
            );
        let slow = speeds.iter().filter(|&&v| v < request.v_cr).count();
        let impacts = speeds.len();
        let median_ms = median(speeds);
        let totals = Table::new()
            .u64(schema::IMPACTS, vec![impacts as u64])
            .f64(
                schema::SLOW_SHARE,
                vec![if impacts == 0 {
                    f64::NAN
                } else {
                    slow as f64 / n
                }],
            )
            .f64(schema::MEDIAN_VG, vec![median_ms / v_g])
            .f64(
                schema::MEDIAN_VCR,
                vec![if request.v_cr > 0.0 {
                    median_ms / request.v_cr
                } else {
                    f64::NAN
                }],
            );
        vec![
            (schema::RAW_TABLE.into(), histogram),
            (schema::RAW_TOTALS.into(), totals),
        ]
    }

    const SUMMARY: &'static [&'static str] = &[
        schema::IMPACTS,
        schema::SLOW_SHARE,
        schema::MEDIAN_VG,
        schema::MEDIAN_VCR,
    ];

    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        let totals = reads.run_table(schema::RAW_TOTALS)?;
        let impacts = totals
            .column_u64(schema::IMPACTS)
            .and_then(|c| c.first().copied())
            .ok_or_else(|| format!("column `{}` missing", schema::IMPACTS))?;
        let number = |name: &str| -> Result<Scalar, String> {
            let x = reads
                .run_f64s(schema::RAW_TOTALS, name)?
                .first()
                .copied()
                .ok_or_else(|| format!("`{name}` has no row"))?;
            Ok(Scalar::Number(x))
        };
        Ok(MeasureOutput {
            tables: vec![(
                schema::TABLE.into(),
                reads.run_table(schema::RAW_TABLE)?.clone(),
            )],
            scalars: vec![
                (schema::IMPACTS.into(), Scalar::Count(impacts)),
                (schema::SLOW_SHARE.into(), number(schema::SLOW_SHARE)?),
                (schema::MEDIAN_VG.into(), number(schema::MEDIAN_VG)?),
                (schema::MEDIAN_VCR.into(), number(schema::MEDIAN_VCR)?),
            ],
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_cover_every_speed_once() {
        let e = edges();
        assert_eq!(e[0], 0.0);
        assert!(e.windows(2).all(|w| w[0] < w[1]));
        // Lower edges 0, 10^-3.75 … 10 in quarter decades; the last bin is open.
        assert_eq!(e.len(), 1 + 5 * 4);
        assert!((e[1] - 10f64.powf(-3.75)).abs() < 1e-18);
        assert!((e[20] - 10.0).abs() < 1e-14);
    }
}
