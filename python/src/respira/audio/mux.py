"""Put a stimulus's breath sounds into its MP4: ``respira render … --audio``.

The video is left as it is (``-c:v copy``); the breath sounds of the same state, condition and
length (:func:`respira.audio.breathing`, t = 0 at the first frame) are encoded as AAC (128 kbit/s,
44.1 kHz mono). The result replaces the video only once ffmpeg has finished.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

from ..errors import RespiraError
from ..library import DEFAULT_PRESETS
from .synth import breath_sound, breathing, write_wav


class MuxError(RespiraError):
    """ffmpeg failed; the message carries the end of its output."""


def add_audio(
    video: Path, state: str, condition: str, seconds: float, seed: int = 0, presets: str = DEFAULT_PRESETS
) -> None:
    """Mux the breath sounds of ``state`` (of the preset set ``presets``; ``condition``,
    ``seconds`` long) into ``video``."""
    import imageio_ffmpeg

    from ..timeline import resolve

    video = Path(video)
    volume, _ = breathing(resolve(state, presets)[2] or state, seconds, condition=condition)
    sound = breath_sound(volume, seed)
    with tempfile.TemporaryDirectory(prefix="respira-audio-") as tmp:
        wav = Path(tmp) / "breath.wav"
        write_wav(sound, wav)
        out = video.with_name(f".{video.stem}.audio.partial.mp4")
        cmd = [
            imageio_ffmpeg.get_ffmpeg_exe(),
            "-nostdin", "-v", "error", "-y",
            "-i", str(video), "-i", str(wav),
            "-map", "0:v:0", "-map", "1:a:0",
            "-c:v", "copy", "-c:a", "aac", "-b:a", "128k",
            "-map_metadata", "-1", "-fflags", "+bitexact", "-flags:a", "+bitexact",
            "-movflags", "+faststart",
            str(out),
        ]  # fmt: skip
        try:
            done = subprocess.run(cmd, capture_output=True, text=True, check=False)
            if done.returncode != 0:
                tail = (done.stderr or "").strip().splitlines()[-3:]
                raise MuxError(f"ffmpeg could not add the audio to {video}: " + " / ".join(tail))
            os.replace(out, video)
        finally:
            out.unlink(missing_ok=True)
