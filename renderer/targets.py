"""Render targets: textures for every rendered texture of an effect, aliasing, framebuffers, resolves.

:class:`Targets` allocates one GPU texture per rendered texture of an effect
(plus a private depth buffer for each 3D pass that tests depth without a
depth target), at sizes resolved against the renderer's viewport, so
viewport-relative textures follow a resize. Multisampled textures get a
second, single-sampled texture that passes read after
:func:`resolve` blits into it.

Aliasing: two transient textures whose lifetimes (first writer to last
access, in pass order) do not overlap and whose format, size, samples and
sampling settings agree share one GPU texture. A texture is transient when
the schedule lists it in ``Effect.lifetimes`` (every rendered texture when
the effect has no lifetimes), it is not the screen texture or kept, nothing
reads it before its first writer in a frame, and its first writer clears
all of it — so a shared texture never shows a previous owner's pixels, and
the image is the same with and without aliasing. :meth:`Targets.memory_report`
gives the bytes with and without; :mod:`codegen.memory` says which textures
are allocated and their bytes, from the IR alone. Every size is checked
against the OpenGL's limits (:func:`max_texture_size`) before the first
texture is allocated.

Depth formats moderngl cannot create (16-bit, 32-bit float, depth-stencil)
are made as moderngl depth textures and then re-specified with the right
internal format through :mod:`renderer.gl`; the stencil half is attached to
the framebuffer by hand. No GUI here.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import moderngl

from codegen.ir import Effect, Pass, TextureSpec
from codegen.memory import PRIVATE_DEPTH, pass_needs_private_depth, private_depth_spec, texture_bytes
from renderer import gl as G
from renderer.cube_targets import create_cube_target, load_cube
from renderer.data_textures import upload_data_texture
from renderer.errors import RenderError
from renderer.materials import load_image, upload_texture
from renderer.samplers import apply_sampler

_DTYPES = {"8": "f1", "16f": "f2", "32f": "f4"}
_DEPTH_FORMATS = {  # format -> (internal format, pixel format, pixel type)
    "depth16": (G.DEPTH_COMPONENT16, G.DEPTH_COMPONENT, G.FLOAT),
    "depth24": (G.DEPTH_COMPONENT24, G.DEPTH_COMPONENT, G.FLOAT),
    "depth32f": (G.DEPTH_COMPONENT32F, G.DEPTH_COMPONENT, G.FLOAT),
    "depth24_stencil8": (G.DEPTH24_STENCIL8, G.DEPTH_STENCIL, G.UNSIGNED_INT_24_8),
}
# A GPU target's key starts with its shape (format, size, samples, sampler state):
# a texture of that shape can be reused by another allocation.
_SHAPE_KEY = 4


def _color_dtype(fmt: str) -> str:
    for suffix in ("32f", "16f", "8"):
        if fmt.endswith(suffix):
            return _DTYPES[suffix]
    raise RenderError(f"texture format '{fmt}' is not a colour format")


@dataclass
class GpuTarget:
    """One GPU texture (with its resolve copy) that one or more rendered textures live in."""

    key: tuple
    size: tuple[int, int]
    texture: moderngl.Texture            # drawn into (multisampled when samples > 0)
    resolved: moderngl.Texture           # sampled by later passes (== texture without samples)
    stencil: bool
    bytes: int
    names: list[str] = field(default_factory=list)

    def release(self) -> None:
        if self.resolved is not self.texture:
            self.resolved.release()
        self.texture.release()


def _respecify_depth(ctx, tex: moderngl.Texture, fmt: str, size, samples: int) -> None:
    internal, pixel_format, pixel_type = _DEPTH_FORMATS[fmt]
    gl = G.GL.get()
    gl.use_scratch_unit(ctx)
    if samples:
        gl.glBindTexture(G.TEXTURE_2D_MULTISAMPLE, tex.glo)
        gl.glTexImage2DMultisample(G.TEXTURE_2D_MULTISAMPLE, samples, internal, size[0], size[1], 1)
        gl.glBindTexture(G.TEXTURE_2D_MULTISAMPLE, 0)
    else:
        gl.glBindTexture(G.TEXTURE_2D, tex.glo)
        gl.glTexImage2D(G.TEXTURE_2D, 0, internal, size[0], size[1], 0, pixel_format, pixel_type, None)
        gl.glBindTexture(G.TEXTURE_2D, 0)


def max_texture_size(ctx) -> int:
    """The largest side, in pixels, of a texture this OpenGL can create and draw into.

    The smallest of ``GL_MAX_TEXTURE_SIZE``, ``GL_MAX_RENDERBUFFER_SIZE`` and
    ``GL_MAX_VIEWPORT_DIMS``: a render target is a texture, attached to a
    framebuffer and drawn through a viewport of its size.
    """
    info = ctx.info
    found = [info.get("GL_MAX_TEXTURE_SIZE"), info.get("GL_MAX_RENDERBUFFER_SIZE"),
             *(info.get("GL_MAX_VIEWPORT_DIMS") or ())]
    return min(int(v) for v in found if v)


def check_size(ctx, spec: TextureSpec, size: tuple[int, int]) -> None:
    """Refuse a texture larger than :func:`max_texture_size` before anything is allocated.

    Raises
    ------
    RenderError
        Naming the texture, its size and the OpenGL's limit. (A driver given
        such a size fails with a bare GL error, or tries and runs out of memory.)
    """
    limit = max_texture_size(ctx)
    if not (1 <= size[0] <= limit and 1 <= size[1] <= limit):
        raise RenderError(f"texture '{spec.name}' is {size[0]}x{size[1]} pixels; this OpenGL allows at most "
                          f"{limit} pixels a side (GL_MAX_TEXTURE_SIZE, GL_MAX_RENDERBUFFER_SIZE, "
                          f"GL_MAX_VIEWPORT_DIMS)", node=spec.origin or spec.name)


def rebuild_mipmaps(tex: moderngl.Texture, spec: TextureSpec) -> None:
    """Renew the mip levels of ``tex`` from level 0 after a pass wrote it, keeping its filter.

    moderngl's ``build_mipmaps`` also sets a trilinear filter, which would
    override ``spec.filter`` ("nearest") after the first frame.
    """
    tex.build_mipmaps()
    apply_sampler(tex, spec)


def create_texture(ctx, spec: TextureSpec, size: tuple[int, int], samples: int | None = None):
    """Create the moderngl texture(s) for a rendered texture.

    Returns
    -------
    (texture, resolved)
        ``texture`` is drawn into; ``resolved`` is the single-sampled copy
        sampled by shaders (the same object when not multisampled).

    Raises
    ------
    RenderError
        A format the driver refuses, a size above :func:`max_texture_size`,
        or more samples than it supports.
    """
    if spec.is_cube:
        check_size(ctx, spec, size)
        return create_cube_target(ctx, spec, size)
    samples = spec.samples if samples is None else samples
    if samples > ctx.max_samples:
        raise RenderError(f"texture '{spec.name}' asks for {samples} samples; this OpenGL supports at most "
                          f"{ctx.max_samples}", node=spec.origin or spec.name)
    check_size(ctx, spec, size)

    def make(n: int) -> moderngl.Texture:
        if spec.is_depth:
            tex = ctx.depth_texture(size, samples=n)
            if spec.format != "depth24":
                _respecify_depth(ctx, tex, spec.format, size, n)
            if not n:
                # Shaders read depth as a plain sampler2D (docs/generated-glsl.md) unless
                # the texture asks for a compare function (apply_sampler below sets it).
                tex.compare_func = ""
        else:
            tex = ctx.texture(size, spec.channels, samples=n, dtype=_color_dtype(spec.format))
        if not n:
            if spec.mipmaps and not spec.is_depth:
                # Allocate every level before the texture is attached: a framebuffer made on a
                # texture whose chain the first glGenerateMipmap only then allocates stops
                # reaching level 0 on Mesa, so later frames would read the first one.
                tex.build_mipmaps()
            apply_sampler(tex, spec)
        return tex

    try:
        texture = make(samples)
        resolved = make(0) if samples else texture
    except moderngl.Error as exc:
        raise RenderError(f"texture '{spec.name}' ({spec.format}, {size[0]}x{size[1]}) cannot be created: {exc}",
                          node=spec.origin or spec.name) from None
    return texture, resolved


def make_framebuffer(ctx, colors, depth: GpuTarget | None, where: str,
                     color_masks=None, depth_mask: bool = True, scissor=None) -> moderngl.Framebuffer:
    """A framebuffer over the given colour targets and depth(-stencil) target, with its masks set.

    The viewport, scissor, colour masks and depth write mask are stored on
    the framebuffer, so ``use()`` applies them (see :mod:`renderer.state`).

    Raises
    ------
    RenderError
        No attachment at all, or a framebuffer the driver reports incomplete.
    """
    color_textures = [c.texture for c in colors]
    depth_texture = depth.texture if depth is not None else None
    if not color_textures and depth_texture is None:
        raise RenderError(f"pass '{where}' writes no colour and no depth: it has nothing to draw into", node=where)
    try:
        fbo = ctx.framebuffer(color_attachments=color_textures, depth_attachment=depth_texture)
    except moderngl.Error as exc:
        raise RenderError(f"pass '{where}': initializing framebuffer failed: {exc}", node=where) from None
    if depth is not None and depth.stencil:
        gl = G.GL.get()
        fbo.use()
        target = G.TEXTURE_2D_MULTISAMPLE if depth.texture.samples else G.TEXTURE_2D
        gl.glFramebufferTexture2D(G.FRAMEBUFFER, G.STENCIL_ATTACHMENT, target, depth.texture.glo, 0)
        # The new framebuffer stays bound, through moderngl, so its idea of the binding holds.
        status = gl.glCheckFramebufferStatus(G.FRAMEBUFFER)
        if status != G.FRAMEBUFFER_COMPLETE:
            release_framebuffer(ctx, fbo)
            raise RenderError(f"pass '{where}': initializing framebuffer failed: the depth-stencil attachment "
                              f"leaves it incomplete (status 0x{status:04X})", node=where)
    if color_masks is not None and color_textures:
        masks = [tuple(bool(x) for x in m) for m in color_masks]
        fbo.color_mask = masks[0] if len(masks) == 1 else masks
    fbo.depth_mask = bool(depth_mask and depth_texture is not None)
    fbo.scissor = scissor
    return fbo


_PARKING: dict[int, moderngl.Framebuffer] = {}


def park_framebuffer(ctx) -> None:
    """Bind the default framebuffer through moderngl.

    moderngl remembers the framebuffer it bound last and binds it again after
    some calls (creating a framebuffer, reading pixels); if that one was
    released, the rebind is a GL error. Parking first avoids it.
    """
    if ctx.screen is not None:
        ctx.screen.use()
        return
    fbo = _PARKING.get(id(ctx))
    if fbo is None or fbo.ctx is not ctx:
        fbo = _PARKING[id(ctx)] = ctx.detect_framebuffer(0)
    fbo.use()


def release_framebuffer(ctx, fbo: moderngl.Framebuffer) -> None:
    """Release a framebuffer, parking moderngl's binding first when it is the bound one."""
    if getattr(ctx, "fbo", None) is fbo:
        park_framebuffer(ctx)
    fbo.release()


