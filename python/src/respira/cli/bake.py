"""``respira bake``: the engine's breathing as looping glTF clips in an avatar (the ``avatar`` extra).

    respira bake STATE… | --all [--avatar IN.glb|.vrm] [--seconds S] [--fps N] [--seed N]
                 [--no-face] [--suffix TEXT] -o OUT.glb

STATE is ``neutral``, one of the 14 states, or a pattern JSON file. Without ``--avatar`` the
clips go into the default character (built first if the cache has none). docs/engines.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..errors import js_number
from .patterns import presets_option, presets_subject
from .runner import CliError, command

PROG = "respira bake"


def cmd_bake(args: argparse.Namespace) -> int:
    from .. import bake, timeline

    if bool(args.states) == args.all:
        raise CliError("give STATE… or --all (exactly one of them)")
    if args.seconds is not None:
        timeline.check_seconds(args.seconds, "--seconds")
    timeline.check_fps(args.fps, "--fps")
    if not 0 <= args.seed <= 0xFFFFFFFF:
        raise CliError(f"--seed: {args.seed} is not an integer in [0, 4294967295]")
    out = Path(args.output)
    if out.suffix.lower() not in (".glb", ".vrm"):
        raise CliError(f"-o: {str(out)!r} is not a .glb or .vrm file name")
    if not out.parent.is_dir():
        raise CliError(f"-o: the folder {str(out.parent)!r} does not exist")
    avatar = args.avatar
    if avatar is not None and not Path(avatar).is_file():
        raise CliError(f"--avatar: {avatar!r} is not a file")
    if avatar is None:
        from ..avatar import build

        avatar = build.ensure_default(progress=lambda m: print(m, file=sys.stderr, flush=True))
    names = bake.all_states() if args.all else args.states
    subjects = [presets_subject(s, args.presets) for s in names]
    report = bake.bake(
        subjects,
        out,
        avatar=avatar,
        seconds=args.seconds,
        fps=args.fps,
        seed=args.seed,
        face=not args.no_face,
        suffix=args.suffix,
    )
    print("\n".join(report.lines()))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """``respira bake``."""
    p = command(
        sub,
        "bake",
        cmd_bake,
        extra="avatar",
        help="bake states into an avatar as looping glTF clips (Unity, Unreal, Godot, Blender)",
        description="Write the avatar with one glTF animation per state, named after it: LINEAR "
        "morph-weight keys sampled from the engine, a whole number of breaths so that the clip "
        "loops seamlessly, and the state's face where the avatar has the ARKit face units. "
        "See docs/engines.md.",
    )
    p.add_argument("states", metavar="STATE", nargs="*", help="neutral, a state, or a pattern JSON file")
    p.add_argument("--all", action="store_true", help="neutral and the 14 states")
    p.add_argument(
        "--avatar",
        metavar="IN",
        help=".glb or .vrm with breathChest/breathBelly (default: the default character)",
    )
    p.add_argument(
        "--seconds",
        type=float,
        default=None,
        help="least clip length in s, rounded up to the next loop point (default: the study's "
        "video length; 10 for neutral and files)",
    )
    p.add_argument("--fps", type=float, default=30.0, help=f"keys per second of the grid ({js_number(30.0)})")
    p.add_argument("--seed", type=int, default=0, help="the breather's seed (irregular patterns); 0")
    p.add_argument("--no-face", action="store_true", help="breathing only: every other target at its default")
    p.add_argument(
        "--suffix",
        default="",
        metavar="TEXT",
        help="append TEXT to every animation's name (--suffix=-loop: Godot imports the clips looping)",
    )
    p.add_argument("-o", "--output", required=True, metavar="OUT", help=".glb or .vrm to write")
    presets_option(p)
