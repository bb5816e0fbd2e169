//! Exact tuning: eq. (18) is a sum of one term per edge, each zero at the unique root of
//! `d(k) = d*` (eq. 16), so the optimum is found edge by edge with
//! [`crate::edge::gain_for_distance`].

use super::objective::objective;
use super::{Method, Termination, TuneResult};
use crate::edge::gain_for_distance;
use crate::error::{Error, Result};
use crate::formation::Formation;

/// Gains that reproduce every desired distance of `formation` to machine precision.
pub fn tune_exact(formation: &Formation) -> Result<TuneResult> {
    let edges = formation.graph().edges();
    let mut k = Vec::with_capacity(edges.len());
    for (e, &d_star) in formation.desired_distances().iter().enumerate() {
        let ke = gain_for_distance(d_star, formation.delta()).map_err(|err| match err {
            Error::Numerical { reason, .. } => Error::numerical(format!("exact inverse of edge {e} {:?}", edges[e]), reason),
            other => other,
        })?;
        k.push(ke);
    }
    let f_best = objective(formation, &k)?;
    Ok(TuneResult {
        k,
        edges: edges.to_vec(),
        f_best,
        history_best: Vec::new(),
        history_mean: Vec::new(),
        nfev: 1,
        generations: 0,
        seed: None,
        method: Method::Exact,
        termination: Termination::Solved,
        bounds: None,
    })
}
