"""Finding and launching Chromium (headless, software WebGL) through Playwright.

The browser is the system's Chromium (Debian's ``chromium`` package), never a browser
downloaded by ``playwright install``. It is found, in this order: the ``--chromium`` option,
``$RESPIRA_CHROMIUM``, then ``/usr/bin/chromium``, ``/usr/bin/chromium-browser``,
``/snap/bin/chromium``.

WebGL runs on a CPU rasteriser, so rendering needs no GPU and gives the same pixels on every
run (of the same browser, rasteriser and inputs). Two are known (:data:`GL`): **llvmpipe**
(Mesa's, through ANGLE's OpenGL-ES-on-EGL backend; Debian's ``libegl-mesa0`` and
``libgl1-mesa-dri``), the default — about twice as fast as the other on the viewer's scene
(bench/bench_render.py) — and **swiftshader** (Chromium's own, always there). ``$RESPIRA_GL`` or the ``gl``
argument chooses; the browser is asked which one it got, and a mismatch (Mesa's EGL missing,
say) is an error that says what to install, rather than a silent switch to other pixels.

    with Browser.launch() as browser:
        page = browser.new_page(640, 480)
"""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
from pathlib import Path

from .errors import BrowserNotFound, PageError, RenderError

ENV = "RESPIRA_CHROMIUM"
ENV_GL = "RESPIRA_GL"
#: The CPU rasterisers: Chromium's flags for each, and what its WebGL renderer string contains.
GL = {
    "llvmpipe": (("--use-gl=angle", "--use-angle=gl-egl"), "llvmpipe"),
    "swiftshader": (("--use-angle=swiftshader", "--enable-unsafe-swiftshader"), "SwiftShader"),
}
DEFAULT_GL = "llvmpipe"
CANDIDATES = ("/usr/bin/chromium", "/usr/bin/chromium-browser", "/snap/bin/chromium")
ARGS = (
    "--headless=new",
    "--no-sandbox",
    "--ignore-gpu-blocklist",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-extensions",
    "--disable-background-timer-throttling",
    "--disable-renderer-backgrounding",
    "--disable-backgrounding-occluded-windows",
    "--force-color-profile=srgb",
    "--hide-scrollbars",
    "--mute-audio",
)
LAUNCH_TIMEOUT_MS = 60_000


class _Driver:
    """Playwright's driver, started once per thread and shared by the browsers launched in it
    (Playwright's sync API allows one running instance per thread)."""

    _local = threading.local()

    @classmethod
    def acquire(cls):
        state = getattr(cls._local, "state", None)
        if state is None:
            from playwright.sync_api import sync_playwright

            state = cls._local.state = [sync_playwright().start(), 0]
        state[1] += 1
        return state[0]

    @classmethod
    def release(cls) -> None:
        state = getattr(cls._local, "state", None)
        if state is None:
            return
        state[1] -= 1
        if state[1] <= 0:
            cls._local.state = None
            try:
                state[0].stop()
            except Exception:  # noqa: BLE001 - a dead driver must not mask the real error
                pass


def _executable(path: str | os.PathLike) -> Path | None:
    p = Path(path).expanduser()
    if p.is_file() and os.access(p, os.X_OK):
        return p
    found = shutil.which(str(path)) if os.sep not in str(path) else None
    return Path(found) if found else None


def find_chromium(option: str | os.PathLike | None = None) -> Path:
    """The Chromium executable to use; :class:`BrowserNotFound` naming every place tried.

    An explicit ``option`` (or ``$RESPIRA_CHROMIUM``) that does not exist is an error, not a
    reason to fall back silently to another browser.
    """
    if option:
        found = _executable(option)
        if found is None:
            raise BrowserNotFound(f"chromium: {str(option)!r} is not an executable file")
        return found
    env = os.environ.get(ENV, "").strip()
    if env:
        found = _executable(env)
        if found is None:
            raise BrowserNotFound(f"${ENV}: {env!r} is not an executable file")
        return found
    for candidate in CANDIDATES:
        found = _executable(candidate)
        if found is not None:
            return found
    raise BrowserNotFound(
        "no Chromium found (tried --chromium, $" + ENV + ", " + ", ".join(CANDIDATES) + "): "
        "install Debian's chromium (apt-get install chromium) or pass --chromium PATH"
    )


def check_gl(name: str | None) -> str:
    """The rasteriser to use: ``name``, else ``$RESPIRA_GL``, else :data:`DEFAULT_GL`."""
    where = "gl"
    if not name:
        name, where = os.environ.get(ENV_GL, "").strip(), f"${ENV_GL}"
    if not name:
        return DEFAULT_GL
    if name not in GL:
        raise RenderError(f"{where}: {name!r} is not one of {', '.join(GL)}")
    return name