def resolve(source: moderngl.Framebuffer, dest: moderngl.Framebuffer, size, depth: bool, stencil: bool) -> None:
    """Blit a multisampled framebuffer into its single-sampled copy."""
    gl = G.GL.get()
    mask = G.DEPTH_BUFFER_BIT if depth else G.COLOR_BUFFER_BIT
    if stencil:
        mask |= G.STENCIL_BUFFER_BIT
    gl.glDisable(G.SCISSOR_TEST)   # blits obey the scissor test
    gl.glBindFramebuffer(G.READ_FRAMEBUFFER, source.glo)
    gl.glBindFramebuffer(G.DRAW_FRAMEBUFFER, dest.glo)
    gl.glBlitFramebuffer(0, 0, size[0], size[1], 0, 0, size[0], size[1], mask, G.NEAREST)
    # Bind through moderngl again so that its record of the bound framebuffer is true.
    dest.use()


# ---------------------------------------------------------------- planning

def texture_users(effect: Effect) -> tuple[dict[str, TextureSpec], dict[str, list[int]], dict[str, list[int]]]:
    """Every texture the passes touch, with the indices of the passes that write and read each.

    ``effect.textures`` gives the authoritative spec of a name; textures no
    pass touches are left out (nothing allocates them).

    Raises
    ------
    RenderError
        Two different specs under one texture name.
    """
    specs: dict[str, TextureSpec] = {}
    writers: dict[str, list[int]] = {}
    readers: dict[str, list[int]] = {}

    def note(spec: TextureSpec, index: int, table: dict) -> None:
        known = specs.get(spec.name)
        if known is None:
            specs[spec.name] = effect.textures.get(spec.name, spec)
        elif _shape(known) != _shape(spec):
            raise RenderError(f"texture '{spec.name}' is described twice with different formats, sizes or "
                              f"samples ({known.format} vs {spec.format})", node=spec.origin or spec.name)
        table.setdefault(spec.name, []).append(index)

    for i, p in enumerate(effect.passes):
        for o in p.outputs:
            note(o.texture, i, writers)
        if p.depth is not None:
            note(p.depth, i, writers)
        for inp in p.inputs:
            note(inp.texture, i, readers)
    return specs, writers, readers


