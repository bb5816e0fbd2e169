"""The paper's four cases (Tables 1-3), rebuilt in the reading notes.

Simulations 1 and 2 use delta = 0.10 and Experiments 1 and 2 delta = 0.15 (erratum 3:
only these values reproduce the printed gains). All graphs are complete; ``printed_k``
follows the complete-graph edge order. Labels such as ``k12`` are the paper's 1-based
names; everything else is 0-based.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ewfc._core import Formation, preset_data, preset_names


@dataclass(frozen=True)
class Preset:
    """One of the paper's cases, with its printed results."""

    name: str
    title: str
    table: int
    biases: np.ndarray
    delta: float
    alpha: float
    printed_k: np.ndarray
    printed_f_best: float
    start: np.ndarray
    """Documented starting poses (N, 3) [x, y, theta], chosen by us so that paths cross
    (the paper's starts are only in its missing figures)."""

    @property
    def formation(self) -> Formation:
        """The case as a :class:`ewfc.Formation` on the complete graph."""
        return Formation(self.biases, "complete", self.delta, self.alpha)

    @property
    def edge_labels(self) -> list[str]:
        """The paper's 1-based edge names, ``k12``, ``k13``, ..., in edge order."""
        n = len(self.biases)
        return [f"k{i + 1}{j + 1}" for i in range(n) for j in range(i + 1, n)]


def names() -> list[str]:
    """Preset names in the paper's order."""
    return list(preset_names())


def get(name: str) -> Preset:
    """The preset called ``name`` (``simulation1``, ``simulation2``, ``experiment1``, ``experiment2``)."""
    data = preset_data(name)
    return Preset(
        name=data["name"],
        title=data["title"],
        table=data["table"],
        biases=np.asarray(data["biases"], dtype=float),
        delta=data["delta"],
        alpha=data["alpha"],
        printed_k=np.asarray(data["printed_k"], dtype=float),
        printed_f_best=data["printed_f_best"],
        start=np.asarray(data["start"], dtype=float),
    )
