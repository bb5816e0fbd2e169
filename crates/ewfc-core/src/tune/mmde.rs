//! Multi-strategy mutation differential evolution (MMDE), Algorithm 1 of the paper, with
//! the equations it cites: mutation by quarter of the run (eq. 20, erratum 1 of the
//! reading notes: the printed `3G/2` is read `3G/4`), binomial crossover (eq. 21),
//! initialisation in `[k_min, k_max]` (eq. 23), redraw of infeasible components (eq. 24)
//! and greedy selection (eq. 22 / line 39).
//!
//! Algorithm 1 admits two readings of *when* selection takes effect, both offered by
//! [`Selection`]. Objective evaluations reuse each individual's cached per-edge errors
//! for the components a trial inherits, which changes no result, only the cost.

use super::objective::{edge_error2, mean};
use super::{Method, Termination, TuneResult};
use crate::error::{require_finite, Error, Result};
use crate::formation::Formation;
use crate::rng::Rng;

/// When an accepted trial vector replaces its parent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Selection {
    /// Immediately (the default): later individuals of the same generation mutate from
    /// the updated population, and `x_best` is re-found for every individual (line 14
    /// sits inside the loop over `n`). This reading gives f_best of the order the paper
    /// reports (see `BENCHMARKS.md` and the tests against Tables 1-3).
    InPlace,
    /// At the end of the generation: every trial of generation `g` is built from the
    /// population `x^g` and `x_best^g` (the textbook generational DE reading of eq. 22).
    EndOfGeneration,
}

/// The comparison of the selection step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparison {
    /// `f(u) < f(x)`, Algorithm 1 line 39 (the default).
    Strict,
    /// `f(u) <= f(x)`, eq. (22): also accepts equally good trials.
    NonStrict,
}

/// Settings of Algorithm 1; [`Default`] gives the paper's section 6 values.
#[derive(Debug, Clone, PartialEq)]
pub struct MmdeOptions {
    /// Number of generations `G` (paper: 150).
    pub generations: usize,
    /// Population size `N_p` (paper: 30); at least 4, since `r1, r2, r3, n` are distinct.
    pub population: usize,
    /// Amplification factor `F` in `[0, 1]` (paper: 0.5).
    pub f: f64,
    /// Crossover constant `C_R` in `[0, 1]` (paper: 0.5).
    pub cr: f64,
    /// `[k_min, k_max]` of eqs. (23)/(24); `None` picks [`default_bounds`].
    pub bounds: Option<(f64, f64)>,
    /// Seed of the ChaCha8 stream.
    pub seed: u64,
    /// When selection takes effect.
    pub selection: Selection,
    /// Comparison used by selection.
    pub comparison: Comparison,
    /// Stop early once `f_best <= target` (the paper always runs all `G`).
    pub target: Option<f64>,
}

impl Default for MmdeOptions {
    fn default() -> Self {
        MmdeOptions {
            generations: 150,
            population: 30,
            f: 0.5,
            cr: 0.5,
            bounds: None,
            seed: 0,
            selection: Selection::InPlace,
            comparison: Comparison::Strict,
            target: None,
        }
    }
}

impl MmdeOptions {
    /// Checks every setting, naming the field.
    pub fn validate(&self) -> Result<()> {
        if self.generations < 1 {
            return Err(Error::invalid("tuning.generations", "must be >= 1, got 0"));
        }
        if self.population < 4 {
            return Err(Error::invalid(
                "tuning.population",
                format!("must be >= 4 (r1, r2, r3 and n are distinct), got {}", self.population),
            ));
        }
        for (field, v) in [("tuning.F", self.f), ("tuning.CR", self.cr)] {
            require_finite(field, v)?;
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::invalid(field, format!("must be in [0, 1], got {v}")));
            }
        }
        if let Some((lo, hi)) = self.bounds {
            require_finite("tuning.bounds[0]", lo)?;
            require_finite("tuning.bounds[1]", hi)?;
            if !(lo > 0.0 && hi > lo) {
                return Err(Error::invalid("tuning.bounds", format!("need 0 < k_min < k_max, got [{lo}, {hi}]")));
            }
        }
        if let Some(t) = self.target {
            require_finite("tuning.target", t)?;
        }
        Ok(())
    }
}

/// Default `[k_min, k_max]`: `k_min = 1e-3` and `k_max` twice the largest upper bracket
/// `(d* - δ)² + 1/3` of the exact gains (see [`crate::edge::gain_for_distance`]), so the
/// box always contains the optimum, with room, whatever the size of the formation.
/// The paper gives no bounds (erratum 4).
pub fn default_bounds(formation: &Formation) -> (f64, f64) {
    let delta = formation.delta();
    let widest = formation.desired_distances().iter().fold(0.0f64, |acc, &d| acc.max(d - delta));
    (1e-3, 2.0 * (widest * widest + 1.0 / 3.0))
}

