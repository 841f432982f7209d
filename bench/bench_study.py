#!/usr/bin/env python3
"""`respira study analyze` on a small and a large file: is `-o` proportionate?

Simulates the study with 41 and with 20,000 participants, and times (CPU seconds, median of
``--rounds``) reading the file, the analysis and the outputs of ``-o`` (Table 2 files, 15 plots,
the HTML report). The baseline is the same outputs for 41 participants, measured in the same
run: their cost does not depend on N, so the ratio should stay near 1 (target ≤ 1.5×).
A file of two preset sets (41 participants who rated both) is measured against the one-set
file of 41: twice the tables and plots plus the comparison, so about twice (target ≤ 2.5×).

    .venv/bin/python bench/bench_study.py [--rounds 2] [--large 20000]
"""

from __future__ import annotations

import argparse
import resource
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python" / "src"))

from respira.study import data, report, simulate, stats  # noqa: E402


def cpu(f, *args) -> tuple[float, object]:
    t = time.process_time()
    out = f(*args)
    return time.process_time() - t, out


def measure(n: int, folder: Path, rounds: int, presets: tuple[str, ...] = ("paper2010",)) -> dict[str, float]:
    path = folder / f"sim{n}-{len(presets)}.csv"
    with open(path, "w", encoding="utf-8", newline="") as fh:
        data.write(simulate.simulate(n, 1, presets), fh)
    load, analyze, outputs = [], [], []
    for r in range(rounds):
        t, study = cpu(data.load, path)
        load.append(t)
        t, analysis = cpu(stats.analyze if len(presets) == 1 else stats.analyze_sets, study)
        analyze.append(t)
        t, _ = cpu(report.write_outputs, analysis, folder / f"out{n}-{len(presets)}-{r}")
        outputs.append(t)
    return {k: statistics.median(v) for k, v in (("load", load), ("analyze", analyze), ("outputs", outputs))}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=2)
    parser.add_argument("--large", type=int, default=20000)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        small = measure(41, Path(tmp), args.rounds)
        large = measure(args.large, Path(tmp), args.rounds)
        two = measure(41, Path(tmp), args.rounds, ("paper2010", "respira2026"))
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    ratio = large["outputs"] / small["outputs"]
    print("| measurement | value | baseline (same run) | ratio | target | met |")
    print("|---|---:|---:|---:|---|:-:|")
    print(
        f"| `-o` outputs, N = {args.large} | {large['outputs']:.1f} CPU s | {small['outputs']:.1f} CPU s "
        f"(N = 41) | {ratio:.2f}× | ≤ 1.5× | {'yes' if ratio <= 1.5 else 'no'} |"
    )
    print(f"| reading the file, N = {args.large} | {large['load']:.1f} CPU s | — | — | — | — |")
    print(f"| the analysis, N = {args.large} | {large['analyze']:.1f} CPU s | — | — | — | — |")
    two_s, one_s = two["analyze"] + two["outputs"], small["analyze"] + small["outputs"]
    both = two_s / one_s
    print(
        f"| analysis and `-o`, two preset sets (within), N = 41 | {two_s:.1f} CPU s "
        f"| {one_s:.1f} CPU s (one set, N = 41) | {both:.2f}× | ≤ 2.5× | "
        f"{'yes' if both <= 2.5 else 'no'} |"
    )
    print(f"| peak resident memory of the run | {peak:.0f} MB | — | — | — | — |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
