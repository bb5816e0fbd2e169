"""The ``ewfc`` command line.

``ewfc tune`` tunes the gains of a paper preset or of biases read from a file and prints
them as a table (or JSON). Bad input ends with a one-line ``ewfc: error: ...`` message
and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from ewfc import presets
from ewfc._core import Formation, InputError, NumericalError, TuneResult
from ewfc.tuning import METHODS, tune


def _load_biases(path: Path) -> np.ndarray:
    """Biases from ``.npy``, ``.json`` (a list of [x, y]) or text/CSV with two columns."""
    if path.suffix == ".npy":
        return np.load(path)
    if path.suffix == ".json":
        return np.asarray(json.loads(path.read_text()), dtype=float)
    delimiter = "," if path.suffix == ".csv" else None
    return np.atleast_2d(np.loadtxt(path, delimiter=delimiter, dtype=float))


def _formation(args: argparse.Namespace) -> tuple[Formation, presets.Preset | None]:
    if args.biases is not None:
        biases = _load_biases(Path(args.biases))
        formation = Formation(biases, args.topology, args.delta if args.delta is not None else 0.15, args.alpha)
        return formation, None
    preset = presets.get(args.preset)
    delta = preset.delta if args.delta is None else args.delta
    formation = Formation(preset.biases, args.topology, delta, args.alpha)
    as_printed = args.topology == "complete" and delta == preset.delta and args.alpha == preset.alpha
    return formation, preset if as_printed else None


def _mmde_options(args: argparse.Namespace) -> dict[str, Any]:
    options: dict[str, Any] = {
        "generations": args.generations,
        "population": args.population,
        "F": args.F,
        "CR": args.CR,
        "seed": args.seed,
        "selection": args.selection,
    }
    if args.bounds is not None:
        options["bounds"] = tuple(args.bounds)
    return options


def _result_json(result: TuneResult, formation: Formation) -> dict[str, Any]:
    return {
        "method": result.method,
        "edges": result.edges.tolist(),
        "k": result.k.tolist(),
        "desired_distances": formation.desired_distances.tolist(),
        "delta": formation.delta,
        "f_best": result.f_best,
        "nfev": result.nfev,
        "generations": result.generations,
        "seed": result.seed,
        "bounds": result.bounds,
        "message": result.message,
        "history_best": result.history_best.tolist(),
    }


def _print_table(result: TuneResult, formation: Formation, preset: presets.Preset | None) -> None:
    header = f"{'edge':>8} {'d* (m)':>10} {'k':>12}"
    if preset is not None:
        header += f" {'paper':>6} {'k (paper)':>10} {'diff':>10}"
    print(header)
    for e, ((i, j), d, k) in enumerate(zip(result.edges, formation.desired_distances, result.k)):
        row = f"{f'({i}, {j})':>8} {d:10.4f} {k:12.6f}"
        if preset is not None:
            printed = preset.printed_k[e]
            row += f" {preset.edge_labels[e]:>6} {printed:10.4f} {k - printed:+10.1e}"
        print(row)
    seed = "" if result.seed is None else f", seed {result.seed}"
    print(f"method {result.method}: f_best = {result.f_best:.4e}, nfev = {result.nfev}{seed} ({result.message})")
    if preset is not None:
        print(f"paper ({preset.title}, Table {preset.table}): f_best = {preset.printed_f_best:.4e}; edges k12.. are 1-based")


def _cmd_tune(args: argparse.Namespace) -> int:
    formation, preset = _formation(args)
    if args.method == "mmde":
        result = tune(formation, "mmde", **_mmde_options(args))
    else:
        result = tune(formation, "exact")
    if args.json:
        print(json.dumps(_result_json(result, formation), indent=2))
    else:
        _print_table(result, formation, preset)
    return 0


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ewfc", description="Edge-weighted consensus formation control.")
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("tune", help="tune the edge gains k_ij of a formation")
    source = t.add_mutually_exclusive_group()
    source.add_argument("--preset", choices=presets.names(), default="experiment2", help="a paper case (default: experiment2)")
    source.add_argument("--biases", metavar="FILE", help="biases, one robot per row x y (.csv, .txt, .json, .npy)")
    t.add_argument("--topology", default="complete", choices=["complete", "ring", "path", "star"])
    t.add_argument("--delta", type=float, default=None, help="safety distance (m); default: the preset's, else 0.15")
    t.add_argument("--alpha", type=float, default=0.05, help="inter-robot influence (default 0.05)")
    t.add_argument("--method", choices=METHODS, default="exact")
    t.add_argument("--generations", type=int, default=150)
    t.add_argument("--population", type=int, default=30)
    t.add_argument("--F", type=float, default=0.5)
    t.add_argument("--CR", type=float, default=0.5)
    t.add_argument("--seed", type=int, default=None, help="MMDE seed (default: a fresh one, printed)")
    t.add_argument("--bounds", type=float, nargs=2, metavar=("K_MIN", "K_MAX"))
    t.add_argument("--selection", choices=["in_place", "end_of_generation"], default="in_place")
    t.add_argument("--json", action="store_true", help="print the result as JSON")
    t.set_defaults(run=_cmd_tune)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``ewfc`` command; returns the exit status."""
    parser = _parser()
    args = parser.parse_args(argv)
    try:
        return int(args.run(args))
    except (InputError, NumericalError, OSError, ValueError) as err:
        print(f"ewfc: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("ewfc: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
