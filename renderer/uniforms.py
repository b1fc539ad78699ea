"""Uniform and uniform-block binding: which value each uniform of a pass's program gets.

When a pass is built, :func:`bind_program` applies the binding table the
generator returned with the pass's source (:class:`codegen.bindings.Bindings`)
to its linked program: each sampler gets the texture unit the table gives it
and each uniform block its binding point, whether or not the target wrote
them into the GLSL, so the numbers are the generator's, never chosen here.
It then finds the built-in uniforms the program declares, turns static
values into the bytes ``glUniform*v`` takes (:func:`static_uniform_bytes`)
and checks the uniforms fed by camera and light value pins. The result, a
:class:`ProgramBinding`, is what drawing the pass writes from then on.

This module writes only uniforms, texture-unit numbers and block bindings:
it never draws, never binds framebuffers and never reads the per-frame
cameras (the pass writes those values, :mod:`renderer.pass_runtime`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import moderngl
import numpy as np

from codegen.bindings import Bindings
from codegen.glsl_types import VALUE_TYPES
from codegen.ir import CameraSpec, Effect, LightSpec, Pass, UniformSpec
from codegen.names import BUILTIN_UNIFORMS, MATERIAL_SAMPLERS
from renderer.errors import RenderError
from renderer.lights import LIGHT_SIZE
from renderer.materials import MATERIAL_SIZE, TEXTURE_KINDS

# the numpy dtype a uniform's scalars are written as (bool uniforms are set as ints)
_DTYPES = {"float": "f4", "int": "i4", "uint": "u4", "bool": "i4"}

# the value pins of camera and light nodes a uniform may take its value from, with their types
_CAMERA_PINS = {"view_projection": "mat4", "view": "mat4", "projection": "mat4", "position": "vec3"}
_LIGHT_PINS = {"position": "vec3", "direction": "vec3"}
# the built-in uniforms a pass may declare, looked up once per program
_BUILTINS = (*BUILTIN_UNIFORMS, "light_count")


def _fit_bytes(data: bytes, uniform) -> bytes:
    """Trim or zero-pad to what the linked uniform holds (drivers shorten arrays to the last used index)."""
    size = uniform.array_length * uniform.element_size
    return data[:size] if len(data) >= size else data + bytes(size - len(data))


def static_uniform_bytes(spec: UniformSpec) -> bytes:
    """The bytes of a uniform's static value (zeros when it has none), as ``glUniform*v`` takes them.

    Matrices are given column by column, as GLSL constructors take them.

    Raises
    ------
    RenderError
        A type the renderer cannot set, or a value of the wrong length.
    """
    try:
        scalar, comps = VALUE_TYPES[spec.type]
    except KeyError:
        raise RenderError(f"uniform '{spec.name}' has type {spec.type}, which the renderer cannot set; "
                          f"expected a scalar, vector or matrix type", node=spec.origin or spec.name) from None
    dtype = _DTYPES[scalar]
    count = comps * max(1, spec.array)
    if spec.value is None:
        return bytes(np.zeros(count, dtype=dtype))
    values = np.asarray(spec.value, dtype=np.float64).ravel()
    if values.size == 1 and count > 1 and not spec.array:
        values = np.repeat(values, count) if comps in (2, 3, 4) and not spec.type.startswith("mat") \
            else (np.identity(int(round(comps ** 0.5))) * values[0]).T.ravel()
    if values.size != count:
        raise RenderError(f"uniform '{spec.name}' ({spec.type}{f'[{spec.array}]' if spec.array else ''}) needs "
                          f"{count} numbers, its value has {values.size}", node=spec.origin or spec.name)
    return np.asarray(values, dtype=dtype).tobytes()


def _light_pin_bytes(light: LightSpec, pin: str) -> bytes:
    """The vec3 bytes of a light's ``position`` or ``direction`` value pin (the direction normalised)."""
    if pin == "position":
        return np.asarray(light.position, np.float32).tobytes()
    v = np.asarray(light.direction, np.float64)
    return np.asarray(v / max(float(np.linalg.norm(v)), 1e-12), np.float32).tobytes()