def _shape(spec: TextureSpec) -> tuple:
    return (spec.format, spec.size, spec.samples, spec.image, spec.data)


def _first_writer_clears(p: Pass, name: str) -> bool:
    state = p.state
    if state.scissor is not None:
        return False
    if p.depth is not None and p.depth.name == name:
        if state.clear.depth is None or not state.depth_write:
            return False
        if p.depth.has_stencil and (state.clear.stencil is None or
                                    (state.stencil is not None and state.stencil.write_mask & 0xFF != 0xFF)):
            return False
        return True
    for o in p.outputs:
        if o.texture.name == name:
            return state.clear.color is not None and o.blend is None and all(o.color_mask)
    return False


def plan_aliases(items: list[tuple[str, tuple, int, int]]) -> dict[str, int]:
    """Give each ``(name, key, first, last)`` a slot; equal keys with disjoint intervals share one.

    Intervals are inclusive pass indices; two that touch (one ends where the
    other starts) overlap, since that pass would read one and write the other.

    Examples
    --------
    >>> plan_aliases([("a", "k", 0, 1), ("b", "k", 2, 3), ("c", "k", 1, 2)])
    {'a': 0, 'c': 1, 'b': 0}
    """
    slots: list[tuple[tuple, int]] = []      # (key, last index used)
    plan: dict[str, int] = {}
    for name, key, first, last in sorted(items, key=lambda x: (x[2], x[3], x[0])):
        for s, (skey, slast) in enumerate(slots):
            if skey == key and slast < first:
                slots[s] = (key, last)
                plan[name] = s
                break
        else:
            plan[name] = len(slots)
            slots.append((key, last))
    return plan


