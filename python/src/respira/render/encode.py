"""H.264 MP4 encoding of raw frames with the ffmpeg that ``imageio-ffmpeg`` ships.

    with Encoder("out/panic_expressive.mp4", 640, 480, 30, pix_fmt="yuv420p") as enc:
        enc.write(frame_bytes)               # one frame: width·height·3/2 bytes (yuv420p)

Frames are ``yuv420p`` (BT.709, limited range: what the viewer's render mode gives) and go to
libx264 as they are, or ``rgba`` (top-down rows, or bottom-up with ``flip``), converted by ffmpeg.
    # on a clean exit the file appears under its final name; on any error it does not

The video is written to ``<name>.partial`` beside the final file and renamed (atomically, on
the same file system) only once ffmpeg has finished without error, so a failed or interrupted
render never leaves a half-written file under the final name. Output: H.264 (libx264, CRF 12,
preset veryfast, a keyframe every 2 s, tuned so that sub-pixel motion survives: see
:data:`X264`), yuv420p with BT.709 colour (tagged), ``+faststart``
so browsers start playing before the whole file is loaded. libx264 is deterministic: the same
frames give the same bytes.
"""

from __future__ import annotations

import errno
import os
import shutil
import subprocess
import threading
from collections import deque
from pathlib import Path

from .errors import DiskSpaceError, EncodeError, RenderError

CRF = 12
PRESET = "veryfast"
#: bytes a second of video may take at most, per pixel of the frame (CRF 18 stays far below;
#: used for the free-space check before starting, with a fixed margin on top)
BYTES_PER_PIXEL_SECOND = 0.5
MARGIN_BYTES = 64 * 1024 * 1024
#: The breathing moves the chest's edges by a pixel or two: encoded the default way, x264 lets
#: such sub-pixel motion stick and then jump (skipped blocks and zeroed small residuals until
#: the next keyframe; B-frames and adaptive quantisation that soften edges on some frames only):
#: measured on the breathing signal, 14 % of its range at CRF 18 with the defaults, 2 % here.
#: So: CRF 12, no B-frames, I-frames at the P-frames' quantiser, no adaptive quantisation, no
#: early skips, no dead zones — every frame keeps the chest's motion. About 0.6 Mbit/s at 480×360.
X264 = ["-bf", "0", "-x264-params", "ipratio=1.0:aq-mode=0:no-fast-pskip=1:deadzone-inter=0:deadzone-intra=0"]


def ffmpeg_exe() -> str:
    try:
        import imageio_ffmpeg
    except ImportError as error:  # pragma: no cover - a dependency
        raise RenderError(f"encoding needs the imageio-ffmpeg package ({error})") from None
    try:
        return imageio_ffmpeg.get_ffmpeg_exe()
    except RuntimeError as error:
        raise RenderError(f"no ffmpeg: {error}") from None


def partial_path(path: Path) -> Path:
    return path.with_name(path.name + ".partial")


def estimate_bytes(width: int, height: int, seconds: float) -> int:
    """An upper bound of a video's size, for the free-space check."""
    return int(width * height * seconds * BYTES_PER_PIXEL_SECOND)


def check_space(folder: Path, needed: int) -> None:
    """:class:`DiskSpaceError` unless ``folder``'s file system has ``needed`` + margin bytes free."""
    folder = Path(folder)
    probe = folder
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    try:
        free = shutil.disk_usage(probe).free
    except OSError as error:
        raise RenderError(f"{folder}: cannot check free space ({error.strerror})") from None
    want = needed + MARGIN_BYTES
    if free < want:
        raise DiskSpaceError(
            f"{folder}: not enough free disk space ({_mb(free)} free, about {_mb(want)} needed)"
        )


def _mb(n: int) -> str:
    return f"{n / 1e6:.0f} MB" if n >= 1e6 else f"{n / 1e3:.0f} kB"


def prepare_output(path: str | os.PathLike) -> Path:
    """Check that ``path`` can be written: a ``.mp4`` name, its folder creatable, not a folder."""
    path = Path(path)
    if path.suffix.lower() != ".mp4":
        raise RenderError(f"output: {str(path)!r} must end in .mp4")
    if path.is_dir():
        raise RenderError(f"output: {str(path)!r} is a folder")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise RenderError(
            f"output: cannot create the folder {str(path.parent)!r} ({error.strerror})"
        ) from None
    if not os.access(path.parent, os.W_OK):
        raise RenderError(f"output: the folder {str(path.parent)!r} is not writable")
    return path


PIX_FMTS = ("yuv420p", "rgba")
TAGS = "setparams=range=tv:color_primaries=bt709:color_trc=bt709:colorspace=bt709"