@dataclass
class ProgramBinding:
    """What a pass's program was bound to: texture units, built-ins, fixed values and blocks.

    Made by :func:`bind_program`; the pass that owns it releases it.
    """

    inputs: list = field(default_factory=list)          # (unit, texture name)
    material_units: list = field(default_factory=list)  # (unit, texture kind)
    light_block: int = 0                                # binding point of LightBlock (with light_buffer)
    material_block: int | None = None                   # binding point of MaterialBlock; None: not read
    builtins: dict = field(default_factory=dict)        # name -> moderngl Uniform
    statics: list = field(default_factory=list)         # (Uniform, bytes)
    camera_sourced: list = field(default_factory=list)  # (Uniform, UniformSource) of camera value pins
    light_sourced: list = field(default_factory=list)   # (Uniform, bytes): light values are fixed per effect
    lights: tuple = ()                                  # LightSpecs the LightBlock holds
    light_buffer: moderngl.Buffer | None = None         # the LightBlock's buffer
    model_values: dict = field(default_factory=dict)    # model index -> [(Uniform, bytes)] written per model

    def write_pass_values(self, size: tuple[int, int]) -> None:
        """Write the values fixed for the pass: static values, light value pins, resolution and texel offsets.

        Passes that share a program overwrite each other's values, so a
        pass writes these again whenever another pass used the program
        since it last drew.
        """
        for uniform, data in self.statics:
            uniform.write(data)
        for uniform, data in self.light_sourced:
            uniform.write(data)
        b = self.builtins
        if "resolution" in b:
            b["resolution"].value = (float(size[0]), float(size[1]))
        if "tex_offset_hor" in b:
            b["tex_offset_hor"].value = (1.0 / size[0], 0.0)
        if "tex_offset_vert" in b:
            b["tex_offset_vert"].value = (0.0, 1.0 / size[1])

    def release(self) -> None:
        """Free the light buffer (the program itself belongs to the program cache)."""
        if self.light_buffer is not None:
            self.light_buffer.release()
            self.light_buffer = None


def _add_model_values(binding: ProgramBinding, p: Pass, spec: UniformSpec, uniform) -> None:
    """Per-model bytes of a static uniform some model of the pass's scene gives a value.

    Every model then gets an entry for it: its own value, or the pass's, so
    that a model drawn after another never keeps the other's value.
    """
    models = p.scene.models if p.kind == "3d" and p.scene is not None else ()
    if not any(name == spec.name for m in models for name, _ in m.uniforms):
        return
    own = _fit_bytes(static_uniform_bytes(spec), uniform)
    for i, m in enumerate(models):
        value = dict(m.uniforms).get(spec.name)
        data = own if value is None else _fit_bytes(static_uniform_bytes(replace(spec, value=value)), uniform)
        binding.model_values.setdefault(i, []).append((uniform, data))


