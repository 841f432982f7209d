"""Helpers of the study tests: simulated data sets written in the survey's CSV format, and an
independent reader (the csv module, not respira's loader) for the tests that recompute every
statistic."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from respira.study import data, simulate


def write_simulated(path: Path, participants: int, seed: int) -> Path:
    with open(path, "w", encoding="utf-8", newline="") as f:
        data.write(simulate.simulate(participants, seed), f)
    return path


def independent_pairs(path: Path) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """(control, expressive) per state, read with the csv module; complete pairs only."""
    by: dict[str, dict[str, dict[str, int]]] = {}
    with open(path, encoding="utf-8", newline="") as f:
        for row in csv.DictReader(f):
            by.setdefault(row["state"], {}).setdefault(row["participant"], {})[row["condition"]] = int(
                row["rating"]
            )
    out = {}
    for state, people in by.items():
        done = [v for v in people.values() if len(v) == 2]
        out[state] = (np.array([v["control"] for v in done]), np.array([v["expressive"] for v in done]))
    return out


class study_cli:  # noqa: N801  (used as a module: ``study_cli.main([...])``)
    """``respira study …`` through the one runner of the command line."""

    @staticmethod
    def main(argv: list[str]) -> int:
        from respira.cli import main

        return main(["study", *argv])
