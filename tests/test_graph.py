"""Graphs, incidence and Laplacians (eqs. 6, 7, 10) against independent NumPy builds."""

from __future__ import annotations

import numpy as np

import ewfc


def _square() -> np.ndarray:
    return np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def test_topology_edge_lists() -> None:
    assert ewfc.topology_edges("complete", 4).tolist() == [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    assert ewfc.topology_edges("ring", 4).tolist() == [[0, 1], [1, 2], [2, 3], [3, 0]]
    assert ewfc.topology_edges("path", 3).tolist() == [[0, 1], [1, 2]]
    assert ewfc.topology_edges("star", 4).tolist() == [[0, 1], [0, 2], [0, 3]]


def test_incidence_is_signed_and_laplacian_is_its_gram_matrix() -> None:
    f = ewfc.Formation(_square(), [[0, 1], [2, 1], [3, 0], [0, 2]], delta=0.1)
    inc = f.incidence()
    assert inc.shape == (4, 4)
    np.testing.assert_array_equal(inc.sum(axis=0), 0)
    np.testing.assert_array_equal(np.abs(inc).sum(axis=0), 2)
    assert inc[2, 1] == 1 and inc[1, 1] == -1
    degree = np.diag([3, 2, 2, 1])
    adjacency = np.zeros((4, 4))
    for i, j in f.edges:
        adjacency[i, j] = adjacency[j, i] = 1
    np.testing.assert_array_equal(f.laplacian(), degree - adjacency)
    np.testing.assert_array_equal(f.laplacian(), inc @ inc.T)
    w = np.array([0.3, -1.0, 2.0, 0.5])
    np.testing.assert_allclose(f.laplacian(w), inc @ np.diag(w) @ inc.T, atol=1e-15)


def test_desired_distances_follow_eq_17() -> None:
    h = np.random.default_rng(3).uniform(-3, 3, size=(7, 2))
    f = ewfc.Formation(h, "ring", delta=0.01)
    want = [np.linalg.norm(h[i] - h[j]) for i, j in f.edges]
    np.testing.assert_allclose(f.desired_distances, want, rtol=1e-15)
    assert f.n == 7 and f.m == 7
    np.testing.assert_array_equal(f.biases, h)
    np.testing.assert_array_equal(f.alpha, np.full(7, 0.05))