/// The mutation strategy of eq. (20) for generation `g` (1-based) of `big_g`.
fn strategy(g: usize, big_g: usize, f: f64) -> (bool, f64) {
    // (uses x_best as base, scale of the difference vector)
    if 4 * g <= big_g {
        (true, f)
    } else if 2 * g <= big_g {
        (false, 1.0 - f)
    } else if 4 * g <= 3 * big_g {
        (true, 1.0 - f)
    } else {
        (false, f)
    }
}

/// Population state: positions and cached per-edge squared errors, `N_p x D` row-major.
struct Population {
    x: Vec<f64>,
    err2: Vec<f64>,
    fit: Vec<f64>,
    dim: usize,
}

impl Population {
    fn row<'a>(v: &'a [f64], n: usize, dim: usize) -> &'a [f64] {
        &v[n * dim..(n + 1) * dim]
    }

    fn set(&mut self, n: usize, x: &[f64], err2: &[f64], fit: f64) {
        let d = self.dim;
        self.x[n * d..(n + 1) * d].copy_from_slice(x);
        self.err2[n * d..(n + 1) * d].copy_from_slice(err2);
        self.fit[n] = fit;
    }
}

/// Index of the smallest fitness, the lowest index on ties.
fn argmin(fit: &[f64]) -> usize {
    let mut best = 0;
    for (n, &f) in fit.iter().enumerate().skip(1) {
        if f < fit[best] {
            best = n;
        }
    }
    best
}

