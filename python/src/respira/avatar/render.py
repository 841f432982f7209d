"""A small offline rasteriser for looking at characters: OpenGL 3.3 through moderngl on a
headless EGL context (Mesa's llvmpipe on a machine without GPU), no window, no browser.

It draws triangle meshes with a base colour (factor × optional sRGB texture), a directional
key/fill light rig with Blinn–Phong highlights and a hemisphere ambient, supersampled for
smooth edges. It is for contact sheets and checks, not for the study's stimuli (those come
from the viewer's deterministic render mode).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np

from .errors import AvatarError


@dataclass
class DrawMesh:
    """One drawable primitive (model space, metres)."""

    positions: np.ndarray  # (n, 3)
    normals: np.ndarray  # (n, 3)
    indices: np.ndarray  # (m, 3) or (3m,)
    uvs: np.ndarray | None = None  # (n, 2), glTF convention (v down)
    color: tuple[float, float, float, float] = (0.8, 0.8, 0.8, 1.0)  # linear RGBA factor
    texture: object | None = None  # PIL image (sRGB) or None
    roughness: float = 0.6
    colors: np.ndarray | None = None  # (n, 3) linear per-vertex colours; overrides color/texture


@dataclass
class Light:
    direction: tuple[float, float, float]  # direction the light travels (towards the scene)
    color: tuple[float, float, float] = (1.0, 1.0, 1.0)


@dataclass
class Camera:
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    fov_y: float = 30.0  # degrees; ignored when ortho_height is set
    ortho_height: float | None = None  # metres visible vertically for an orthographic view
    near: float = 0.05
    far: float = 50.0

    def view(self) -> np.ndarray:
        e, t, u = (np.asarray(x, float) for x in (self.eye, self.target, self.up))
        f = t - e
        f /= np.linalg.norm(f)
        s = np.cross(f, u)
        s /= np.linalg.norm(s)
        u2 = np.cross(s, f)
        m = np.eye(4)
        m[0, :3], m[1, :3], m[2, :3] = s, u2, -f
        m[:3, 3] = -m[:3, :3] @ e
        return m

    def projection(self, aspect: float) -> np.ndarray:
        n, f = self.near, self.far
        m = np.zeros((4, 4))
        if self.ortho_height is not None:
            h = self.ortho_height / 2
            w = h * aspect
            m[0, 0], m[1, 1], m[2, 2], m[3, 3] = 1 / w, 1 / h, -2 / (f - n), 1
            m[2, 3] = -(f + n) / (f - n)
            return m
        t = 1 / np.tan(np.radians(self.fov_y) / 2)
        m[0, 0], m[1, 1] = t / aspect, t
        m[2, 2], m[2, 3] = (f + n) / (n - f), 2 * f * n / (n - f)
        m[3, 2] = -1
        return m


# The study's lighting: a strong white light from the front and a dim white light from the right
# (the character's right is -X; lights travel towards the scene), plus a soft back light.
STUDY_LIGHTS = (
    Light((0.15, -0.35, -1.0), (1.55, 1.52, 1.48)),
    Light((1.0, -0.2, -0.15), (0.38, 0.38, 0.40)),
    Light((-0.3, -0.4, 1.0), (0.30, 0.31, 0.34)),
)

_VS = """
#version 330
uniform mat4 mvp;
uniform mat4 model;
in vec3 in_pos;
in vec3 in_nrm;
in vec2 in_uv;
in vec3 in_col;
out vec3 v_pos;
out vec3 v_nrm;
out vec2 v_uv;
out vec3 v_col;
void main() {
    v_pos = (model * vec4(in_pos, 1.0)).xyz;
    v_nrm = mat3(model) * in_nrm;
    v_uv = in_uv;
    v_col = in_col;
    gl_Position = mvp * vec4(in_pos, 1.0);
}
"""

_FS = """
#version 330
uniform vec4 base_color;
uniform bool use_tex;
uniform bool use_vcol;
uniform sampler2D tex;
uniform vec3 eye;
uniform float shininess;
uniform float spec_strength;
uniform vec3 light_dir[4];
uniform vec3 light_col[4];
uniform int n_lights;
uniform vec3 sky;
uniform vec3 ground;
in vec3 v_pos;
in vec3 v_nrm;
in vec2 v_uv;
in vec3 v_col;
out vec4 frag;
void main() {
    vec3 albedo = base_color.rgb;
    if (use_tex) albedo *= pow(texture(tex, v_uv).rgb, vec3(2.2));
    if (use_vcol) albedo = v_col;
    vec3 n = normalize(v_nrm);
    vec3 v = normalize(eye - v_pos);
    if (dot(n, v) < 0.0) n = -n;
    float hemi = 0.5 + 0.5 * n.y;
    vec3 c = albedo * mix(ground, sky, hemi);
    for (int i = 0; i < n_lights; ++i) {
        vec3 l = -normalize(light_dir[i]);
        float d = max(dot(n, l), 0.0);
        // a little wrap for skin-like softness
        float dw = max((dot(n, l) + 0.25) / 1.25, 0.0);
        vec3 h = normalize(l + v);
        float s = pow(max(dot(n, h), 0.0), shininess) * spec_strength * step(0.0, d);
        c += light_col[i] * (albedo * mix(d, dw, 0.6) + vec3(s));
    }
    c = c / (1.0 + 0.15 * c);  // gentle tone mapping
    frag = vec4(pow(clamp(c, 0.0, 1.0), vec3(1.0 / 2.2)), 1.0);
}
"""


@dataclass
class SheetRenderer:
    """Offscreen renderer; ``render`` returns a PIL image of ``width`` × ``height``."""

    width: int = 640
    height: int = 640
    ssaa: int = 3
    background: tuple[int, int, int] = (236, 236, 240)
    _ctx: object = field(default=None, init=False, repr=False)

    def _context(self):
        if self._ctx is None:
            try:
                import moderngl
            except ImportError as err:  # pragma: no cover - dependency missing
                raise AvatarError("rendering needs the Python package moderngl") from err
            try:
                self._ctx = moderngl.create_standalone_context(backend="egl")
            except Exception as err:  # noqa: BLE001 - driver errors have many types
                raise AvatarError(
                    "could not create a headless OpenGL context (EGL). On Debian install "
                    f"libegl1 and libgl1-mesa-dri. ({err})"
                ) from err
            self._prog = self._ctx.program(vertex_shader=_VS, fragment_shader=_FS)
        return self._ctx

    def release(self) -> None:
        if self._ctx is not None:
            self._ctx.release()
            self._ctx = None

    def render(self, meshes: list[DrawMesh], camera: Camera, lights=STUDY_LIGHTS):
        from PIL import Image

        ctx = self._context()
        w, h = self.width * self.ssaa, self.height * self.ssaa
        fbo = ctx.simple_framebuffer((w, h), components=4)
        fbo.use()
        ctx.enable(ctx.DEPTH_TEST)
        ctx.disable(ctx.CULL_FACE)
        bg = tuple(c / 255 for c in self.background)
        fbo.clear(*bg, 1.0)
        view, proj = camera.view(), camera.projection(w / h)
        mvp = (proj @ view).astype("f4")
        prog = self._prog
        prog["mvp"].write(mvp.T.tobytes())
        prog["model"].write(np.eye(4, dtype="f4").tobytes())
        prog["eye"].value = tuple(float(x) for x in camera.eye)
        if camera.ortho_height is not None:  # a far eye along the view direction
            d = np.asarray(camera.target, float) - np.asarray(camera.eye, float)
            prog["eye"].value = tuple(float(x) for x in np.asarray(camera.eye) - 100 * d)
        ld = list(lights)[:4]
        prog["n_lights"].value = len(ld)
        dirs = [tuple(float(x) for x in lt.direction) for lt in ld] + [(0.0, 0.0, -1.0)] * (4 - len(ld))
        cols = [tuple(float(x) for x in lt.color) for lt in ld] + [(0.0, 0.0, 0.0)] * (4 - len(ld))
        prog["light_dir"].value = dirs
        prog["light_col"].value = cols
        prog["sky"].value = (0.24, 0.25, 0.27)
        prog["ground"].value = (0.10, 0.095, 0.09)
        resources = []
        for m in meshes:
            n = len(m.positions)
            uv = m.uvs if m.uvs is not None else np.zeros((n, 2))
            col = m.colors if m.colors is not None else np.zeros((n, 3))
            data = np.hstack([m.positions, m.normals, uv, col]).astype("f4")
            vbo = ctx.buffer(data.tobytes())
            ibo = ctx.buffer(np.asarray(m.indices, dtype="u4").ravel().tobytes())
            vao = ctx.vertex_array(prog, [(vbo, "3f 3f 2f 3f", "in_pos", "in_nrm", "in_uv", "in_col")], ibo)
            resources += [vbo, ibo, vao]
            prog["base_color"].value = tuple(float(x) for x in m.color)
            prog["use_vcol"].value = m.colors is not None
            prog["shininess"].value = float(2.0 / max(m.roughness, 0.05) ** 4)
            prog["spec_strength"].value = float(0.25 * (1 - m.roughness) ** 2 + 0.02)
            if m.texture is not None and m.colors is None:
                img = m.texture.convert("RGB")
                tex = ctx.texture(img.size, 3, img.tobytes())
                tex.build_mipmaps()
                tex.filter = (ctx.LINEAR_MIPMAP_LINEAR, ctx.LINEAR)
                tex.use(0)
                prog["tex"].value = 0
                prog["use_tex"].value = True
                resources.append(tex)
            else:
                prog["use_tex"].value = False
            vao.render()
        raw = fbo.read(components=3)
        for r in resources:
            r.release()
        fbo.release()
        img = Image.frombytes("RGB", (w, h), raw).transpose(Image.Transpose.FLIP_TOP_BOTTOM)
        if self.ssaa > 1:
            img = img.resize((self.width, self.height), Image.Resampling.LANCZOS)
        return img


def available() -> bool:
    """Whether a headless OpenGL context can be made here (for tests to report clearly)."""
    try:
        SheetRenderer(8, 8, 1)._context()
        return True
    except AvatarError:
        return False


os.environ.setdefault("EGL_PLATFORM", "surfaceless")
