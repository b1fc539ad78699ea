"""Camera matrices and the controllers that move the viewer camera.

Matrices are numpy ``float64`` 4×4 arrays in the mathematical convention
(column vectors: ``clip = P @ V @ M @ p``); :func:`gl_bytes` turns one into
the column-major ``float32`` bytes GLSL expects. Clip space is OpenGL's
(z in -1..1, right-handed view looking down -z).

Pure numpy: no OpenGL and no GUI here, so the editor can drive a controller
from mouse events and the tests can check matrices against known values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from codegen.ir import CameraSpec, LightSpec
from renderer.errors import RenderError


def _normalize(v) -> np.ndarray:
    v = np.asarray(v, dtype=np.float64)
    n = float(np.linalg.norm(v))
    if n == 0.0:
        raise ValueError("cannot normalise a zero vector")
    return v / n


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """View matrix of a camera at ``eye`` looking at ``target`` (gluLookAt).

    Parameters
    ----------
    eye, target, up : sequence of 3 floats

    Returns
    -------
    numpy.ndarray
        4×4 world → view matrix.

    Examples
    --------
    >>> float(look_at((0, 0, 5), (0, 0, 0))[2, 3])
    -5.0
    """
    eye = np.asarray(eye, dtype=np.float64)
    f = _normalize(np.asarray(target, dtype=np.float64) - eye)
    up = np.asarray(up, dtype=np.float64)
    if abs(float(np.dot(f, _normalize(up)))) > 0.999:
        # Looking along ``up``: any perpendicular vector gives a valid frame.
        up = np.array([0.0, 0.0, -1.0]) if abs(f[1]) > 0.5 else np.array([0.0, 1.0, 0.0])
    s = _normalize(np.cross(f, up))
    u = np.cross(s, f)
    m = np.identity(4)
    m[0, :3], m[1, :3], m[2, :3] = s, u, -f
    m[0, 3], m[1, 3], m[2, 3] = -np.dot(s, eye), -np.dot(u, eye), np.dot(f, eye)
    return m


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Perspective projection (gluPerspective) with a vertical field of view in degrees."""
    if not (0.0 < fov_y_deg < 180.0) or near <= 0.0 or far <= near or aspect <= 0.0:
        raise ValueError(f"bad perspective: fov {fov_y_deg}, aspect {aspect}, near {near}, far {far}")
    f = 1.0 / math.tan(math.radians(fov_y_deg) / 2.0)
    m = np.zeros((4, 4))
    m[0, 0] = f / aspect
    m[1, 1] = f
    m[2, 2] = (far + near) / (near - far)
    m[2, 3] = 2.0 * far * near / (near - far)
    m[3, 2] = -1.0
    return m


def orthographic(left: float, right: float, bottom: float, top: float, near: float, far: float) -> np.ndarray:
    """Orthographic projection (glOrtho)."""
    m = np.identity(4)
    m[0, 0] = 2.0 / (right - left)
    m[1, 1] = 2.0 / (top - bottom)
    m[2, 2] = -2.0 / (far - near)
    m[0, 3] = -(right + left) / (right - left)
    m[1, 3] = -(top + bottom) / (top - bottom)
    m[2, 3] = -(far + near) / (far - near)
    return m


def gl_bytes(m: np.ndarray) -> bytes:
    """Column-major float32 bytes of a matrix, as a GLSL ``matN`` uniform takes them."""
    return np.ascontiguousarray(np.asarray(m, dtype=np.float32).T).tobytes()


def normal_matrix(m: np.ndarray) -> np.ndarray:
    """Inverse-transpose of the upper 3×3 of ``m`` (transforms normals)."""
    upper = np.asarray(m, dtype=np.float64)[:3, :3]
    try:
        return np.linalg.inv(upper).T
    except np.linalg.LinAlgError:
        # A degenerate scale (0 on an axis) flattens the model; keep it drawable.
        return np.identity(3)