class Encoder:
    """An ffmpeg process reading raw frames on stdin and writing an MP4.

    pix_fmt: ``yuv420p`` (BT.709 limited range, encoded as it is) or ``rgba`` (converted).
    flip: rgba frames are bottom-up (as ``gl.readPixels`` returns them) and are flipped.
    threads: libx264 threads (0: ffmpeg's choice).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        width: int,
        height: int,
        fps: float,
        *,
        pix_fmt: str = "rgba",
        flip: bool = False,
        threads: int = 0,
        crf: int = CRF,
        preset: str = PRESET,
    ):
        if pix_fmt not in PIX_FMTS:
            raise EncodeError(f"pix_fmt: {pix_fmt!r} is not one of {', '.join(PIX_FMTS)}")
        if pix_fmt == "yuv420p" and (int(width) % 2 or int(height) % 2):
            raise EncodeError(f"yuv420p frames need even sides, not {width}x{height}")
        self.path = prepare_output(path)
        self.partial = partial_path(self.path)
        self.width, self.height, self.fps = int(width), int(height), float(fps)
        pixels = self.width * self.height
        self.frame_bytes = 4 * pixels if pix_fmt == "rgba" else pixels * 3 // 2
        self.frames = 0
        if pix_fmt == "rgba":
            filters = (["vflip"] if flip else []) + [
                "scale=out_color_matrix=bt709:out_range=tv:flags=bicubic+accurate_rnd+full_chroma_int",
                "format=yuv420p",
                TAGS,
            ]
        else:
            filters = [TAGS]
        gop = max(1, round(2 * self.fps))  # a keyframe every 2 s
        self.args = [
            ffmpeg_exe(),
            "-hide_banner",
            "-loglevel",
            "error",
            "-y",
            "-f",
            "rawvideo",
            "-pix_fmt",
            pix_fmt,
            "-s",
            f"{self.width}x{self.height}",
            "-framerate",
            _rate(self.fps),
            "-i",
            "pipe:0",
            "-vf",
            ",".join(filters),
            "-c:v",
            "libx264",
            "-preset",
            preset,
            "-crf",
            str(crf),
            "-g",
            str(gop),
            *X264,
            "-pix_fmt",
            "yuv420p",
            "-threads",
            str(int(threads)),
            "-colorspace",
            "bt709",
            "-color_primaries",
            "bt709",
            "-color_trc",
            "bt709",
            "-color_range",
            "tv",
            "-movflags",
            "+faststart",
            "-map_metadata",
            "-1",
            "-fflags",
            "+bitexact",
            "-flags:v",
            "+bitexact",
            "-f",
            "mp4",
            str(self.partial),
        ]
        self._log: deque[bytes] = deque(maxlen=40)
        self._proc: subprocess.Popen | None = None
        self._reader: threading.Thread | None = None
        self._closed = False

    def start(self) -> Encoder:
        try:
            self._proc = subprocess.Popen(
                self.args, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, bufsize=0
            )
        except OSError as error:
            raise EncodeError(f"ffmpeg did not start: {error}") from None
        self._reader = threading.Thread(target=self._read_log, daemon=True)
        self._reader.start()
        return self

    def _read_log(self) -> None:
        assert self._proc is not None and self._proc.stderr is not None
        for line in self._proc.stderr:
            self._log.append(line)

    def _failure(self, what: str) -> RenderError:
        log = b"".join(self._log).decode(errors="replace").strip()
        if "No space left" in log or "ENOSPC" in log:
            return DiskSpaceError(f"{self.path}: the disk is full (ffmpeg: {_last(log)})")
        return EncodeError(f"{self.path}: {what}" + (f" (ffmpeg: {_last(log)})" if log else ""))

    def write(self, frame: bytes | memoryview) -> None:
        """Send one frame (:attr:`frame_bytes` bytes)."""
        if len(frame) != self.frame_bytes:
            raise EncodeError(f"frame {self.frames}: {len(frame)} bytes, expected {self.frame_bytes}")
        assert self._proc is not None and self._proc.stdin is not None, "start() first"
        try:
            self._proc.stdin.write(frame)
        except OSError as error:
            self._proc.wait()
            self._reader.join(timeout=5)
            if error.errno == errno.ENOSPC:
                raise DiskSpaceError(f"{self.path}: the disk is full") from None
            raise self._failure(f"ffmpeg stopped at frame {self.frames}") from None
        self.frames += 1

    def finish(self) -> Path:
        """Close the input, wait for ffmpeg, and move the video to its final name."""
        assert self._proc is not None and self._proc.stdin is not None, "start() first"
        self._closed = True
        try:
            self._proc.stdin.close()
        except OSError:
            pass
        code = self._proc.wait()
        self._reader.join(timeout=5)
        if code != 0:
            self._discard()
            raise self._failure(f"ffmpeg failed (exit code {code})")
        if self.frames == 0:
            self._discard()
            raise EncodeError(f"{self.path}: no frames were rendered")
        try:
            os.replace(self.partial, self.path)
        except OSError as error:
            self._discard()
            raise RenderError(
                f"{self.path}: cannot move the finished video in place ({error.strerror})"
            ) from None
        return self.path

    def abort(self) -> None:
        """Stop ffmpeg and remove the partial file (the final name is never touched)."""
        self._closed = True
        if self._proc is not None and self._proc.poll() is None:
            try:
                self._proc.stdin.close()
            except OSError:
                pass
            self._proc.kill()
            self._proc.wait()
        if self._reader is not None:
            self._reader.join(timeout=5)
        self._discard()

    def _discard(self) -> None:
        try:
            self.partial.unlink()
        except FileNotFoundError:
            pass

    def __enter__(self) -> Encoder:
        return self.start()

    def __exit__(self, exc_type, exc, tb) -> None:
        if exc_type is None:
            self.finish()
        else:
            self.abort()


def _rate(fps: float) -> str:
    from fractions import Fraction

    f = Fraction(fps).limit_denominator(1001)
    return f"{f.numerator}/{f.denominator}"


def _last(log: str) -> str:
    lines = [x.strip() for x in log.splitlines() if x.strip()]
    return lines[-1] if lines else ""


def run_ffmpeg(args: list[str], what: str) -> None:
    """Run ffmpeg with ``args`` (after the executable); :class:`EncodeError` with its log."""
    proc = subprocess.run(
        [ffmpeg_exe(), "-hide_banner", "-loglevel", "error", "-y", *args],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    if proc.returncode != 0:
        log = proc.stderr.decode(errors="replace")
        if "No space left" in log:
            raise DiskSpaceError(f"{what}: the disk is full")
        raise EncodeError(f"{what}: ffmpeg failed (exit code {proc.returncode}): {_last(log)}")
