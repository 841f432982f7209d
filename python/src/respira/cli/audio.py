"""``respira audio``: the breath sounds of a state (issue 14; the ``audio`` extra: scipy).

    respira audio STATE [--speech FILE.json] [--seconds S] [--seed N] [--condition …] -o FILE.wav

STATE is ``neutral``, one of the 14 states or a pattern JSON file, played as ``respira curve``
plays it (its event at its event time); ``--speech`` speaks an utterance from t = 1 s. The WAV is
44.1 kHz, mono, 16-bit, written to a temporary name and renamed, so nothing half-written is left.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from ..library import CONDITIONS, DEFAULT_PRESETS
from .patterns import presets_option, presets_subject
from .runner import CliError, command


def register(sub: argparse._SubParsersAction) -> None:
    p = command(
        sub,
        "audio",
        run,
        extra="audio",
        help="the breath sounds of a state, synthesised from its airflow (WAV)",
        description="Synthesise a state's breath sounds from its airflow: noise through filters, "
        "amplitude ∝ |flow|^0.83, inhalation brighter, silent in suspensions; 44.1 kHz mono 16-bit WAV.",
    )
    p.add_argument("state", metavar="STATE", help="neutral, a state, or a pattern JSON file")
    p.add_argument("--speech", metavar="FILE.json", help="an utterance spoken from t = 1 s")
    p.add_argument("--seconds", type=float, default=None, help="length (default: as respira curve)")
    p.add_argument("--seed", type=int, default=0, help="the noise's seed (default 0)")
    p.add_argument("--condition", choices=CONDITIONS, default="expressive")
    p.add_argument("-o", "--output", required=True, metavar="FILE.wav", help="the WAV file to write")
    presets_option(p)


def write_audio(
    state: str,
    output: Path,
    *,
    seconds=None,
    seed: int = 0,
    speech=None,
    condition="expressive",
    presets: str = DEFAULT_PRESETS,
):
    """Synthesise and write the WAV (shared with ``respira render --audio``); returns its seconds."""
    from ..audio import breath_sound, breathing, write_wav
    from ..timeline import check_seconds
    from ..timeline.spoken import read_utterance

    if seconds is not None:
        check_seconds(seconds, "--seconds")
    if not 0 <= seed <= 0xFFFFFFFF:
        raise CliError(f"--seed: {seed} is not in [0, 4294967295]")
    utterance = read_utterance(speech) if speech is not None else None
    volume, speaking = breathing(presets_subject(state, presets), seconds, utterance, condition=condition)
    sound = breath_sound(volume, seed, speaking)
    output = Path(output)
    if output.is_dir():
        raise CliError(f"-o: {output} is a folder")
    partial = output.with_name(f".{output.name}.partial")
    try:
        write_wav(sound, partial)
        os.replace(partial, output)
    finally:
        partial.unlink(missing_ok=True)
    return sound.seconds


def run(args: argparse.Namespace) -> int:
    seconds = write_audio(
        args.state,
        Path(args.output),
        seconds=args.seconds,
        seed=args.seed,
        speech=args.speech,
        condition=args.condition,
        presets=args.presets,
    )
    print(f"wrote {args.output} ({seconds:.2f} s, 44.1 kHz mono 16-bit)", file=sys.stderr)
    return 0