@dataclass
class Camera:
    """A camera the renderer computes matrices from; the controllers move it.

    ``projection`` is ``"perspective"`` or ``"orthographic"``; ``ortho_size``
    is half the height of the orthographic view volume.
    """

    eye: np.ndarray
    target: np.ndarray
    up: np.ndarray
    projection: str = "perspective"
    fov_deg: float = 60.0
    near: float = 0.01
    far: float = 100.0
    ortho_size: float = 5.0
    aspect: float | None = None     # fixed aspect (light cameras); None: the viewport's

    @classmethod
    def from_spec(cls, spec: CameraSpec) -> Camera:
        """A viewer or static camera from its IR description."""
        return cls(eye=np.array(spec.position, dtype=np.float64),
                   target=np.array(spec.target, dtype=np.float64),
                   up=np.array(spec.up, dtype=np.float64),
                   projection=spec.projection,
                   fov_deg=60.0 if spec.fov_deg is None else float(spec.fov_deg),
                   near=spec.near, far=spec.far,
                   ortho_size=5.0 if spec.ortho_size is None else spec.ortho_size)

    def view(self) -> np.ndarray:
        """World → view matrix."""
        return look_at(self.eye, self.target, self.up)

    def projection_matrix(self, aspect: float) -> np.ndarray:
        """View → clip matrix for a viewport of the given width/height (unless the camera fixes it)."""
        aspect = self.aspect if self.aspect is not None else aspect
        if self.projection == "orthographic":
            h = self.ortho_size
            return orthographic(-h * aspect, h * aspect, -h, h, self.near, self.far)
        return perspective(self.fov_deg, aspect, self.near, self.far)

    def view_projection(self, aspect: float) -> np.ndarray:
        """``projection @ view``."""
        return self.projection_matrix(aspect) @ self.view()


def light_camera(light: LightSpec, spec: CameraSpec | None = None,
                 bounds: tuple[np.ndarray, np.ndarray] | None = None) -> Camera:
    """The camera a light sees the scene through, for shadow maps.

    * spot: perspective from the light's position along its direction, with a
      field of view of twice the cutoff angle (unless ``spec.fov_deg`` is set);
    * directional: orthographic along the direction, fitted around the
      scene's bounding sphere (near and far enclose it);
    * point: perspective along the direction, 90° unless ``spec.fov_deg`` is set.

    The aspect is fixed at 1 so that the matrices are the same whether the
    shadow pass or the pass reading the shadow map asks for them.

    Parameters
    ----------
    light : LightSpec
    spec : CameraSpec, optional
        The light camera node's own settings (near, far, fov_deg, ortho_size).
    bounds : (min xyz, max xyz), optional
        The scene's world-space bounds, needed for a directional light.

    Raises
    ------
    RenderError
        A directional light with no scene bounds, or a spot cutoff outside 0..90°.
    """
    spec = spec or CameraSpec(id="light_camera", mode="light", fov_deg=None)
    direction = _normalize(light.direction)
    position = np.asarray(light.position, dtype=np.float64)
    up = np.array([0.0, 1.0, 0.0])
    if light.kind == "directional":
        if bounds is None:
            raise RenderError(f"light '{light.id}' is directional: its camera needs a scene to fit around",
                              node=light.id)
        lo, hi = (np.asarray(b, dtype=np.float64) for b in bounds)
        center = (lo + hi) / 2.0
        radius = max(float(np.linalg.norm(hi - lo)) / 2.0, 1e-3)
        eye = center - direction * radius * 2.0
        size = spec.ortho_size if spec.ortho_size is not None else radius
        return Camera(eye=eye, target=center, up=up, projection="orthographic",
                      near=radius * 0.5, far=radius * 3.5, ortho_size=size, aspect=1.0)
    if light.kind == "spot":
        if spec.fov_deg is not None:
            fov = float(spec.fov_deg)
        elif 0.0 < light.cutoff_deg < 90.0:
            fov = 2.0 * light.cutoff_deg
        else:
            raise RenderError(f"light '{light.id}' is a spot with cutoff {light.cutoff_deg}°; "
                              f"a shadow camera needs a cutoff between 0 and 90°", node=light.id)
    else:
        fov = 90.0 if spec.fov_deg is None else float(spec.fov_deg)
    # One unit along the direction is lost in the rounding of a position far
    # from the origin (position + direction == position at 1e17); step as far
    # as the position is large there, so the view keeps its direction.
    far_out = float(np.max(np.abs(position)))
    reach = far_out if far_out > 2.0 ** 20 else 1.0
    return Camera(eye=position, target=position + direction * reach, up=up, projection="perspective",
                  fov_deg=fov, near=spec.near, far=spec.far, aspect=1.0)


