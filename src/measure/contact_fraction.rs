//! `measure contact_fraction`: the share of trapped fines that rest on exactly one bed
//! sphere (docs/physics.md §11.6; all trapped fines, not only those below z0).

use crate::spec::{MeasureRow};
use super::{MeasureOutput, Observed, Scalar, StageReads};
use crate::scene::Measure;
use crate::tables::schema;

/// The measurement (its [`Observed`] implementation): it reads the engine's `fines` table and
/// records nothing.
pub struct ContactFraction;

impl Observed for ContactFraction {
    const ROW: MeasureRow = MeasureRow {
        name: "contact_fraction",
        experiment: "percolation",
        params: &[],
        doc: "share of trapped fines on one sphere",
    };
    records_nothing!();

    const SUMMARY: &'static [&'static str] = &[schema::summary::SINGLE_CONTACT_FRACTION];

    fn measure(_measure: &Measure, reads: &StageReads) -> Result<MeasureOutput, String> {
        use schema::fines as f;
        let table = reads.run_table(f::TABLE)?;
        let state = table
            .column_string(f::STATE)
            .ok_or("column `state` missing")?;
        let contacts = table
            .column_u64(f::CONTACTS_AT_END)
            .ok_or("column `contacts_at_end` missing")?;
        Ok(output(single_contact_fraction(state, contacts).0))
    }
}

pub fn single_contact_fraction(state: &[String], contacts_at_end: &[u64]) -> (f64, usize) {
    let trapped: Vec<u64> = state
        .iter()
        .zip(contacts_at_end)
        .filter(|(s, _)| *s == schema::fines::TRAPPED)
        .map(|(_, &c)| c)
        .collect();
    let single = trapped.iter().filter(|&&c| c == 1).count();
    let fraction = if trapped.is_empty() {
        f64::NAN
    } else {
        single as f64 / trapped.len() as f64
    };
    (fraction, trapped.len())
}

pub fn output(fraction: f64) -> MeasureOutput {
    MeasureOutput {
        tables: vec![],
        scalars: vec![(
            schema::summary::SINGLE_CONTACT_FRACTION.into(),
            Scalar::Number(fraction),
        )],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fraction_of_trapped_on_one_sphere() {
        let state: Vec<String> = ["trapped", "trapped", "exited", "trapped"]
            .map(String::from)
            .to_vec();
        let (f, n) = single_contact_fraction(&state, &[1, 2, 0, 1]);
        assert_eq!(n, 3);
        assert!((f - 2.0 / 3.0).abs() < 1e-15);
    }
}
