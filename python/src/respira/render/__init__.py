"""The offline renderer: the study's stimuli as H.264 MP4s, and their verification.

    from respira.render import Job, RenderSession, render_one, render_study, verify_folder

- :mod:`.browser` finds and launches Chromium (headless, SwiftShader WebGL) via Playwright;
- :mod:`.server` serves the viewer's page and the avatar, and receives captured frames;
- :mod:`.capture` drives the viewer's render mode (``window.respiraRender``) frame by frame;
- :mod:`.encode` pipes raw frames into ffmpeg (libx264, yuv420p), written atomically;
- :mod:`.render` checks the inputs and renders jobs in one or more pages at once;
- :mod:`.study` renders the 28 stimuli with side-by-side pairs, a contact sheet and plots;
- :mod:`.verify` measures each video from its pixels and checks it against its pattern;
- :mod:`.progress` prints a render's progress; the commands are in :mod:`respira.cli.render`.

See docs/rendering.md. The ``render`` extra (Playwright, imageio-ffmpeg, Pillow, scipy, matplotlib)
is imported on first use.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "BrowserNotFound": "errors",
    "DiskSpaceError": "errors",
    "EncodeError": "errors",
    "PageError": "errors",
    "RenderError": "errors",
    "ViewerNotFound": "errors",
    "DEFAULT_FPS": "render",
    "DEFAULT_SIZE": "render",
    "Job": "render",
    "Rendered": "render",
    "RenderSession": "render",
    "parse_size": "render",
    "render_one": "render",
    "render_study": "study",
    "verify_folder": "verify",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
