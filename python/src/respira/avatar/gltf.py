"""glTF 2.0 I/O: a small builder on pygltflib for writing .glb files (dense and sparse
accessors, images), and a reader that decodes any accessor (strides, normalised integers,
sparse substitution) from a .glb/.vrm/.gltf as a plain JSON dict plus binary buffers.
"""

from __future__ import annotations

import base64
import json
import struct
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pygltflib as gl

from .errors import AvatarError

COMPONENT = {  # componentType → numpy dtype
    5120: np.int8,
    5121: np.uint8,
    5122: np.int16,
    5123: np.uint16,
    5125: np.uint32,
    5126: np.float32,
}
NCOMP = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
GLB_MAGIC = 0x46546C67
CHUNK_JSON, CHUNK_BIN = 0x4E4F534A, 0x004E4942


def _pad4(b: bytearray, fill: bytes = b"\x00") -> None:
    while len(b) % 4:
        b += fill


class GlbBuilder:
    """Accumulates buffer views and accessors into one binary buffer; ``save`` writes a .glb."""

    def __init__(self, generator: str = "respira"):
        self.gltf = gl.GLTF2(asset=gl.Asset(generator=generator, version="2.0"))
        self.blob = bytearray()

    def view(self, data: bytes, target: int | None = None, stride: int | None = None) -> int:
        _pad4(self.blob)
        self.gltf.bufferViews.append(
            gl.BufferView(
                buffer=0, byteOffset=len(self.blob), byteLength=len(data), target=target, byteStride=stride
            )
        )
        self.blob += data
        return len(self.gltf.bufferViews) - 1

    def accessor(
        self,
        array: np.ndarray,
        *,
        kind: str,
        component: int,
        normalized: bool = False,
        minmax: bool = False,
        target: int | None = ARRAY_BUFFER,
        name: str | None = None,
    ) -> int:
        arr = np.ascontiguousarray(array, dtype=COMPONENT[component])
        count = arr.shape[0]
        bv = self.view(arr.tobytes(), target=target)
        acc = gl.Accessor(
            bufferView=bv,
            componentType=component,
            count=count,
            type=kind,
            normalized=normalized or None,
            name=name,
        )
        if minmax:
            flat = arr.reshape(count, -1)
            acc.min = [_num(x) for x in flat.min(axis=0)]
            acc.max = [_num(x) for x in flat.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def sparse_vec3(
        self, count: int, dense: np.ndarray, *, tol: float = 0.0, minmax: bool = True, name: str | None = None
    ) -> int:
        """A VEC3 float accessor of ``count`` elements, zero except where |dense| > tol, stored
        sparsely without a base buffer view (the base is all zeros)."""
        d = np.asarray(dense, np.float32).reshape(count, 3)
        idx = np.flatnonzero(np.abs(d).max(axis=1) > tol)
        acc = gl.Accessor(componentType=gl.FLOAT, count=count, type=gl.VEC3, name=name)
        shown = np.zeros_like(d)
        if len(idx):
            itype, dt = (gl.UNSIGNED_SHORT, np.uint16) if count <= 65535 else (gl.UNSIGNED_INT, np.uint32)
            iv = self.view(idx.astype(dt).tobytes())
            vv = self.view(np.ascontiguousarray(d[idx]).tobytes())
            acc.sparse = gl.Sparse(
                count=len(idx),
                indices=gl.AccessorSparseIndices(bufferView=iv, componentType=itype),
                values=gl.AccessorSparseValues(bufferView=vv),
            )
            shown[idx] = d[idx]
        if minmax:
            acc.min = [_num(x) for x in shown.min(axis=0)]
            acc.max = [_num(x) for x in shown.max(axis=0)]
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def image(self, data: bytes, mime: str, name: str | None = None) -> int:
        bv = self.view(data)
        self.gltf.images.append(gl.Image(bufferView=bv, mimeType=mime, name=name))
        return len(self.gltf.images) - 1

    def save(self, path: str | Path, extras: dict | None = None) -> int:
        """Write the .glb; ``extras`` {"asset": …, "mesh": …} (mesh 0) are set verbatim."""
        _pad4(self.blob)
        self.gltf.buffers = [gl.Buffer(byteLength=len(self.blob))]
        self.gltf.set_binary_blob(bytes(self.blob))
        doc = json.loads(self.gltf.gltf_to_json(separators=(",", ":"), indent=None))
        for acc in doc.get("accessors", []):
            if "bufferView" not in acc:
                acc.pop("byteOffset", None)  # only meaningful with a buffer view
        if extras:
            if "asset" in extras:
                doc["asset"]["extras"] = extras["asset"]
            if "mesh" in extras:
                doc["meshes"][0]["extras"] = extras["mesh"]
        data = glb_bytes(doc, bytes(self.blob))
        Path(path).write_bytes(data)
        return len(data)


def _num(x) -> float | int:
    v = x.item() if hasattr(x, "item") else x
    return int(v) if isinstance(v, (int, np.integer)) else float(v)


# -- container --------------------------------------------------------------------------------


def glb_bytes(doc: dict, bin_chunk: bytes | None) -> bytes:
    js = bytearray(json.dumps(doc, separators=(",", ":"), ensure_ascii=False).encode("utf-8"))
    _pad4(js, b" ")
    out = bytearray()
    chunks = [(CHUNK_JSON, bytes(js))]
    if bin_chunk is not None:
        b = bytearray(bin_chunk)
        _pad4(b)
        chunks.append((CHUNK_BIN, bytes(b)))
    total = 12 + sum(8 + len(c) for _, c in chunks)
    out += struct.pack("<III", GLB_MAGIC, 2, total)
    for kind, c in chunks:
        out += struct.pack("<II", len(c), kind)
        out += c
    return bytes(out)


@dataclass
class Document:
    """A glTF asset as its JSON dict and its buffers' bytes (index-aligned with ``buffers``)."""

    json: dict
    buffers: list[bytearray] = field(default_factory=list)
    path: Path | None = None

    def accessor(self, index: int) -> np.ndarray:
        return read_accessor(self, index)


def load(path: str | Path) -> Document:
    """Read a .glb / .vrm (binary) or .gltf (JSON, external or data-URI buffers)."""
    p = Path(path)
    try:
        data = p.read_bytes()
    except OSError as err:
        raise AvatarError(f"{p}: {err.strerror or err}") from err
    if data[:4] == b"glTF":
        doc, binchunk = parse_glb(data, str(p))
        bufs: list[bytearray] = []
        for i, b in enumerate(doc.get("buffers", [])):
            if "uri" in b:
                bufs.append(bytearray(_read_uri(b["uri"], p)))
            elif i == 0 and binchunk is not None:
                bufs.append(bytearray(binchunk))
            else:
                raise AvatarError(f"{p}: buffers[{i}] has no uri and there is no BIN chunk")
        return Document(doc, bufs, p)
    try:
        doc = json.loads(data.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as err:
        raise AvatarError(f"{p}: neither a GLB nor glTF JSON ({err})") from err
    bufs = [bytearray(_read_uri(b["uri"], p)) for b in doc.get("buffers", [])]
    return Document(doc, bufs, p)


def parse_glb(data: bytes, name: str = "glb") -> tuple[dict, bytes | None]:
    if len(data) < 20:
        raise AvatarError(f"{name}: truncated GLB")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != GLB_MAGIC or version != 2:
        raise AvatarError(f"{name}: not a glTF 2.0 GLB")
    off, doc, binchunk = 12, None, None
    while off + 8 <= min(length, len(data)):
        clen, ctype = struct.unpack_from("<II", data, off)
        chunk = data[off + 8 : off + 8 + clen]
        if ctype == CHUNK_JSON:
            doc = json.loads(chunk.decode("utf-8"))
        elif ctype == CHUNK_BIN and binchunk is None:
            binchunk = chunk
        off += 8 + clen
    if doc is None:
        raise AvatarError(f"{name}: GLB without a JSON chunk")
    return doc, binchunk


def _read_uri(uri: str, base: Path) -> bytes:
    if uri.startswith("data:"):
        head, _, payload = uri.partition(",")
        return base64.b64decode(payload) if head.endswith(";base64") else payload.encode()
    from urllib.parse import unquote

    f = base.parent / unquote(uri)
    try:
        return f.read_bytes()
    except OSError as err:
        raise AvatarError(f"{base}: cannot read buffer {uri!r} ({err.strerror or err})") from err


def _view_bytes(doc: Document, view_index: int) -> tuple[memoryview, int | None]:
    bv = doc.json["bufferViews"][view_index]
    buf = doc.buffers[bv["buffer"]]
    off = bv.get("byteOffset", 0)
    return memoryview(buf)[off : off + bv["byteLength"]], bv.get("byteStride")


def _read_plain(
    doc: Document,
    view_index: int,
    byte_offset: int,
    component: int,
    n: int,
    count: int,
    stride: int | None = None,
) -> np.ndarray:
    mv, vstride = _view_bytes(doc, view_index)
    dt = np.dtype(COMPONENT[component])
    elem = dt.itemsize * n
    stride = vstride or stride or elem
    if stride == elem:
        arr = np.frombuffer(mv, dtype=dt, count=count * n, offset=byte_offset)
        return arr.reshape(count, n).copy()
    raw = np.frombuffer(mv, dtype=np.uint8)
    rows = np.stack([raw[byte_offset + i * stride : byte_offset + i * stride + elem] for i in range(count)])
    return rows.view(dt).reshape(count, n).copy()


def read_accessor(doc: Document, index: int) -> np.ndarray:
    """Accessor values as float64 (normalised integers mapped to [0,1]/[-1,1]) or integers."""
    acc = doc.json["accessors"][index]
    comp, kind, count = acc["componentType"], acc["type"], acc["count"]
    n = NCOMP[kind]
    if "bufferView" in acc:
        arr = _read_plain(doc, acc["bufferView"], acc.get("byteOffset", 0), comp, n, count)
    else:
        arr = np.zeros((count, n), dtype=COMPONENT[comp])
    sp = acc.get("sparse")
    if sp:
        ind = sp["indices"]
        idx = _read_plain(
            doc, ind["bufferView"], ind.get("byteOffset", 0), ind["componentType"], 1, sp["count"]
        )[:, 0]
        val = sp["values"]
        vals = _read_plain(doc, val["bufferView"], val.get("byteOffset", 0), comp, n, sp["count"])
        arr = arr.copy()
        arr[idx.astype(np.int64)] = vals
    if acc.get("normalized"):
        info = np.iinfo(COMPONENT[comp])
        out = arr.astype(np.float64) / info.max
        return np.maximum(out, -1.0) if info.min < 0 else out
    if comp == 5126:
        return arr.astype(np.float64)
    return arr.astype(np.int64)
