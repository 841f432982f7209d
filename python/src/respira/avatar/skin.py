"""Textures of the default character, painted procedurally (the data has no colour textures,
only greyscale region masks): the skin (tinted, lips, nipples, nails, inner mouth from the
MakeHuman masks; brows, a short haircut, a beard shadow and shorts from 3-D regions) and the
eyes (sclera, iris, pupil).

Regions defined in 3-D are painted through a *position map*: every texel of the UV atlas gets
the model-space point it shows (triangle IDs rasterised with Pillow, then barycentric
interpolation), so paint follows the body, not the UV layout.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from PIL import Image, ImageDraw, ImageFilter

from .breathing import smoothstep


@dataclass(frozen=True)
class HeadLandmarks:
    eye_l: np.ndarray  # eyeball centres
    eye_r: np.ndarray
    eye_radius: float
    center: np.ndarray  # middle of the skull
    waist_y: float  # top of the shorts
    leg_y: float  # bottom of the shorts' legs


SKIN = np.array([201, 148, 118], float)
LIP = np.array([160, 86, 80], float)
AREOLA = np.array([146, 92, 76], float)
NAIL = np.array([222, 178, 165], float)
MOUTH = np.array([72, 28, 32], float)
HAIR = np.array([44, 33, 27], float)
BROW = np.array([40, 30, 24], float)
STUBBLE = np.array([96, 80, 72], float)
SHORTS = np.array([38, 46, 66], float)
BLUSH = np.array([196, 120, 104], float)


@dataclass(frozen=True)
class TexelMap:
    """The covered texels of a UV atlas and, for each, its triangle's vertices and barycentric
    weights, so any per-vertex attribute can be painted into texture space."""

    rows: np.ndarray
    cols: np.ndarray
    corners: np.ndarray  # (k, 3) vertex indices
    bary: np.ndarray  # (k, 3) float32

    def interpolate(self, values: np.ndarray) -> np.ndarray:
        v = np.asarray(values, np.float32)
        out = self.bary[:, 0, None] * v[self.corners[:, 0]].reshape(len(self.rows), -1)
        out += self.bary[:, 1, None] * v[self.corners[:, 1]].reshape(len(self.rows), -1)
        out += self.bary[:, 2, None] * v[self.corners[:, 2]].reshape(len(self.rows), -1)
        return out if v.ndim > 1 else out[:, 0]


def texel_map(uv: np.ndarray, triangles: np.ndarray, size: int) -> TexelMap:
    """Rasterise triangle IDs with Pillow and compute each covered texel's barycentric weights.
    ``uv`` uses the glTF convention (origin top-left)."""
    ids = Image.new("I", (size, size), 0)
    draw = ImageDraw.Draw(ids)
    px = (np.asarray(uv, np.float64) * size).tolist()
    for k, (a, b, c) in enumerate(triangles.tolist()):
        draw.polygon([tuple(px[a]), tuple(px[b]), tuple(px[c])], fill=k + 1, outline=k + 1)
    tid = np.asarray(ids, dtype=np.int32) - 1
    yy, xx = np.nonzero(tid >= 0)
    t = triangles[tid[yy, xx]]
    pxa = np.asarray(px, np.float32)
    a, b, c = pxa[t[:, 0]], pxa[t[:, 1]], pxa[t[:, 2]]
    p = np.stack([xx + 0.5, yy + 0.5], axis=1).astype(np.float32)
    v0, v1, v2 = b - a, c - a, p - a
    den = v0[:, 0] * v1[:, 1] - v1[:, 0] * v0[:, 1]
    den = np.where(np.abs(den) < 1e-9, np.float32(1e-9), den)
    wb = np.clip((v2[:, 0] * v1[:, 1] - v1[:, 0] * v2[:, 1]) / den, 0, 1)
    wc = np.clip((v0[:, 0] * v2[:, 1] - v2[:, 0] * v0[:, 1]) / den, 0, 1)
    wa = np.clip(1 - wb - wc, 0, 1)
    bary = np.stack([wa, wb, wc], axis=1)
    bary /= bary.sum(axis=1, keepdims=True)
    return TexelMap(yy, xx, t, bary.astype(np.float32))


def _fill_empty(img: Image.Image, covered: np.ndarray) -> Image.Image:
    """Grow the painted islands into the empty texels around them (no dark seams in mipmaps):
    empty texels take the coverage-weighted blur of their surroundings."""
    rgb = np.asarray(img, np.float32)
    cov = covered.astype(np.float32)
    out = rgb.copy()
    have = covered.copy()
    for radius in (2, 6, 24):
        premultiplied = np.clip(rgb * cov[..., None], 0, 255).astype(np.uint8)
        pre = Image.fromarray(premultiplied).filter(ImageFilter.BoxBlur(radius))
        w = Image.fromarray((cov * 255).astype(np.uint8)).filter(ImageFilter.BoxBlur(radius))
        wa = np.asarray(w, np.float32) / 255
        col = np.asarray(pre, np.float32) / np.maximum(wa, 1e-3)[..., None]
        new = (~have) & (wa > 0.02)
        out[new] = col[new]
        have |= new
    out[~have] = SKIN
    return Image.fromarray(np.clip(out, 0, 255).astype(np.uint8), "RGB")


def _noise(size: int, seed: int, blur: float) -> np.ndarray:
    rng = np.random.default_rng(seed)
    img = Image.fromarray((rng.random((size, size)) * 255).astype(np.uint8))
    if blur > 0:
        img = img.filter(ImageFilter.GaussianBlur(blur))
    a = np.asarray(img, np.float32) / 255
    return (a - a.mean()) / max(float(a.std()), 1e-6)


def _mask(src, name: str, size: int) -> np.ndarray:
    return np.asarray(src.mask(name).resize((size, size), Image.Resampling.BILINEAR), np.float32) / 255


def skin_texture(
    src,
    uv: np.ndarray,
    positions: np.ndarray,
    triangles: np.ndarray,
    marks: HeadLandmarks,
    arm_weight: np.ndarray,
    size: int = 2048,
) -> Image.Image:
    """The body's base-colour texture (sRGB). ``arm_weight`` per vertex keeps the shorts off
    the hands hanging beside them."""
    tm = texel_map(uv, triangles, size)
    yy, xx = tm.rows, tm.cols
    pos = tm.interpolate(positions)
    arm = tm.interpolate(arm_weight)
    x, y, z = pos[:, 0], pos[:, 1], pos[:, 2]
    fine = _noise(size, 1, 0.8)[yy, xx]
    coarse = _noise(size, 2, 6.0)[yy, xx]
    rgb = np.tile(SKIN.astype(np.float32), (len(pos), 1))
    rgb *= (1 + 0.012 * coarse + 0.004 * fine)[:, None]

    # the head: warm cheeks and nose, beard shadow, hair, brows
    eye_mid = (marks.eye_l + marks.eye_r) / 2
    er = marks.eye_radius
    rel = pos - marks.center
    rn = np.linalg.norm(rel, axis=1) + 1e-9
    head = np.flatnonzero((rn < 0.16) & (y > marks.eye_l[1] - 0.16))
    hp, hx, hy, hz = pos[head], x[head], y[head], z[head]
    hrgb = rgb[head]
    hfine = fine[head]
    for cx in (1.0, -1.0):
        c = eye_mid + np.array([cx * 2.3 * er * 1.4, -2.2 * er, 0.6 * er])
        d = np.linalg.norm(hp - c, axis=1)
        hrgb += (BLUSH - SKIN) * (0.35 * (1 - smoothstep(0.0, 2.4 * er, d)))[:, None]
    nose = eye_mid + np.array([0.0, -2.4 * er, 2.4 * er])
    d = np.linalg.norm(hp - nose, axis=1)
    hrgb += (BLUSH - SKIN) * (0.25 * (1 - smoothstep(0.0, 1.5 * er, d)))[:, None]

    elev = np.degrees(np.arcsin(np.clip(rel[head, 1] / rn[head], -1, 1)))
    azim = np.arctan2(rel[head, 0], rel[head, 2])
    ears = _mask(src, "ears", size)[yy[head], xx[head]]
    lips_h = _mask(src, "lips", size)[yy[head], xx[head]]

    low = 1 - smoothstep(-14.0, -6.0, elev)
    frontal = 1 - smoothstep(60.0, 95.0, np.degrees(np.abs(azim)))
    chin_neck = 1 - smoothstep(-58.0, -48.0, elev)
    beard = low * frontal * (1 - chin_neck) * (1 - ears) * (1 - smoothstep(0.1, 0.5, lips_h))
    beard *= np.clip(0.9 + 0.2 * hfine, 0, 1.2)
    hrgb += (STUBBLE - hrgb) * (0.26 * beard)[:, None]

    e0 = 4.25 + 28.5 * np.cos(azim) - 0.75 * np.cos(2 * azim)
    edge = e0 + 0.5 * _noise(size, 3, 4.0)[yy[head], xx[head]]
    hair = smoothstep(-2.5, 2.5, elev - edge) * (1 - ears)
    grain = _noise(size, 5, 1.6)[yy[head], xx[head]]
    hair *= np.clip(0.9 + 0.08 * grain, 0, 1)
    hrgb += (HAIR * (1 + 0.08 * grain[:, None]) - hrgb) * hair[:, None]

    brows = np.zeros(len(head), np.float32)
    for eye, sgn in ((marks.eye_l, 1.0), (marks.eye_r, -1.0)):
        s = (sgn * (hx - eye[0]) + 1.0 * er) / (3.2 * er)  # 0 inner end … 1 outer end
        sc = np.clip(s, 0, 1)
        centre_y = eye[1] + 1.22 * er + 0.28 * er * np.sin(np.pi * sc**0.75) - 0.3 * er * sc
        half = er * (0.30 - 0.17 * sc)  # ~9 mm thick at the head, ~4 mm at the tail
        dist = np.abs(hy - centre_y) / half
        across = 1 - smoothstep(0.55, 1.15, dist)
        along = smoothstep(-0.06, 0.08, s) * (1 - smoothstep(0.82, 1.0, s))
        front = smoothstep(eye[2] - 0.3 * er, eye[2] + 0.4 * er, hz)
        brows = np.maximum(brows, across * along * front)
    hairs = _noise(size, 4, 0.9)[yy[head], xx[head]]
    brows *= np.clip(0.8 + 0.2 * hairs, 0, 1)
    hrgb += (BROW - hrgb) * (0.8 * brows)[:, None]
    rgb[head] = hrgb

    # MakeHuman region masks
    for name, col, k in (
        ("lips", LIP, 0.85),
        ("aureolae", AREOLA, 0.8),
        ("fingernails", NAIL, 0.8),
        ("toenails", NAIL, 0.8),
        ("inside-mouth", MOUTH, 0.9),
    ):
        m = _mask(src, name, size)[yy, xx]
        sel = np.flatnonzero(m > 0.004)
        rgb[sel] += (col - rgb[sel]) * (k * m[sel])[:, None]
    eyelids = _mask(src, "eyelids", size)[yy, xx]
    rgb *= (1 - 0.08 * eyelids)[:, None]

    # shorts: waist to mid-thigh, all round
    shorts = smoothstep(marks.leg_y - 0.004, marks.leg_y + 0.004, y) * (
        1 - smoothstep(marks.waist_y - 0.004, marks.waist_y + 0.004, y)
    )
    shorts *= 1 - smoothstep(0.2, 0.5, arm)
    sel = np.flatnonzero(shorts > 0)
    col = SHORTS * (1 + 0.02 * coarse[sel, None] + 0.03 * fine[sel, None])
    rgb[sel] += (col - rgb[sel]) * shorts[sel, None]

    img = np.zeros((size, size, 3), np.float32)
    img[yy, xx] = rgb
    covered = np.zeros((size, size), bool)
    covered[yy, xx] = True
    return _fill_empty(Image.fromarray(np.clip(img, 0, 255).astype(np.uint8), "RGB"), covered)


def eye_texture(size: int = 512, iris_radius: float = 0.083, pupil_radius: float = 0.03) -> Image.Image:
    """Azimuthal eye texture (see face.eyeball): pupil, iris and limbal ring in the middle."""
    yy, xx = np.mgrid[0:size, 0:size]
    u = (xx + 0.5) / size - 0.5
    v = (yy + 0.5) / size - 0.5
    r = np.hypot(u, v)
    ang = np.arctan2(v, u)
    rng = np.random.default_rng(7)
    fibres = np.zeros_like(r)
    for k in range(1, 40):
        fibres += rng.normal() / k**0.7 * np.cos(k * ang + rng.uniform(0, 2 * np.pi))
    fibres = fibres / np.abs(fibres).max()
    sclera = np.array([232, 226, 218], float)
    veins = smoothstep(0.2, 0.5, r)[..., None] * np.array([-5, -28, -28], float)
    rgb = sclera + veins
    t = np.clip((r - pupil_radius) / (iris_radius - pupil_radius), 0, 1)
    iris_inner = np.array([120, 86, 46], float)
    iris_outer = np.array([72, 50, 30], float)
    iris = iris_inner * (1 - t[..., None]) + iris_outer * t[..., None]
    iris *= (1 + 0.22 * fibres)[..., None]
    iris *= (1 - 0.55 * smoothstep(0.75, 1.0, t))[..., None]  # limbal ring
    in_iris = 1 - smoothstep(iris_radius - 0.004, iris_radius + 0.004, r)
    rgb = rgb * (1 - in_iris[..., None]) + iris * in_iris[..., None]
    pupil = 1 - smoothstep(pupil_radius - 0.003, pupil_radius + 0.003, r)
    rgb = rgb * (1 - pupil[..., None]) + np.array([8, 7, 7], float) * pupil[..., None]
    return Image.fromarray(np.clip(rgb, 0, 255).astype(np.uint8), "RGB")