class OrbitController:
    """Orbit a camera around its target: rotate, zoom and pan from mouse input.

    ``rotate`` and ``pan`` take mouse movement in pixels; ``zoom`` takes
    wheel steps (positive: closer).

    Examples
    --------
    >>> cam = Camera(np.array([0., 0., 5.]), np.zeros(3), np.array([0., 1., 0.]))
    >>> OrbitController(cam).zoom(1)
    >>> round(float(np.linalg.norm(cam.eye)), 3)
    4.5
    """

    def __init__(self, camera: Camera, degrees_per_pixel: float = 0.4, zoom_step: float = 0.9,
                 pan_per_pixel: float = 0.002):
        self.camera = camera
        self.degrees_per_pixel = degrees_per_pixel
        self.zoom_step = zoom_step
        self.pan_per_pixel = pan_per_pixel
        self._from_camera()

    def _from_camera(self) -> None:
        offset = self.camera.eye - self.camera.target
        self.distance = max(float(np.linalg.norm(offset)), 1e-6)
        self.yaw = math.degrees(math.atan2(offset[0], offset[2]))
        self.pitch = math.degrees(math.asin(max(-1.0, min(1.0, offset[1] / self.distance))))

    def _apply(self) -> None:
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        offset = np.array([math.sin(yaw) * math.cos(pitch), math.sin(pitch), math.cos(yaw) * math.cos(pitch)])
        self.camera.eye = self.camera.target + offset * self.distance

    def rotate(self, dx: float, dy: float) -> None:
        """Turn around the target: ``dx`` pixels around the up axis, ``dy`` pixels up/down (clamped at ±89°)."""
        self.yaw -= dx * self.degrees_per_pixel
        self.pitch = max(-89.0, min(89.0, self.pitch + dy * self.degrees_per_pixel))
        self._apply()

    def zoom(self, d: float) -> None:
        """Move ``d`` wheel steps towards the target (negative: away)."""
        self.distance = max(1e-3, self.distance * self.zoom_step ** d)
        self._apply()

    def pan(self, dx: float, dy: float) -> None:
        """Slide camera and target in the view plane by mouse pixels, scaled by the distance."""
        view = self.camera.view()
        right, up = view[0, :3], view[1, :3]
        shift = (-right * dx + up * dy) * self.distance * self.pan_per_pixel
        self.camera.target = self.camera.target + shift
        self.camera.eye = self.camera.eye + shift

    def reset(self, eye, target) -> None:
        """Put the camera back at ``eye`` looking at ``target``."""
        self.camera.eye = np.asarray(eye, dtype=np.float64)
        self.camera.target = np.asarray(target, dtype=np.float64)
        self._from_camera()


class FreeFlyController:
    """Fly a camera: look around with the mouse, move along its own axes.

    Yaw and pitch angles (pitch clamped at ±89°) instead of accumulated
    rotations, so the horizon never rolls and there is no gimbal lock.
    """

    def __init__(self, camera: Camera, degrees_per_pixel: float = 0.2):
        self.camera = camera
        self.degrees_per_pixel = degrees_per_pixel
        d = _normalize(camera.target - camera.eye)
        self.yaw = math.degrees(math.atan2(d[0], -d[2]))
        self.pitch = math.degrees(math.asin(max(-1.0, min(1.0, d[1]))))

    def _forward(self) -> np.ndarray:
        yaw, pitch = math.radians(self.yaw), math.radians(self.pitch)
        return np.array([math.sin(yaw) * math.cos(pitch), math.sin(pitch), -math.cos(yaw) * math.cos(pitch)])

    def look(self, dx: float, dy: float) -> None:
        """Turn by mouse pixels: ``dx`` right, ``dy`` up."""
        self.yaw += dx * self.degrees_per_pixel
        self.pitch = max(-89.0, min(89.0, self.pitch + dy * self.degrees_per_pixel))
        self.camera.target = self.camera.eye + self._forward()

    def move(self, forward: float = 0.0, right: float = 0.0, up: float = 0.0) -> None:
        """Move in world units along the view direction, the right vector and world up."""
        f = self._forward()
        r = _normalize(np.cross(f, np.array([0.0, 1.0, 0.0])))
        step = f * forward + r * right + np.array([0.0, 1.0, 0.0]) * up
        self.camera.eye = self.camera.eye + step
        self.camera.target = self.camera.eye + f
