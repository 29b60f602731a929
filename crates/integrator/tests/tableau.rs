//! The Butcher tableaux satisfy their order conditions (a transcription check of every
//! coefficient that takes part in them).
//!
//! Tolerance 1e-14: each condition is a sum of at most 16 products of coefficients of
//! size <= 400 (DOP853's `D` rows are larger but are not summed here), so rounding of the
//! f64 coefficients stays below ~1e-14; a mistyped digit anywhere shows up as >= 1e-10.

#![allow(clippy::unwrap_used)] // in tests a failed unwrap is a failed test

use approx::assert_abs_diff_eq;
use chaplygin_integrator::tableau::{
    DOP853_A, DOP853_BHH, DOP853_C, DOP853_E5, DOPRI5_A, DOPRI5_C, DOPRI5_E,
};

const TOL: f64 = 1e-14;

#[test]
fn dopri5_row_sums_and_quadrature() {
    for (row, c) in DOPRI5_A.iter().zip(DOPRI5_C) {
        assert_abs_diff_eq!(row.iter().sum::<f64>(), c, epsilon = TOL);
    }
    let b = &DOPRI5_A[6];
    for k in 1..=5 {
        let q: f64 = b.iter().zip(DOPRI5_C).map(|(b, c)| b * c.powi(k - 1)).sum();
        assert_abs_diff_eq!(q, 1.0 / f64::from(k), epsilon = TOL);
    }
    // sum b_i a_ij c_j = 1/6 and sum b_i c_i a_ij c_j = 1/8 (trees of order 3 and 4).
    let mut t3 = 0.0;
    let mut t4 = 0.0;
    for i in 0..7 {
        for j in 0..7 {
            t3 += b[i] * DOPRI5_A[i][j] * DOPRI5_C[j];
            t4 += b[i] * DOPRI5_C[i] * DOPRI5_A[i][j] * DOPRI5_C[j];
        }
    }
    assert_abs_diff_eq!(t3, 1.0 / 6.0, epsilon = TOL);
    assert_abs_diff_eq!(t4, 1.0 / 8.0, epsilon = TOL);
    // The embedded 4th-order weights b - e are consistent too.
    assert_abs_diff_eq!(DOPRI5_E.iter().sum::<f64>(), 0.0, epsilon = TOL);
    for k in 2..=4 {
        let q: f64 = DOPRI5_E
            .iter()
            .zip(DOPRI5_C)
            .map(|(e, c)| e * c.powi(k - 1))
            .sum();
        assert_abs_diff_eq!(q, 0.0, epsilon = TOL);
    }
}

#[test]
fn dop853_row_sums_and_quadrature() {
    for (i, (row, c)) in DOP853_A.iter().zip(DOP853_C).enumerate() {
        assert_abs_diff_eq!(row.iter().sum::<f64>(), c, epsilon = 1e-13);
        assert!(row.iter().skip(i).all(|a| *a == 0.0), "row {i} is explicit");
    }
    let b = &DOP853_A[12];
    for k in 1..=8 {
        let q: f64 = b.iter().zip(DOP853_C).map(|(b, c)| b * c.powi(k - 1)).sum();
        assert_abs_diff_eq!(q, 1.0 / f64::from(k), epsilon = TOL);
    }
    let mut t3 = 0.0;
    for i in 0..13 {
        for j in 0..13 {
            t3 += b[i] * DOP853_A[i][j] * DOP853_C[j];
        }
    }
    assert_abs_diff_eq!(t3, 1.0 / 6.0, epsilon = TOL);
    // Both error estimators vanish on constants: sum E5 = 0 and sum bhh = sum b = 1.
    assert_abs_diff_eq!(DOP853_E5.iter().sum::<f64>(), 0.0, epsilon = TOL);
    assert_abs_diff_eq!(DOP853_BHH.iter().sum::<f64>(), 1.0, epsilon = TOL);
}
