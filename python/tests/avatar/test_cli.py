"""``respira avatar`` / ``python -m respira.avatar``."""

from __future__ import annotations

import subprocess
import sys

from respira.avatar import build
from respira.cli import main as respira_main


def main(argv: list[str]) -> int:
    """``respira avatar …``."""
    return respira_main(["avatar", *argv])


def test_module_entry_point_help():
    out = subprocess.run([sys.executable, "-m", "respira.avatar", "--help"], capture_output=True, text=True)
    assert out.returncode == 0
    for cmd in ("build", "add-breathing", "path", "contact", "validate"):
        assert cmd in out.stdout


def test_build_is_cached(avatar_glb, capsys):
    assert main(["build"]) == 0
    assert "is up to date" in capsys.readouterr().out
    assert main(["path"]) == 0
    assert capsys.readouterr().out.strip() == str(build.default_path())


def test_validate_command(avatar_glb, capsys):
    assert main(["validate", str(avatar_glb)]) == 0
    assert "0 errors, 0 warnings" in capsys.readouterr().out


def test_usage_errors(capsys):
    assert main(["add-breathing", "x.glb"]) == 2  # -o missing
    assert "required" in capsys.readouterr().err
    assert main(["frobnicate"]) == 2
