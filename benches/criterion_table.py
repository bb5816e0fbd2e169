"""Markdown table of criterion medians from ``target/criterion``.

    python benches/criterion_table.py [--baseline NAME] [--filter SUBSTRING ...]

Reads ``<group>/<function>/<size>/<baseline>/estimates.json`` (``new`` is the latest
run; ``--baseline main`` reads a saved baseline) and prints the median time per
iteration with its 95% confidence interval, one row per benchmark id.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path


def fmt(ns: float) -> str:
    for unit, scale in (("s", 1e9), ("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", default="target/criterion", type=Path)
    parser.add_argument("--baseline", default="new")
    parser.add_argument("--filter", nargs="*", default=[], help="keep ids containing any of these")
    args = parser.parse_args()
    rows = []
    for estimates in sorted(args.root.glob(f"**/{args.baseline}/estimates.json")):
        bench = json.loads((estimates.parent / "benchmark.json").read_text())
        if args.filter and not any(f in bench["full_id"] for f in args.filter):
            continue
        median = json.loads(estimates.read_text())["median"]
        ci = median["confidence_interval"]
        rows.append((bench["full_id"], median["point_estimate"], ci["lower_bound"], ci["upper_bound"]))
    if not rows:
        print(f"no criterion results for baseline {args.baseline!r} under {args.root}", file=sys.stderr)
        return 1
    print("| benchmark id | median | 95% CI |")
    print("|---|---:|---:|")
    for full_id, point, lo, hi in rows:
        print(f"| `{full_id}` | {fmt(point)} | {fmt(lo)} – {fmt(hi)} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
