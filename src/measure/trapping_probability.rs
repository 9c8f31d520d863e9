//! `measure trapping_probability`: P_t = ∫₀^{v_cr} PDF(v_hor) with v_cr from the
//! normal-collision stage of the same contact law, and the collisional prediction of the
//! inverse trapping length `d_l/λ = −k d_l ln(1 − P_t)` (docs/physics.md §11.4).

use crate::spec::{MeasureRow};
use super::{MeasureOutput, Scalar};
use crate::tables::schema;

/// Its row in the language (`percolate list`).
pub const ROW: MeasureRow = MeasureRow {
    name: "trapping_probability",
    experiment: "percolation",
    params: &[],
    doc: "P_t and the collisional prediction of 1/λ",
};

pub fn collision_prediction(k_dl: f64, p_t: f64) -> f64 {
    -k_dl * (1.0 - p_t).ln()
}

pub fn output(p_t: f64, k_dl: f64) -> MeasureOutput {
    MeasureOutput {
        tables: vec![],
        scalars: vec![
            (schema::summary::P_T.into(), Scalar::Number(p_t)),
            (
                schema::summary::COLLISION_PREDICTION.into(),
                Scalar::Number(collision_prediction(k_dl, p_t)),
            ),
        ],
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn small_probability_limit_is_k_times_p() {
        let p = 1e-6;
        assert!((super::collision_prediction(2.0, p) / (2.0 * p) - 1.0).abs() < 1e-5);
    }
}
