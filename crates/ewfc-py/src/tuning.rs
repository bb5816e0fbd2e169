//! Gain tuning: `tune_exact` and `tune_mmde` (Algorithm 1), returning `TuneResult`.

use crate::errors::input;
use crate::formation::{edges_array, PyFormation};
use crate::guard::detached;
use ewfc_core::{tune_exact as core_exact, tune_mmde as core_mmde, Comparison, MmdeOptions, Selection, TuneResult};
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;

pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyTuneResult>()?;
    m.add_function(wrap_pyfunction!(tune_exact, m)?)?;
    m.add_function(wrap_pyfunction!(tune_mmde, m)?)?;
    Ok(())
}

/// Result of a tuning run, modelled on scipy's `OptimizeResult` (`x`/`fun`/`nit` are
/// aliases of `k`/`f_best`/`generations`).
#[pyclass(module = "ewfc._core", name = "TuneResult", frozen, get_all)]
pub struct PyTuneResult {
    /// Gains, one per edge, shape (M,).
    k: Py<PyArray1<f64>>,
    /// The edges the gains belong to, shape (M, 2).
    edges: Py<PyArray2<i64>>,
    /// Objective (eq. 18) at `k`.
    f_best: f64,
    /// Best objective after each generation (entry 0: initial population).
    history_best: Py<PyArray1<f64>>,
    /// Mean objective after each generation.
    history_mean: Py<PyArray1<f64>>,
    /// Objective evaluations.
    nfev: usize,
    /// Generations run.
    generations: usize,
    /// Seed used (None for `exact`).
    seed: Option<u64>,
    /// `"exact"` or `"mmde"`.
    method: &'static str,
    /// Why the run stopped.
    message: &'static str,
    /// `(k_min, k_max)` used by MMDE.
    bounds: Option<(f64, f64)>,
}

#[pymethods]
impl PyTuneResult {
    #[getter]
    fn x(&self, py: Python<'_>) -> Py<PyArray1<f64>> {
        self.k.clone_ref(py)
    }

    #[getter]
    fn fun(&self) -> f64 {
        self.f_best
    }

    #[getter]
    fn nit(&self) -> usize {
        self.generations
    }

    fn __repr__(&self) -> String {
        format!(
            "TuneResult(method={:?}, f_best={:e}, generations={}, nfev={}, seed={}, message={:?})",
            self.method,
            self.f_best,
            self.generations,
            self.nfev,
            self.seed.map_or_else(|| "None".to_string(), |s| s.to_string()),
            self.message
        )
    }
}

fn wrap(py: Python<'_>, r: TuneResult) -> PyResult<PyTuneResult> {
    Ok(PyTuneResult {
        k: PyArray1::from_vec(py, r.k).unbind(),
        edges: edges_array(py, &r.edges)?.unbind(),
        f_best: r.f_best,
        history_best: PyArray1::from_vec(py, r.history_best).unbind(),
        history_mean: PyArray1::from_vec(py, r.history_mean).unbind(),
        nfev: r.nfev,
        generations: r.generations,
        seed: r.seed,
        method: r.method.name(),
        message: r.termination.describe(),
        bounds: r.bounds,
    })
}

/// Exact gains: each edge's d(k) = d* inverted to machine precision.
#[pyfunction]
fn tune_exact(py: Python<'_>, formation: &PyFormation) -> PyResult<PyTuneResult> {
    let f = &formation.inner;
    let r = detached(py, |_| core_exact(f))?;
    wrap(py, r)
}

/// MMDE (Algorithm 1). `selection` is `"in_place"` (default) or `"end_of_generation"`,
/// `comparison` `"strict"` (line 39, default) or `"non_strict"` (eq. 22).
#[pyfunction]
#[pyo3(signature = (formation, *, generations = 150, population = 30, F = 0.5, CR = 0.5, bounds = None,
                    seed = 0, selection = "in_place", comparison = "strict", target = None))]
#[allow(non_snake_case, clippy::too_many_arguments)]
fn tune_mmde(
    py: Python<'_>,
    formation: &PyFormation,
    generations: usize,
    population: usize,
    F: f64,
    CR: f64,
    bounds: Option<(f64, f64)>,
    seed: u64,
    selection: &str,
    comparison: &str,
    target: Option<f64>,
) -> PyResult<PyTuneResult> {
    let selection = match selection {
        "in_place" => Selection::InPlace,
        "end_of_generation" => Selection::EndOfGeneration,
        other => return Err(input(py, "tuning.selection", format!("must be in_place or end_of_generation, got {other:?}"))),
    };
    let comparison = match comparison {
        "strict" => Comparison::Strict,
        "non_strict" => Comparison::NonStrict,
        other => return Err(input(py, "tuning.comparison", format!("must be strict or non_strict, got {other:?}"))),
    };
    let options = MmdeOptions { generations, population, f: F, cr: CR, bounds, seed, selection, comparison, target };
    let f = &formation.inner;
    let r = detached(py, |should_stop| core_mmde(f, &options, should_stop))?;
    wrap(py, r)
}