RENDERER_JS = """() => {
  const gl = document.createElement("canvas").getContext("webgl2");
  if (!gl) return null;
  const info = gl.getExtension("WEBGL_debug_renderer_info");
  return gl.getParameter(info ? info.UNMASKED_RENDERER_WEBGL : gl.RENDERER);
}"""


class Browser:
    """A headless Chromium with a fresh profile, driven by Playwright's sync API.

    Use as a context manager (or call :meth:`close`): the profile folder is removed on close.
    """

    def __init__(self, executable: Path, pw, context, profile: str, gl: str = DEFAULT_GL):
        self.executable = executable
        self.gl = gl
        self.renderer = "?"
        self._pw = pw
        self._context = context
        self._profile = profile
        self._pages: list = []

    @classmethod
    def launch(cls, chromium: str | os.PathLike | None = None, gl: str | None = None) -> Browser:
        executable = find_chromium(chromium)
        gl = check_gl(gl)
        try:
            from playwright.sync_api import Error as PlaywrightError
        except ImportError as error:  # pragma: no cover - playwright is a dependency
            raise RenderError(f"rendering needs the playwright package ({error})") from None
        profile = tempfile.mkdtemp(prefix="respira-render-chromium-")
        pw = _Driver.acquire()
        try:
            # headless=True also makes Playwright pass its own --headless; ARGS repeat it as
            # --headless=new (the only headless mode of current Chromium builds)
            context = pw.chromium.launch_persistent_context(
                profile,
                executable_path=str(executable),
                headless=True,
                args=[*ARGS, *GL[gl][0]],
                viewport={"width": 640, "height": 480},
                device_scale_factor=1,
                timeout=LAUNCH_TIMEOUT_MS,
            )
        except PlaywrightError as error:
            _Driver.release()
            shutil.rmtree(profile, ignore_errors=True)
            first = str(error).strip().splitlines()[0] if str(error).strip() else repr(error)
            raise BrowserNotFound(f"chromium {executable} did not start: {first}") from None
        except BaseException:
            _Driver.release()
            shutil.rmtree(profile, ignore_errors=True)
            raise
        browser = cls(executable, pw, context, profile, gl)
        try:
            browser.renderer = browser._webgl_renderer()
        except BaseException:
            browser.close()
            raise
        return browser

    def _webgl_renderer(self) -> str:
        """Ask a blank page which WebGL renderer it has; RenderError unless the one wanted."""
        page = self._context.new_page()
        try:
            renderer = page.evaluate(RENDERER_JS)
        finally:
            page.close()
        if not renderer:
            raise RenderError(f"chromium {self.executable} has no WebGL 2 (with --gl {self.gl})")
        if GL[self.gl][1].lower() not in renderer.lower():
            fix = (
                " (install Mesa's EGL: apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri), or "
                "render with --gl swiftshader"
                if self.gl == "llvmpipe"
                else ""
            )
            raise RenderError(f"chromium's WebGL is {renderer!r}, not {self.gl}{fix}")
        return renderer

    @property
    def version(self) -> str:
        browser = self._context.browser
        return browser.version if browser is not None else "?"

    def new_page(self, width: int, height: int):
        """A page whose viewport (CSS pixels = device pixels) is ``width`` × ``height``."""
        page = self._context.new_page()
        page.set_viewport_size({"width": int(width), "height": int(height)})
        self._pages.append(page)
        return page

    def close(self) -> None:
        try:
            self._context.close()
        except Exception:  # noqa: BLE001 - closing a dead browser must not mask the real error
            pass
        _Driver.release()
        shutil.rmtree(self._profile, ignore_errors=True)

    def __enter__(self) -> Browser:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def page_errors(page) -> list[str]:
    """Collect uncaught page exceptions and console errors of ``page`` into a list."""
    errors: list[str] = []
    page.on("pageerror", lambda error: errors.append(f"page error: {error}"))
    page.on(
        "console",
        lambda msg: errors.append(f"console.{msg.type}: {msg.text}") if msg.type == "error" else None,
    )
    page.on("crash", lambda *_: errors.append("the page crashed"))
    return errors


def raise_page_error(what: str, error: BaseException, errors: list[str]) -> None:
    """A :class:`PageError` for ``what`` with the page's first message and the driver's."""
    text = str(error).strip().splitlines()
    detail = text[0] if text else repr(error)
    extra = f" ({errors[0]})" if errors else ""
    raise PageError(f"{what}: {detail}{extra}") from None
