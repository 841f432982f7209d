"""``respira avatar …`` (also ``python -m respira.avatar …``).

    build [-o PATH] [--force] [--contact PNG]   build the default character (.glb)
    add-breathing IN -o OUT [--replace]         add breathChest/breathBelly to a rigged humanoid
    path                                        print where the cached default character is
    contact [GLB] -o PNG                        render the contact sheet of a character
    validate FILE…                              run the Khronos glTF-Validator

Bad input ends with exit code 2 and a one-line message on stderr.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from ..errors import RespiraError

EXIT_USAGE = 2
PROG = "respira avatar"


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: {message} (see {self.prog} --help)\n")


def _say(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def cmd_build(args: argparse.Namespace) -> int:
    from . import build

    target = Path(args.output) if args.output else build.default_path()
    if (not args.force and target.is_file() and build.cached_stamp(target) == build.recipe_stamp()):
        print(f"{target} is up to date (use --force to rebuild)")
    else:
        report = build.build(target, progress=None if args.quiet else _say)
        print("\n".join(report.lines()))
    if args.contact:
        from .contact import contact_sheet

        print(f"contact sheet: {contact_sheet(target, args.contact)}")
    return 0


def cmd_add(args: argparse.Namespace) -> int:
    from .addbreathing import add_breathing

    report = add_breathing(args.input, args.output, replace=args.replace)
    print("\n".join(report.lines()))
    return 0


def cmd_path(args: argparse.Namespace) -> int:
    from . import build

    p = build.default_path()
    if args.ensure:
        p = build.ensure_default(progress=_say)
    print(p)
    if not p.is_file():
        _say(f"{PROG}: not built yet: run `{PROG} build`")
        return 1
    return 0


def cmd_contact(args: argparse.Namespace) -> int:
    from . import build
    from .contact import contact_sheet

    glb = Path(args.glb) if args.glb else build.ensure_default(progress=_say)
    print(contact_sheet(glb, args.output))
    return 0


def cmd_validate(args: argparse.Namespace) -> int:
    from .validate import summary, validate

    bad = 0
    for f in args.files:
        r = validate(f)
        print(summary(r))
        bad += r["issues"]["numErrors"] + r["issues"]["numWarnings"]
    return 1 if bad else 0


def parser() -> argparse.ArgumentParser:
    p = _Parser(prog=PROG, description="The default virtual human (CC0 MakeHuman data) and breathing "
                "morph targets for any rigged humanoid glTF/VRM.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser, metavar="COMMAND")
    b = sub.add_parser("build", help="build the default character as a .glb",
                       description="Build the default character from the anny==0.6.2 wheel (downloaded "
                       "once into the cache). Without -o it goes to the cache, where the viewer and "
                       "renderer find it; an up-to-date file is not rebuilt unless --force.")
    b.add_argument("-o", "--output", metavar="PATH", help="where to write the .glb (default: the cache)")
    b.add_argument("--force", action="store_true", help="rebuild even if the file is up to date")
    b.add_argument("--contact", metavar="PNG", help="also render the contact sheet to PNG")
    b.add_argument("-q", "--quiet", action="store_true", help="no progress messages")
    b.set_defaults(run=cmd_build)
    a = sub.add_parser("add-breathing", help="add breathChest/breathBelly to a rigged humanoid glTF/GLB/VRM",
                       description="Add the thoracic and abdominal breathing targets to every mesh skinned "
                       "to a humanoid skeleton (MakeHuman/Unreal, Mixamo, VRM humanoid, Ready Player Me).")
    a.add_argument("input", metavar="IN", help=".glb, .vrm or .gltf")
    a.add_argument("-o", "--output", required=True, metavar="OUT", help=".glb, .vrm or .gltf to write")
    a.add_argument("--replace", action="store_true", help="recompute targets the file already has")
    a.set_defaults(run=cmd_add)
    q = sub.add_parser("path", help="print the path of the cached default character")
    q.add_argument("--ensure", action="store_true", help="build it first if missing or stale")
    q.set_defaults(run=cmd_path)
    c = sub.add_parser("contact", help="render a contact sheet (expressions, breathing) to PNG")
    c.add_argument("glb", nargs="?", metavar="GLB", help="character (default: the cached default character)")
    c.add_argument("-o", "--output", required=True, metavar="PNG")
    c.set_defaults(run=cmd_contact)
    v = sub.add_parser("validate", help="run the Khronos glTF-Validator (exit 1 on errors or warnings)")
    v.add_argument("files", nargs="+", metavar="FILE")
    v.set_defaults(run=cmd_validate)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``respira avatar``; returns the exit code."""
    try:
        args = parser().parse_args(argv)
    except SystemExit as done:
        return done.code if isinstance(done.code, int) else EXIT_USAGE
    try:
        return args.run(args)
    except RespiraError as error:
        print(f"{PROG}: {error}", file=sys.stderr)
    except OSError as error:
        where = f"{error.filename}: " if error.filename is not None else ""
        print(f"{PROG}: {where}{error.strerror or error}", file=sys.stderr)
    return EXIT_USAGE
