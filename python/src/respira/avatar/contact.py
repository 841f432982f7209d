"""Contact sheet of a character .glb: the expression presets, and the breathing targets at
volume 0 and 1 (side views, their silhouette difference, and the study's camera).

    python -m respira.avatar contact [GLB] -o sheet.png
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from .breathing import BELLY, CHEST
from .character import Character
from .render import Camera, SheetRenderer

BG = (236, 236, 240)


def _font(size: int):
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def _label(img: Image.Image, text: str, size: int = 18) -> Image.Image:
    d = ImageDraw.Draw(img)
    d.rectangle([0, img.height - size - 10, img.width, img.height], fill=(255, 255, 255))
    d.text((8, img.height - size - 7), text, fill=(20, 20, 30), font=_font(size))
    return img


def breath_weights(volume: float, balance: float = 0.5) -> dict[str, float]:
    """spec/MODEL.md §1: the two targets' weights for a volume and a thoracic balance."""
    return {CHEST: volume * min(1.0, 2 * balance), BELLY: volume * min(1.0, 2 * (1 - balance))}


def landmarks(c: Character) -> tuple[np.ndarray, np.ndarray, float]:
    """(chest point, head point, height) for framing, from the skeleton-free geometry."""
    body = c.primitives[0].positions
    top = float(body[:, 1].max())
    head = np.array([0.0, top - 0.12, float(np.median(body[body[:, 1] > top - 0.25, 2]))])
    chest_y = c.extras.get("respira", {}).get("landmarks", {}).get("nippleHeight", 0.73 * top)
    chest = np.array([0.0, chest_y, 0.05])
    return chest, head, top


def face_views(c: Character, names: list[str], size: int = 300, renderer: SheetRenderer | None = None):
    r = renderer or SheetRenderer(size, size, 3, BG)
    _chest, head, _top = landmarks(c)
    target = head + np.array([0.0, -0.01, 0.02])
    eye = target + np.array([-0.22, 0.03, 0.62])
    cam = Camera(eye=tuple(eye), target=tuple(target), fov_y=24)
    out = []
    for n in names:
        img = r.render(c.draw_meshes(c.expression(n)), cam)
        out.append(_label(img, n))
    return out


def _outline_diff(base: Image.Image, moved: Image.Image) -> Image.Image:
    """``base`` with the area ``moved`` adds in red and the area it leaves in blue."""
    a0 = np.asarray(base).astype(int)
    a1 = np.asarray(moved).astype(int)
    bg = np.array(BG)
    m0 = np.abs(a0 - bg).sum(axis=2) > 12
    m1 = np.abs(a1 - bg).sum(axis=2) > 12
    out = a0.copy()
    out[m1 & ~m0] = (215, 40, 40)
    out[m0 & ~m1] = (40, 80, 215)
    return Image.fromarray(out.astype(np.uint8))


def breathing_views(c: Character, size: int = 300, renderer: SheetRenderer | None = None):
    """Side views at volume 0 and 1, silhouette differences (both targets, each alone) and the
    study's camera (45° to the character's right, framing the chest) at volume 0 and 1."""
    r = renderer or SheetRenderer(size, int(size * 1.5), 3, BG)
    chest, _head, _top = landmarks(c)
    mid_y = chest[1] - 0.12
    side = Camera(eye=(3.0, mid_y, 0.04), target=(0.0, mid_y, 0.04), ortho_height=0.80)
    s0 = r.render(c.draw_meshes(breath_weights(0.0)), side)
    s1 = r.render(c.draw_meshes(breath_weights(1.0)), side)
    sc = r.render(c.draw_meshes({CHEST: 1.0}), side)
    sb = r.render(c.draw_meshes({BELLY: 1.0}), side)
    study = SheetRenderer(r.width, r.height, r.ssaa, BG)
    eye = chest + np.array([-0.9, 0.05, 0.9]) * 1.25
    cam = Camera(eye=tuple(eye), target=tuple(chest + np.array([0, 0.05, 0])), fov_y=30)
    t0 = study.render(c.draw_meshes(breath_weights(0.0)), cam)
    t1 = study.render(c.draw_meshes(breath_weights(1.0)), cam)
    return [
        _label(s0, "side, volume 0"),
        _label(s1, "side, volume 1"),
        _label(_outline_diff(s0, s1), "volume 1 vs 0 (red: out)"),
        _label(_outline_diff(s0, sc), "breathChest alone"),
        _label(_outline_diff(s0, sb), "breathBelly alone"),
        _label(t0, "study view, volume 0"),
        _label(t1, "study view, volume 1"),
    ]


def grid(images: list[Image.Image], columns: int, pad: int = 6) -> Image.Image:
    w = max(i.width for i in images)
    h = max(i.height for i in images)
    rows = (len(images) + columns - 1) // columns
    sheet = Image.new("RGB", (columns * (w + pad) + pad, rows * (h + pad) + pad), (200, 200, 205))
    for k, im in enumerate(images):
        sheet.paste(im, (pad + (k % columns) * (w + pad), pad + (k // columns) * (h + pad)))
    return sheet


def contact_sheet(glb: str | Path, out: str | Path, size: int = 300) -> Path:
    """Render the sheet to ``out`` (PNG) and return its path."""
    c = Character.load(glb)
    names = sorted(c.expressions, key=lambda n: (n != "neutral", list(c.expressions).index(n)))
    r = SheetRenderer(size, size, 3, BG)
    faces = grid(face_views(c, names, size, r), 5)
    breath = grid(breathing_views(c, size), 7)
    title_h = 40
    w = max(faces.width, breath.width)
    sheet = Image.new("RGB", (w, title_h + faces.height + breath.height + title_h), (200, 200, 205))
    d = ImageDraw.Draw(sheet)
    d.text(
        (10, 10),
        f"Expression presets (spec/faces.json) - {Path(glb).name}",
        fill=(10, 10, 20),
        font=_font(20),
    )
    sheet.paste(faces, (0, title_h))
    d.text(
        (10, title_h + faces.height + 10),
        "Breathing: volume 0 (max expiration) / 1 (max inspiration)",
        fill=(10, 10, 20),
        font=_font(20),
    )
    sheet.paste(breath, (0, 2 * title_h + faces.height))
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(out)
    return out
