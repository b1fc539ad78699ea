"""The six face cameras of a cube pass in ``plan.json``.

A cube texture's entry gains a ``cube`` object
(``nodegraph.plan.values.cube_keys``): where its faces come from
(``render``, six ``files``, or one ``equirect`` image), the face order and
``GL_TEXTURE_CUBE_MAP``. A pass writing cubes gains ``cube_faces``: per face, in GL's order, its name, the
direction and up vector of its camera (``codegen.cube.FACES``), the
90-degree field of view, and the view, projection and view-projection
matrices at the pass camera's first-frame position (the camera entry's
``eye``), which an engine puts into the pass's camera uniforms face by face.
"""

from __future__ import annotations

import numpy as np

from codegen.cube import FACE_FOV_DEG, FACES, is_cube_pass
from codegen.ir import Pass
from nodegraph.plan.values import rows, vec
from renderer.camera import look_at, perspective


def cube_faces(p: Pass, camera: dict | None) -> list[dict] | None:
    """The six face cameras of cube pass ``p`` from its camera's plan entry; None for another pass."""
    if not is_cube_pass(p) or camera is None:
        return None
    eye = np.asarray(camera["eye"], dtype=np.float64)
    near, far = float(p.camera.near), float(p.camera.far)
    proj = perspective(FACE_FOV_DEG, 1.0, near, far)
    out = []
    for i, face in enumerate(FACES):
        view = look_at(eye, eye + np.asarray(face.forward), face.up)
        out.append({"face": i, "name": face.name, "gl_face": f"GL_TEXTURE_CUBE_MAP_{_gl_name(face.name)}",
                    "forward": vec(face.forward), "up": vec(face.up), "eye": vec(eye), "fov_deg": FACE_FOV_DEG,
                    "aspect": 1.0, "near": near, "far": far, "view": rows(view), "projection_matrix": rows(proj),
                    "view_projection": rows(proj @ view)})
    return out


def _gl_name(face: str) -> str:
    return ("POSITIVE_" if face[0] == "+" else "NEGATIVE_") + face[1].upper()