/// Runs Algorithm 1 on `formation`. `should_stop` is polled once per generation; when
/// it returns true the run ends with [`Error::Interrupted`].
pub fn tune_mmde(formation: &Formation, options: &MmdeOptions, should_stop: &mut dyn FnMut() -> bool) -> Result<TuneResult> {
    options.validate()?;
    let (k_min, k_max) = options.bounds.unwrap_or_else(|| default_bounds(formation));
    let desired = formation.desired_distances();
    let delta = formation.delta();
    let dim = desired.len();
    let np = options.population;
    let big_g = options.generations;
    let mut rng = Rng::new(options.seed);

    // Lines 5-9: initialisation by eq. (23).
    let mut pop = Population { x: vec![0.0; np * dim], err2: vec![0.0; np * dim], fit: vec![0.0; np], dim };
    for n in 0..np {
        for m in 0..dim {
            let k = rng.uniform_in(k_min, k_max);
            pop.x[n * dim + m] = k;
            pop.err2[n * dim + m] = edge_error2(desired[m], delta, k);
        }
        pop.fit[n] = mean(Population::row(&pop.err2, n, dim));
    }
    let mut nfev = np;
    let mut history_best = Vec::with_capacity(big_g + 1);
    let mut history_mean = Vec::with_capacity(big_g + 1);
    let record = |fit: &[f64], hb: &mut Vec<f64>, hm: &mut Vec<f64>| {
        hb.push(fit[argmin(fit)]);
        hm.push(fit.iter().sum::<f64>() / fit.len() as f64);
    };
    record(&pop.fit, &mut history_best, &mut history_mean);

    let mut next = Population { x: pop.x.clone(), err2: pop.err2.clone(), fit: pop.fit.clone(), dim };
    let mut trial = vec![0.0; dim];
    let mut trial_err2 = vec![0.0; dim];
    // Indices of a trial's new components; one spare slot for the branch-free append.
    let mut fresh = vec![0usize; dim + 1];
    let mut best = argmin(&pop.fit);
    let mut termination = Termination::GenerationLimit;
    let mut generations = 0;

    for g in 1..=big_g {
        if should_stop() {
            return Err(Error::Interrupted { completed: g - 1, total: big_g, unit: "generations" });
        }
        let (from_best, scale) = strategy(g, big_g, options.f);
        if options.selection == Selection::EndOfGeneration {
            next.x.copy_from_slice(&pop.x);
            next.err2.copy_from_slice(&pop.err2);
            next.fit.copy_from_slice(&pop.fit);
        }
        for n in 0..np {
            // Line 13: r1, r2, r3 distinct and different from n.
            let r1 = loop {
                let r = rng.below(np);
                if r != n {
                    break r;
                }
            };
            let r2 = loop {
                let r = rng.below(np);
                if r != n && r != r1 {
                    break r;
                }
            };
            let r3 = loop {
                let r = rng.below(np);
                if r != n && r != r1 && r != r2 {
                    break r;
                }
            };
            let base = if from_best { best } else { r1 };
            let xb = Population::row(&pop.x, base, dim);
            let x2 = Population::row(&pop.x, r2, dim);
            let x3 = Population::row(&pop.x, r3, dim);
            let xn = Population::row(&pop.x, n, dim);
            let en = Population::row(&pop.err2, n, dim);
            // Lines 25-37: crossover (eq. 21), mutant components (eq. 20) only where
            // taken, and redraw of infeasible ones (eq. 24). The coin flips of the
            // crossover are unpredictable by design, so the first pass makes the random
            // draws in component order and picks each component without a branch: the
            // flip goes through `black_box` into a bit mask, which keeps the compiler
            // from turning the pick back into a (mispredicted) jump; the same holds
            // for the test of eq. (24), made on the picked value. It lists the new
            // components; the second pass evaluates them, independent d(k) evaluations
            // that the CPU overlaps. All slices have length `dim` (no bounds checks).
            let m_rand = rng.below(dim);
            let (trial, trial_err2, desired) = (&mut trial[..dim], &mut trial_err2[..dim], &desired[..dim]);
            let (xb, x2, x3, xn, en) = (&xb[..dim], &x2[..dim], &x3[..dim], &xn[..dim], &en[..dim]);
            let fresh = &mut fresh[..=dim];
            let mut fresh_len = 0;
            for m in 0..dim {
                let take = (rng.uniform() <= options.cr) | (m == m_rand);
                let mask = std::hint::black_box(u64::from(take)).wrapping_neg();
                let v = xb[m] + scale * (x2[m] - x3[m]);
                let mut t = f64::from_bits((v.to_bits() & mask) | (xn[m].to_bits() & !mask));
                // Members of the population are positive, so `t <= 0` means a taken,
                // infeasible mutant component: the rare, predictable branch of eq. (24).
                if t <= 0.0 {
                    t = rng.uniform_in(k_min, k_max);
                }
                trial[m] = t;
                trial_err2[m] = en[m];
                fresh[fresh_len] = m;
                fresh_len += (mask & 1) as usize;
            }
            for &m in &fresh[..fresh_len] {
                trial_err2[m] = edge_error2(desired[m], delta, trial[m]);
            }
            let f_trial = mean(trial_err2);
            nfev += 1;
            // Lines 38-43: selection (eq. 22).
            let accept = match options.comparison {
                Comparison::Strict => f_trial < pop.fit[n],
                Comparison::NonStrict => f_trial <= pop.fit[n],
            };
            if accept {
                match options.selection {
                    Selection::InPlace => {
                        pop.set(n, trial, trial_err2, f_trial);
                        if f_trial < pop.fit[best] || (f_trial == pop.fit[best] && n < best) {
                            best = n;
                        }
                    }
                    Selection::EndOfGeneration => next.set(n, trial, trial_err2, f_trial),
                }
            }
        }
        if options.selection == Selection::EndOfGeneration {
            std::mem::swap(&mut pop, &mut next);
            best = argmin(&pop.fit);
        }
        record(&pop.fit, &mut history_best, &mut history_mean);
        generations = g;
        if options.target.is_some_and(|t| pop.fit[best] <= t) {
            termination = Termination::TargetReached;
            break;
        }
    }

    // Lines 46-47: report the best individual.
    Ok(TuneResult {
        k: Population::row(&pop.x, best, dim).to_vec(),
        edges: formation.graph().edges().to_vec(),
        f_best: pop.fit[best],
        history_best,
        history_mean,
        nfev,
        generations,
        seed: Some(options.seed),
        method: Method::Mmde,
        termination,
        bounds: Some((k_min, k_max)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quarter_schedule_follows_eq_20_with_erratum_1() {
        let phases: Vec<(bool, f64)> = [1, 37, 38, 75, 76, 112, 113, 150].iter().map(|&g| strategy(g, 150, 0.3)).collect();
        assert_eq!(
            phases,
            vec![(true, 0.3), (true, 0.3), (false, 0.7), (false, 0.7), (true, 0.7), (true, 0.7), (false, 0.3), (false, 0.3)]
        );
    }

    #[test]
    fn options_are_validated() {
        let bad = |o: MmdeOptions| o.validate().unwrap_err().to_string();
        assert!(bad(MmdeOptions { f: 1.5, ..Default::default() }).starts_with("tuning.F: must be in [0, 1], got 1.5"));
        assert!(bad(MmdeOptions { cr: f64::NAN, ..Default::default() }).starts_with("tuning.CR"));
        assert!(bad(MmdeOptions { population: 3, ..Default::default() }).starts_with("tuning.population"));
        assert!(bad(MmdeOptions { generations: 0, ..Default::default() }).starts_with("tuning.generations"));
        assert!(bad(MmdeOptions { bounds: Some((0.0, 1.0)), ..Default::default() }).starts_with("tuning.bounds"));
    }
}
