"""The encoder: H.264/yuv420p MP4s that browsers play, written atomically, clear on a full disk."""

from __future__ import annotations

import os
import subprocess

import numpy as np
import pytest

from respira.render.encode import Encoder, ffmpeg_exe, partial_path
from respira.render.errors import DiskSpaceError, EncodeError
from respira.render.verify import read_video, top_level_boxes


def frames(n: int, w: int = 64, h: int = 48, seed: int = 0) -> list[bytes]:
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        f = np.zeros((h, w, 4), np.uint8)
        f[..., 0] = (i * 8) % 256
        f[h // 4 : h // 2, 4 + i % 20 : 20 + i % 20, 1] = 200
        f[..., 2] = rng.integers(0, 40, (h, w))
        f[..., 3] = 255
        out.append(f.tobytes())
    return out


def test_a_video_plays_in_browsers(tmp_path):
    path = tmp_path / "v.mp4"
    with Encoder(path, 64, 48, 30) as enc:
        for f in frames(45):
            enc.write(f)
    assert path.is_file() and not partial_path(path).exists()
    info, grey = read_video(path)
    assert (info.codec, info.pix_fmt.split("(")[0], info.fps, info.size, info.frames) == (
        "h264",
        "yuv420p",
        30.0,
        (64, 48),
        45,
    )
    assert "bt709" in info.pix_fmt
    boxes = top_level_boxes(path)
    assert boxes.index("moov") < boxes.index("mdat")  # +faststart: plays while it loads
    assert grey.shape == (45, 48, 64)


def test_yuv420p_frames_are_encoded_as_they_are(tmp_path):
    """The render mode's frames (yuv420p bytes: Y, then U, then V) go to libx264 unconverted:
    decoded, the planes come back as written (CRF 12: within a few levels)."""
    w, h = 64, 48
    y = np.tile(np.linspace(16, 235, w), (h, 1)).astype(np.uint8)
    y[: h // 2] = 60  # dark top half
    u = np.full((h // 2, w // 2), 90, np.uint8)
    v = np.full((h // 2, w // 2), 200, np.uint8)
    path = tmp_path / "yuv.mp4"
    with Encoder(path, w, h, 30, pix_fmt="yuv420p") as enc:
        assert enc.frame_bytes == w * h * 3 // 2
        for _ in range(10):
            enc.write(np.concatenate([y.ravel(), u.ravel(), v.ravel()]).tobytes())
        with pytest.raises(EncodeError, match=f"expected {w * h * 3 // 2}"):
            enc.write(bytes(w * h * 4))
    proc = subprocess.run(
        [ffmpeg_exe(), "-v", "error", "-i", str(path), "-f", "rawvideo", "-pix_fmt", "yuv420p", "-"],
        capture_output=True,
        check=True,
    )
    frame = np.frombuffer(proc.stdout, np.uint8)[: w * h * 3 // 2].astype(int)
    assert np.abs(frame[: w * h].reshape(h, w) - y).max() <= 3
    assert np.abs(frame[w * h : w * h * 5 // 4] - 90).max() <= 3
    assert np.abs(frame[w * h * 5 // 4 :] - 200).max() <= 3
    assert "bt709" in read_video(path)[0].pix_fmt
    with pytest.raises(EncodeError, match="pix_fmt: 'nv12' is not one of yuv420p, rgba"):
        Encoder(tmp_path / "x.mp4", w, h, 30, pix_fmt="nv12")
    with pytest.raises(EncodeError, match="yuv420p frames need even sides, not 63x48"):
        Encoder(tmp_path / "x.mp4", 63, 48, 30, pix_fmt="yuv420p")


def test_flipped_frames_come_out_upright(tmp_path):
    top = np.zeros((48, 64, 4), np.uint8)
    top[:24] = 255  # white at the top
    bottom_up = top[::-1].copy()  # as gl.readPixels returns it
    path = tmp_path / "f.mp4"
    with Encoder(path, 64, 48, 30, flip=True) as enc:
        enc.write(bottom_up.tobytes())
    _, grey = read_video(path)
    assert grey[0, :20].mean() > 200 and grey[0, 28:].mean() < 50


def test_same_frames_same_bytes(tmp_path):
    paths = [tmp_path / "a.mp4", tmp_path / "b.mp4"]
    for p in paths:
        with Encoder(p, 64, 48, 30) as enc:
            for f in frames(30):
                enc.write(f)
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_a_failure_leaves_nothing_under_the_final_name(tmp_path):
    path = tmp_path / "v.mp4"
    path.write_bytes(b"an earlier, complete video")
    with pytest.raises(RuntimeError):
        with Encoder(path, 64, 48, 30) as enc:
            for f in frames(10):
                enc.write(f)
            raise RuntimeError("the page crashed")
    assert path.read_bytes() == b"an earlier, complete video"
    assert not partial_path(path).exists()
    with pytest.raises(EncodeError, match="frame 0: 5 bytes, expected 12288"):
        with Encoder(tmp_path / "w.mp4", 64, 48, 30) as enc:
            enc.write(b"12345")
    assert not (tmp_path / "w.mp4").exists() and not partial_path(tmp_path / "w.mp4").exists()
    with pytest.raises(EncodeError, match="no frames were rendered"):
        with Encoder(tmp_path / "e.mp4", 64, 48, 30):
            pass
    assert os.listdir(tmp_path) == ["v.mp4"]


def test_a_full_disk(tiny_disk):
    path = tiny_disk / "v.mp4"
    noise = np.random.default_rng(1)
    with pytest.raises(DiskSpaceError) as info:
        with Encoder(path, 320, 240, 30) as enc:
            for _ in range(600):  # incompressible: far more than 2 MB of H.264
                enc.write(noise.integers(0, 256, (240, 320, 4), dtype=np.uint8).tobytes())
    assert "disk is full" in str(info.value)
    assert os.listdir(tiny_disk) == []
