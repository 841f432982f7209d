"""The renderer's commands (``respira render``, ``respira study render|verify``): the ``render``
extra.

    respira render STATE [--condition control|expressive] [-o FILE.mp4] [--size WxH] [--fps N]
                         [--seconds S] [--seed N] [--no-idle] [--chromium PATH] [--gl NAME]
    respira study render [--out DIR] [--size WxH] [--fps N] [--workers N] [--states a,b,…]
                         [--seconds S] [--seed N] [--no-idle] [--no-extras] [--chromium PATH]
                         [--gl llvmpipe|swiftshader]
    respira study verify DIR [--allow-short] [--states a,b,…] [--plots DIR] [--json]

Exit codes as everywhere (:mod:`respira.cli.runner`): 0 done (for verify: every video shows
what its pattern says), 1 verify found a video that does not, 2 bad input or a failure, 130
interrupted (unfinished videos are removed).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..library import DEFAULT_PRESETS, PRESET_SETS
from ..render.browser import GL
from ..render.render import DEFAULT_FPS
from ..render.render import DEFAULT_SIZE as _SIZE
from .runner import EXIT_FAILED, EXIT_OK, CliError, Interrupted, command

DEFAULT_SIZE = "x".join(map(str, _SIZE))


def _common(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--size", default=DEFAULT_SIZE, help=f"WIDTHxHEIGHT in pixels, even (default {DEFAULT_SIZE})"
    )
    p.add_argument("--fps", type=float, default=DEFAULT_FPS, help="frames per second (default 30)")
    p.add_argument(
        "--seconds",
        type=float,
        default=None,
        help="render only the first S seconds (default: the study's whole length)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the idle motion (default 0)")
    p.add_argument(
        "--presets",
        choices=PRESET_SETS,
        default=DEFAULT_PRESETS,
        help="the preset set: paper2010 (the paper's, default) or respira2026 (spec/presets/)",
    )
    p.add_argument(
        "--no-idle", dest="idle", action="store_false", help="no idle motion (not as in the study)"
    )
    p.add_argument(
        "--model",
        type=Path,
        default=None,
        help="stage this character (.glb/.vrm with breathing targets) instead of the default one",
    )
    p.add_argument(
        "--chromium",
        default=None,
        help="the Chromium executable (default: $RESPIRA_CHROMIUM, /usr/bin/chromium, …)",
    )
    p.add_argument(
        "--gl",
        default=None,
        choices=tuple(GL),
        help="the CPU rasteriser of WebGL (default: $RESPIRA_GL, else llvmpipe)",
    )


def register(sub: argparse._SubParsersAction) -> None:
    """``respira render``."""
    r = command(
        sub,
        "render",
        _render,
        extra="render",
        help="render one stimulus (a state, control or expressive) to an H.264 MP4",
        description="Render one stimulus of the study: the "
        "viewer's render mode in headless Chromium, encoded with libx264 (docs/rendering.md).",
    )
    r.add_argument("state", help="one of the 14 states of the study")
    r.add_argument("--condition", default="expressive", help="control or expressive (default expressive)")
    r.add_argument(
        "-o",
        "--output",
        type=Path,
        default=None,
        help="the .mp4 to write (default out/stimuli/<state>_<condition>.mp4)",
    )
    r.add_argument(
        "--audio",
        action="store_true",
        help="mux the breath sounds (respira audio, AAC) into the MP4; the study's videos stay silent",
    )
    _common(r)


def register_study(ss: argparse._SubParsersAction) -> None:
    """``respira study render`` and ``respira study verify``."""
    sr = command(
        ss,
        "render",
        _study_render,
        extra="render",
        help="render the 28 stimuli (H.264 MP4), side-by-side pairs, contact sheet, volume plots",
    )
    sr.add_argument("--out", type=Path, default=Path("out/stimuli"), help="folder (default out/stimuli)")
    sr.add_argument(
        "--workers", type=int, default=2, help="browsers rendering at once (default 2; each about 0.6 GB)"
    )
    sr.add_argument("--states", default=None, help="only these states (comma-separated)")
    sr.add_argument(
        "--no-extras",
        dest="extras",
        action="store_false",
        help="only the 28 videos (no pairs, contact sheet or plots)",
    )
    _common(sr)
    sv = command(
        ss,
        "verify",
        _study_verify,
        extra="render",
        help="measure each rendered video from its pixels and check it against its pattern",
    )
    sv.add_argument("folder", type=Path, help="the folder of <state>_<condition>.mp4 videos")
    sv.add_argument(
        "--allow-short", action="store_true", help="accept videos shorter than the study's length"
    )
    sv.add_argument("--states", default=None, help="only these states (comma-separated)")
    sv.add_argument("--plots", type=Path, default=None, help="write the measured signals as PNGs here")
    sv.add_argument("--json", action="store_true", help="print the results as JSON")
    sv.add_argument(
        "--presets",
        choices=PRESET_SETS,
        default=None,
        help="the preset set the videos show (default: what the folder's manifest.json says, "
        "else paper2010); one the manifest contradicts is an error",
    )


def _states(text: str | None) -> list[str] | None:
    from ..render import render as R

    if not text:
        return None
    names = [x.strip() for x in text.split(",") if x.strip()]
    for n in names:
        R.check_state(n)
    return names


def _render(args) -> int:
    from ..render import render as R
    from ..render.progress import ProgressLine

    job = R.Job(
        args.state,
        args.condition,
        args.output or Path("out/stimuli") / f"{args.state}_{args.condition}.mp4",
        R.parse_size(args.size),
        args.fps,
        args.seconds,
        args.seed,
        args.idle,
        args.presets,
    )
    job = job.checked()
    progress = ProgressLine(total_frames=job.frames)
    try:
        R.render_one(job, chromium=args.chromium, gl=args.gl, progress=progress, model=args.model)
        if args.audio:  # issue 14: the breath sounds of the same stimulus, t = 0 at the first frame
            from ..audio.mux import add_audio

            add_audio(job.path, job.state, job.condition, job.duration, args.seed, job.presets)
    except KeyboardInterrupt:
        raise Interrupted("interrupted (unfinished videos were removed)") from None
    finally:
        progress.finish()
    return EXIT_OK


def _study_render(args) -> int:
    from ..render import render as R
    from ..render.progress import ProgressLine
    from ..render.study import render_study, study_jobs

    size = R.parse_size(args.size)
    states = _states(args.states)
    if args.workers < 1 or args.workers > 8:
        raise CliError(f"workers: {args.workers} is outside 1…8")
    jobs = [
        j.checked()
        for j in study_jobs(
            args.out,
            size=size,
            fps=args.fps,
            states=states,
            seconds=args.seconds,
            seed=args.seed,
            idle=args.idle,
            presets=args.presets,
        )
    ]
    progress = ProgressLine(total_frames=sum(j.frames for j in jobs))
    try:
        result = render_study(
            args.out,
            size=size,
            fps=args.fps,
            states=states,
            seconds=args.seconds,
            seed=args.seed,
            idle=args.idle,
            workers=args.workers,
            chromium=args.chromium,
            gl=args.gl,
            extras=args.extras,
            progress=progress,
            note=progress.note,
            model=args.model,
            presets=args.presets,
        )
    except KeyboardInterrupt:
        raise Interrupted("interrupted (unfinished videos were removed)") from None
    finally:
        progress.finish()
    seconds = sum(v.job.duration for v in result.videos)
    print(
        f"respira: {len(result.videos)} videos of {args.presets} ({seconds:g} s of video, "
        f"{result.frames} frames at {size[0]}x{size[1]}) in {result.elapsed:.1f} s → {result.folder}"
        + ("; pairs/, contact-sheet.png, plots/" if args.extras else ""),
        file=sys.stderr,
    )
    return EXIT_OK


def _study_verify(args) -> int:
    from ..render import verify

    states = _states(args.states)
    results = verify.verify_folder(
        args.folder,
        allow_short=args.allow_short,
        states=states,
        progress=lambda name: print(f"measuring {name}…", file=sys.stderr),
        presets=args.presets,
    )
    if args.plots:
        verify.plot_results(results, args.plots)
    print(verify.to_json(results) if args.json else verify.table(results))
    return EXIT_OK if all(r.ok for r in results) else EXIT_FAILED