def bind_program(ctx, p: Pass, program: moderngl.Program, effect: Effect,
                 cameras: dict[str, CameraSpec], bindings: Bindings) -> ProgramBinding:
    """Bind a pass's linked program by its binding table: texture units, blocks, built-ins, uniforms.

    Every sampler gets the unit ``bindings.samplers`` gives it and every
    block the binding point of ``bindings.blocks``; samplers and uniforms
    the driver optimised away are skipped.

    Parameters
    ----------
    ctx : moderngl.Context
    p : Pass
    program : moderngl.Program
        The pass's linked program.
    effect : Effect
        The effect the pass belongs to (its lights).
    cameras : dict
        Every camera of the effect by id, the passes' own cameras included.
    bindings : Bindings
        The table the generator returned with the pass's source
        (:attr:`codegen.linemap.PassSource.bindings`).

    Returns
    -------
    ProgramBinding

    Raises
    ------
    RenderError
        A texture or block of the pass the table has no number for (a source
        not made by the generator), more texture units than the OpenGL has
        (the last unit stays free for moderngl's own uploads), a uniform fed
        by a pin no camera or light of the effect has (or of another type), a
        light of the scene that is not one of the effect's, or a block whose
        driver size is not the std140 size.
    """
    binding = ProgramBinding()
    node = p.origin or p.name
    units = bindings.samplers
    for inp in p.inputs:
        if inp.texture.name not in units:
            raise RenderError(f"pass '{p.name}': its source gives no texture unit to '{inp.texture.name}'; "
                              f"render the sources the generator made for it", node=node)
    kinds = dict(zip(MATERIAL_SAMPLERS, TEXTURE_KINDS))
    for name, unit in units.items():
        uniform = program.get(name, None)
        if not isinstance(uniform, moderngl.Uniform):
            continue          # optimised away by the driver: nothing reads that unit
        uniform.value = unit
        if name in kinds:
            binding.material_units.append((unit, kinds[name]))
        else:
            binding.inputs.append((unit, name))
    limit = ctx.info["GL_MAX_COMBINED_TEXTURE_IMAGE_UNITS"] - 1
    needed = max(units.values(), default=-1) + 1
    if needed > limit:
        raise RenderError(f"pass '{p.name}' samples {needed} textures; this OpenGL allows {limit}", node=node)
    for name in _BUILTINS:
        uniform = program.get(name, None)
        if isinstance(uniform, moderngl.Uniform):
            binding.builtins[name] = uniform
    for spec in p.uniforms:
        uniform = program.get(spec.name, None)
        if not isinstance(uniform, moderngl.Uniform):
            continue          # optimised away by the driver
        src = spec.source
        if src is None:
            binding.statics.append((uniform, _fit_bytes(static_uniform_bytes(spec), uniform)))
            _add_model_values(binding, p, spec, uniform)
            continue
        pins = _CAMERA_PINS if src.node in cameras else _LIGHT_PINS if src.node in effect.lights else None
        if pins is None:
            raise RenderError(f"uniform '{spec.name}' takes its value from '{src.node}.{src.pin}', but "
                              f"'{src.node}' is not a camera or light of this effect",
                              node=spec.origin or spec.name)
        if src.pin not in pins:
            raise RenderError(f"uniform '{spec.name}': node '{src.node}' has no value pin '{src.pin}'; "
                              f"expected one of {', '.join(pins)}", node=spec.origin or spec.name)
        if pins[src.pin] != spec.type or spec.array:
            raise RenderError(f"uniform '{spec.name}' is {spec.type} but '{src.node}.{src.pin}' gives "
                              f"{pins[src.pin]}", node=spec.origin or spec.name)
        if src.node in cameras:
            binding.camera_sourced.append((uniform, src))
        else:
            binding.light_sourced.append((uniform, _light_pin_bytes(effect.lights[src.node], src.pin)))
    for name in ("LightBlock", "MaterialBlock"):
        if isinstance(program.get(name, None), moderngl.UniformBlock) and name not in bindings.blocks:
            raise RenderError(f"pass '{p.name}': its source gives no binding to {name}; render the sources "
                              f"the generator made for it", node=node)
    if p.lights > 0:
        block = program.get("LightBlock", None)
        if isinstance(block, moderngl.UniformBlock):
            binding.light_block = block.binding = bindings.blocks["LightBlock"]
            if block.size != LIGHT_SIZE * p.lights:
                raise RenderError(f"pass '{p.name}': the driver's LightBlock is {block.size} bytes, "
                                  f"expected {LIGHT_SIZE * p.lights} (std140, {LIGHT_SIZE} per light)",
                                  node=node)
            ids = p.scene.lights if p.scene is not None else tuple(effect.lights)
            missing = [i for i in ids if i not in effect.lights]
            if missing:
                raise RenderError(f"pass '{p.name}': light '{missing[0]}' of its scene is not a light of "
                                  f"the effect", node=node)
            binding.lights = tuple(effect.lights[i] for i in ids)
            binding.light_buffer = ctx.buffer(reserve=LIGHT_SIZE * p.lights)
    block = program.get("MaterialBlock", None)
    if isinstance(block, moderngl.UniformBlock):
        binding.material_block = block.binding = bindings.blocks["MaterialBlock"]
        if block.size != MATERIAL_SIZE:
            raise RenderError(f"pass '{p.name}': the driver's MaterialBlock is {block.size} bytes, "
                              f"expected {MATERIAL_SIZE}", node=node)
    return binding