def _image_bytes(tex) -> int:
    faces = 6 if isinstance(tex, moderngl.TextureCube) else 1
    return faces * tex.size[0] * tex.size[1] * tex.components * int(tex.dtype[1])


class Targets:
    """The GPU textures of an effect's rendered and image textures.

    Parameters
    ----------
    ctx : moderngl.Context
    effect : Effect
    viewport : (int, int)
        The renderer's size; relative texture sizes resolve against it.
    aliasing : bool
        Share GPU textures between transient textures whose lifetimes do not overlap.
    base_dir : path, optional
        Folder that relative image paths are resolved against.
    """

    def __init__(self, ctx, effect: Effect, viewport: tuple[int, int], aliasing: bool = True, base_dir=None):
        self.ctx = ctx
        self.aliasing = aliasing
        self.base_dir = base_dir
        self.images: dict[str, moderngl.Texture] = {}
        self._image_keys: dict[str, tuple] = {}
        self.by_name: dict[str, GpuTarget] = {}
        self.targets: list[GpuTarget] = []
        self.specs: dict[str, TextureSpec] = {}
        self.unaliased_bytes = 0
        self.allocate(effect, viewport)

    # -- allocation ------------------------------------------------------------------
    def allocate(self, effect: Effect, viewport: tuple[int, int]) -> None:
        """(Re)allocate for ``effect`` at ``viewport``, reusing GPU textures whose shape is unchanged."""
        self.effect = effect
        self.viewport = viewport
        specs, writers, readers = texture_users(effect)
        rendered = {n: s for n, s in specs.items() if not s.loaded}
        self._load_images({n: s for n, s in specs.items() if s.loaded})
        for name in rendered:
            if name not in writers:
                raise RenderError(f"texture '{name}' is read but no pass writes it and it has no image file",
                                  node=rendered[name].origin or name)
        private = {}
        for i, p in enumerate(effect.passes):
            if pass_needs_private_depth(p):
                spec = private_depth_spec(p, i)
                private[spec.name] = spec
                writers[spec.name] = [i]
        all_specs = {**rendered, **private}
        transient_names = set(effect.lifetimes) if effect.lifetimes else set(rendered)
        items = []
        for name, spec in all_specs.items():
            size = spec.size.resolve(viewport)
            key = (spec.format, size, spec.samples, spec.sampler_key)
            w, r = writers.get(name, []), readers.get(name, [])
            first, last = min(w), max(w + r)
            aliasable = self.aliasing and (name in private or (
                name in transient_names and name != effect.screen and not spec.keep
                and not any(i < first for i in r)
                and _first_writer_clears(effect.passes[first], name)))
            if not aliasable:
                key = key + (name,)       # a key of its own: never shared
            items.append((name, key, first, last, size, spec))
        for _, _, _, _, size, spec in items:
            check_size(self.ctx, spec, size)   # all of them before the first allocation
        plan = plan_aliases([(n, k, f, l) for n, k, f, l, _, _ in items])
        # Reuse GPU textures from the previous allocation where the shape matches.
        old = {}
        for target in self.targets:
            old.setdefault(target.key[:_SHAPE_KEY], []).append(target)
        slots: dict[int, GpuTarget] = {}
        self.by_name = {}
        self.unaliased_bytes = 0
        for name, key, _, _, size, spec in sorted(items, key=lambda x: plan[x[0]]):
            self.unaliased_bytes += texture_bytes(spec, size)
            slot = plan[name]
            target = slots.get(slot)
            if target is None:
                reuse = old.get(key[:_SHAPE_KEY])
                if reuse:
                    target = reuse.pop()
                    target.key, target.names = key, []
                else:
                    texture, resolved = create_texture(self.ctx, spec, size)
                    target = GpuTarget(key, size, texture, resolved, spec.has_stencil, texture_bytes(spec, size))
                slots[slot] = target
            target.names.append(name)
            self.by_name[name] = target
        for leftovers in old.values():
            for target in leftovers:
                target.release()
        self.targets = list(slots.values())
        self.specs = all_specs

    def _load_images(self, specs: dict[str, TextureSpec]) -> None:
        keep = {}
        for name, spec in specs.items():
            if spec.data is not None:
                key = ("data", spec.data, spec.format, spec.size, spec.sampler_key)
                if self._image_keys.get(name) == key:
                    keep[name] = self.images.pop(name)
                else:
                    keep[name] = upload_data_texture(self.ctx, spec)
                    self._image_keys[name] = key
                continue
            if spec.is_cube:
                key = ("cube", spec.faces, spec.image, spec.size, spec.sampler_key, spec.srgb)
                keep[name] = self.images.pop(name) if self._image_keys.get(name) == key else \
                    load_cube(self.ctx, spec, self.base_dir)
                self._image_keys[name] = key
                continue
            path = Path(spec.image)
            if not path.is_absolute() and self.base_dir is not None:
                path = Path(self.base_dir) / path
            key = (str(path), spec.sampler_key, spec.srgb)
            if self._image_keys.get(name) == key:
                keep[name] = self.images.pop(name)
                continue
            try:
                pixels = load_image(path)
            except RenderError as exc:
                raise RenderError(f"image node '{spec.origin or name}': {exc.message}",
                                  node=spec.origin or name) from None
            keep[name] = upload_texture(self.ctx, pixels, mipmaps=spec.mipmaps, filter=spec.filter,
                                        wrap=spec.wrap if spec.wrap != "border" else "clamp", srgb=spec.srgb)
            apply_sampler(keep[name], spec)
            self._image_keys[name] = key
        for name, tex in self.images.items():
            tex.release()
            self._image_keys.pop(name, None)
        self.images = keep

    # -- access ----------------------------------------------------------------------
    def target(self, name: str) -> GpuTarget:
        """The GPU target a rendered texture lives in."""
        try:
            return self.by_name[name]
        except KeyError:
            raise RenderError(f"texture '{name}' is not a texture of this effect") from None

    def sampled(self, name: str) -> moderngl.Texture:
        """The texture shaders read for ``name`` (resolved copy, or the image)."""
        if name in self.images:
            return self.images[name]
        return self.target(name).resolved

    def private_depth(self, index: int) -> GpuTarget | None:
        """The private depth buffer of pass ``index``, if it has one."""
        return self.by_name.get(PRIVATE_DEPTH.format(index=index))

    def memory_report(self) -> dict:
        """Bytes of the rendered textures with aliasing and without, and how many GPU textures hold them."""
        return {"bytes_aliased": sum(t.bytes for t in self.targets),
                "bytes_unaliased": self.unaliased_bytes,
                "textures": len(self.by_name),
                "gpu_textures": len(self.targets),
                "bytes_images": sum(_image_bytes(t) for t in self.images.values())}

    def release(self) -> None:
        for target in self.targets:
            target.release()
        for tex in self.images.values():
            tex.release()
        self.targets, self.by_name, self.images, self._image_keys = [], {}, {}, {}

