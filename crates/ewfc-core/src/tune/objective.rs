//! The tuning objective of eq. (18): `f(x) = (1/M) Σ_e (d*_e - d(k_e))²`.

use crate::edge::equilibrium_distance;
use crate::error::{Error, Result};
use crate::formation::Formation;

/// Squared error `(d* - d(k))²` of one edge, the summand of eq. (18).
#[inline]
pub(crate) fn edge_error2(d_star: f64, delta: f64, k: f64) -> f64 {
    let e = d_star - equilibrium_distance(k, delta);
    e * e
}

/// Mean of already computed squared errors, summed in edge order so that cached and
/// fresh evaluations give the same bits.
#[inline]
pub(crate) fn mean(errors2: &[f64]) -> f64 {
    errors2.iter().sum::<f64>() / errors2.len() as f64
}

/// Eq. (18) for gains `k`, one per edge of `formation`, each finite and `> 0` (eq. 19).
pub fn objective(formation: &Formation, k: &[f64]) -> Result<f64> {
    let desired = formation.desired_distances();
    if k.len() != desired.len() {
        return Err(Error::invalid("k", format!("need one gain per edge ({}), got {}", desired.len(), k.len())));
    }
    for (e, &ke) in k.iter().enumerate() {
        crate::error::require_positive(&format!("k[{e}]"), ke)?;
    }
    let errors2: Vec<f64> = desired.iter().zip(k).map(|(&d, &ke)| edge_error2(d, formation.delta(), ke)).collect();
    Ok(mean(&errors2))
}
