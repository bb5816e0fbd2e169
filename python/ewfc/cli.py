"""The ``ewfc`` command line.

``ewfc reproduce`` runs the paper's four cases into a report; ``ewfc tune`` tunes the
gains of a paper preset or of biases read from a file and prints them as a table (or
JSON); ``ewfc simulate`` tunes and simulates, with figures and an animation on request. Bad input ends with a one-line ``ewfc: error: ...`` message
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
from ewfc.simulation import SIM_DEFAULTS, simulate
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


def _cmd_simulate(args: argparse.Namespace) -> int:
    formation, _ = _formation(args)
    gains = tune(formation, "mmde", **_mmde_options(args)) if args.method == "mmde" else tune(formation, "exact")
    initial = presets.get(args.preset).start if args.biases is None else None
    sim = simulate(formation, gains, initial, duration=args.duration, dt=args.dt, integrator=args.integrator)
    metrics = sim.metrics.as_dict()
    if args.json:
        print(json.dumps({"k": gains.k.tolist(), "metrics": metrics}, indent=2))
    else:
        _print_metrics(metrics, formation.delta)
    if args.plot is not None:
        from ewfc import plotting

        written = plotting.save_all(sim, formation, [gains] if gains.method == "mmde" else [], Path(args.plot),
                                    "run", SIM_DEFAULTS["v_max"], SIM_DEFAULTS["w_max"], formation.delta)
        print(f"figures: {len(written)} files in {args.plot}")
    if args.animate is not None:
        from ewfc import plotting

        plotting.animate(sim, formation, Path(args.animate))
        print(f"animation: {args.animate}")
    return 0


def _print_metrics(m: dict[str, Any], delta: float) -> None:
    settle = "not settled" if m["settling_time"] is None else f"{m['settling_time']:.2f} s"
    print(f"reached: {'yes' if m['success'] else 'no'} (settling {settle}, tolerance {m['settle_tol']} m)")
    print(f"final shape error: Procrustes RMS {m['final_procrustes_rms']:.3e} m, max pair {m['final_max_distance_error']:.3e} m")
    print(f"min distance {m['min_distance']:.4f} m (delta {delta}) at t = {m['min_distance_time']:.2f} s, robots {tuple(m['min_distance_pair'])}")


def _cmd_reproduce(args: argparse.Namespace) -> int:
    from ewfc.report import reproduce

    cases = reproduce(args.out, seeds=range(args.seeds), animate=args.animate, progress=not args.no_progress)
    print(f"{'case':<14} {'exact=paper':>11} {'mmde=paper':>10} {'reached':>7} {'settle (s)':>10} {'min dist':>8}")
    for c in cases:
        m = c.sim_mmde.metrics
        settle = "-" if m.settling_time is None else f"{m.settling_time:.1f}"
        print(
            f"{c.preset.title:<14} {'yes' if c.exact_matches else 'NO':>11} {f'{sum(c.mmde_matches)}/{len(c.mmde)}':>10} "
            f"{'yes' if m.success else 'NO':>7} {settle:>10} {m.min_distance:8.3f}"
        )
    print(f"report: {Path(args.out) / 'report.md'}")
    ok = all(c.exact_matches and all(c.mmde_matches) and c.sim_mmde.metrics.success for c in cases)
    return 0 if ok else 1


def _add_formation_args(p: argparse.ArgumentParser) -> None:
    source = p.add_mutually_exclusive_group()
    source.add_argument("--preset", choices=presets.names(), default="experiment2", help="a paper case (default: experiment2)")
    source.add_argument("--biases", metavar="FILE", help="biases, one robot per row x y (.csv, .txt, .json, .npy)")
    p.add_argument("--topology", default="complete", choices=["complete", "ring", "path", "star"])
    p.add_argument("--delta", type=float, default=None, help="safety distance (m); default: the preset's, else 0.15")
    p.add_argument("--alpha", type=float, default=0.05, help="inter-robot influence (default 0.05)")
    p.add_argument("--method", choices=METHODS, default="exact")
    p.add_argument("--generations", type=int, default=150)
    p.add_argument("--population", type=int, default=30)
    p.add_argument("--F", type=float, default=0.5)
    p.add_argument("--CR", type=float, default=0.5)
    p.add_argument("--seed", type=int, default=None, help="MMDE seed (default: a fresh one, printed)")
    p.add_argument("--bounds", type=float, nargs=2, metavar=("K_MIN", "K_MAX"))
    p.add_argument("--selection", choices=["in_place", "end_of_generation"], default="in_place")
    p.add_argument("--json", action="store_true", help="print the result as JSON")


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ewfc", description="Edge-weighted consensus formation control.")
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("tune", help="tune the edge gains k_ij of a formation")
    _add_formation_args(t)
    t.set_defaults(run=_cmd_tune)
    s = sub.add_parser("simulate", help="tune, then simulate the robots driving into the formation")
    _add_formation_args(s)
    s.add_argument("--duration", type=float, default=60.0, help="simulated time (s)")
    s.add_argument("--dt", type=float, default=0.01, help="integration step (s)")
    s.add_argument("--integrator", choices=["euler", "rk4"], default="euler")
    s.add_argument("--plot", metavar="DIR", help="write the figures (PNG and SVG) into DIR")
    s.add_argument("--animate", metavar="FILE", help="write an animation (.gif, or .mp4 with ffmpeg)")
    s.set_defaults(run=_cmd_simulate)
    r = sub.add_parser("reproduce", help="the paper's four cases: tables, runs and figures in a report")
    r.add_argument("--out", default="ewfc-output", help="output folder (default: ewfc-output)")
    r.add_argument("--seeds", type=int, default=5, help="MMDE seeds per case (default 5)")
    r.add_argument("--animate", action="store_true", help="also write a GIF per case")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.set_defaults(run=_cmd_reproduce)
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
