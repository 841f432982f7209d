"""Fixtures of the avatar suite.

The default character is built once per session — into the normal cache (``$RESPIRA_CACHE``,
else ``~/.cache/respira``), where ``respira avatar build`` puts it, and only when the cached
file is missing or was built by other code (its recipe stamp differs). The MakeHuman wheel is
downloaded once into the same cache. The validator is the pinned npm package in
``tools/gltf-validator`` (``npm ci`` there first).
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))

from respira.avatar import build, fetch  # noqa: E402
from respira.avatar.character import Character  # noqa: E402
from respira.avatar.validate import validate  # noqa: E402


@pytest.fixture(scope="session")
def wheel() -> Path:
    return fetch.ensure_wheel()


@pytest.fixture(scope="session")
def avatar_glb(wheel) -> Path:
    return build.ensure_default()


@pytest.fixture(scope="session")
def avatar(avatar_glb) -> Character:
    return Character.load(avatar_glb)


@pytest.fixture(scope="session")
def reports():
    """validate() with a cache, so each file is validated once per session."""
    cache: dict[Path, dict] = {}

    def get(path: Path) -> dict:
        p = Path(path).resolve()
        if p not in cache:
            cache[p] = validate(p)
        return cache[p]

    return get


@pytest.fixture(scope="session")
def humanoid_files(avatar_glb, tmp_path_factory):
    """Test humanoids in other conventions and their add-breathing outputs."""
    import humanoids

    from respira.avatar.addbreathing import add_breathing

    d = tmp_path_factory.mktemp("humanoids")
    out = {}
    for name, make, ext in (("mixamo", humanoids.mixamo_glb, ".glb"), ("vrm", humanoids.vrm1, ".vrm")):
        src = make(avatar_glb, d / f"{name}{ext}")
        dst = d / f"{name}-breathing{ext}"
        report = add_breathing(src, dst)
        out[name] = (src, dst, report)
    return out
