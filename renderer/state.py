"""The render-state cache: applies a pass's rendering context, issuing only what differs.

State is split in two by where OpenGL keeps it:

* per framebuffer in moderngl — viewport, scissor, colour masks and the
  depth write mask are stored on each pass's own ``moderngl.Framebuffer``
  and applied by ``Framebuffer.use()``;
* global — culling, depth test and function, stencil test, functions,
  operations and write masks, blending (enabled per colour attachment,
  factors and equations), multisampling. :class:`StateCache` owns these: it
  remembers what it last set and issues a GL call only for a value that
  changed. ``calls`` counts the calls it issued, so tests can prove it.

Anything else drawing into the same context (an editor's UI) changes this
state behind the cache's back, so the effect renderer calls :meth:`StateCache.invalidate`
at the start of every frame. No GUI here.
"""

from __future__ import annotations

from codegen.ir import Blend, RenderState
from renderer import gl as G
from renderer.errors import RenderError

_CULL = {"front": G.FRONT, "back": G.BACK, "both": G.FRONT_AND_BACK}


def _compare(name: str, what: str) -> int:
    try:
        return G.COMPARE[name]
    except KeyError:
        raise RenderError(f"{what} '{name}' is unknown; expected one of {', '.join(sorted(G.COMPARE))}") from None


def _stencil_op(name: str) -> int:
    try:
        return G.STENCIL_OPS[name]
    except KeyError:
        raise RenderError(f"stencil operation '{name}' is unknown; expected one of "
                          f"{', '.join(sorted(G.STENCIL_OPS))}") from None


def _blend_codes(blend: Blend) -> tuple[int, int, int]:
    try:
        return G.BLEND_FACTORS[blend.src], G.BLEND_FACTORS[blend.dst], G.BLEND_OPS[blend.op]
    except KeyError as exc:
        raise RenderError(f"blend setting {exc.args[0]!r} is unknown; factors are "
                          f"{', '.join(sorted(G.BLEND_FACTORS))}; operations "
                          f"{', '.join(sorted(G.BLEND_OPS))}") from None


class StateCache:
    """Global GL state of the renderer's passes, applied by difference.

    Parameters
    ----------
    gl : renderer.gl.GL, optional
        The function table (the process-wide one by default).
    """

    def __init__(self, gl: G.GL | None = None):
        self.gl = gl or G.GL.get()
        self.current: dict = {}
        self.calls = 0
        self._plans: dict[tuple, list] = {}
        self._per_buffer_blend = self.gl.glBlendFuncSeparatei is not None

    def invalidate(self) -> None:
        """Forget what was set: the next :meth:`apply` issues every value again."""
        self.current.clear()

    def _set(self, key, value, issue) -> None:
        if self.current.get(key, _UNSET) != value:
            issue(value)
            self.current[key] = value
            self.calls += 1

    def plan(self, state: RenderState, blends: tuple[Blend | None, ...] = (), where: str = "") -> list[tuple]:
        """The GL values that make ``state`` and the per-output ``blends`` current, for :meth:`apply_plan`.

        Worked out once per (state, blends) pair and kept; the renderer asks
        for each pass's plan when it builds the pass, so bad names are
        reported then and a frame only compares values.

        Parameters
        ----------
        state : RenderState
            Culling, depth, stencil and multisampling of the pass (viewport,
            scissor and masks live on its framebuffer).
        blends : tuple of Blend or None
            One per colour output, in attachment order.
        where : str
            The pass name, for error messages.

        Raises
        ------
        RenderError
            Unknown GL names, or outputs that blend differently on a driver
            without per-buffer blending (OpenGL < 4.0).
        """
        key = (state, blends)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = self._plan(state, blends, where)
        return plan

    def apply(self, state: RenderState, blends: tuple[Blend | None, ...] = (), where: str = "") -> None:
        """Make ``state`` and the per-output ``blends`` current (:meth:`plan`, then :meth:`apply_plan`).

        Raises
        ------
        RenderError
            As :meth:`plan`.
        """
        self.apply_plan(self.plan(state, blends, where))

    def apply_plan(self, plan: list[tuple]) -> None:
        """Issue the entries of a :meth:`plan` whose values differ from what is set."""
        current = self.current
        for name, value, issue in plan:
            if name is _DROP:
                for k in [k for k in current if isinstance(k, tuple) and k[0] in value]:
                    del current[k]
            elif name is _DROP_KEYS:
                # the per-buffer calls below leave the global blend values unknown
                current.pop("blend_func", None)
                current.pop("blend_eq", None)
            elif current.get(name, _UNSET) != value:
                issue(value)
                current[name] = value
                self.calls += 1

    def cull_plan(self, cull: str, where: str = "") -> list[tuple]:
        """The entries setting face culling alone (a model's own ``cull``), for :meth:`apply_plan`.

        Raises
        ------
        RenderError
            An unknown cull mode.
        """
        key = ("cull", cull)
        plan = self._plans.get(key)
        if plan is None:
            plan = self._plans[key] = self._cull(cull, where)
        return plan

    def _cull(self, cull: str, where: str) -> list[tuple]:
        gl = self.gl
        if cull == "none":
            return [(("enable", G.CULL_FACE), False, lambda v: gl.glDisable(G.CULL_FACE))]
        if cull in _CULL:
            return [(("enable", G.CULL_FACE), True, lambda v: gl.glEnable(G.CULL_FACE)),
                    ("cull_face", _CULL[cull], gl.glCullFace)]
        raise RenderError(f"pass '{where}': cull '{cull}' is unknown; expected none, back, front or both",
                          node=where)

    def _plan(self, state: RenderState, blends: tuple[Blend | None, ...], where: str) -> list[tuple]:
        """The (key, value, issue) entries that make up a pass's global state."""
        gl = self.gl
        plan: list[tuple] = []

        def cap(c: int, on: bool) -> None:
            plan.append((("enable", c), on, lambda v: (gl.glEnable if v else gl.glDisable)(c)))

        # Culling.
        plan += self._cull(state.cull, where)
        # Depth: OpenGL writes no depth while the test is off, so a pass that
        # writes without testing runs the test with "always".
        testing = state.depth_test or state.depth_write
        cap(G.DEPTH_TEST, testing)
        if testing:
            func = _compare(state.depth_func, f"pass '{where}': depth function") if state.depth_test \
                else G.COMPARE["always"]
            plan.append(("depth_func", func, gl.glDepthFunc))
        # Stencil.
        stencil = state.stencil
        cap(G.STENCIL_TEST, stencil is not None)
        if stencil is not None:
            func = _compare(stencil.func, f"pass '{where}': stencil function")
            front = tuple(_stencil_op(x) for x in (stencil.fail, stencil.depth_fail, stencil.depth_pass))
            back = tuple(_stencil_op(x) for x in stencil.back) if stencil.back is not None else front
            plan += [
                ("stencil_func", (func, stencil.ref, stencil.mask),
                 lambda v: gl.glStencilFuncSeparate(G.FRONT_AND_BACK, *v)),
                ("stencil_op_front", front, lambda v: gl.glStencilOpSeparate(G.FRONT, *v)),
                ("stencil_op_back", back, lambda v: gl.glStencilOpSeparate(G.BACK, *v)),
                ("stencil_write", stencil.write_mask, lambda v: gl.glStencilMaskSeparate(G.FRONT_AND_BACK, v)),
            ]
        # Multisampling only matters for multisampled targets; keep it on for them.
        cap(G.MULTISAMPLE, state.samples > 0)
        # Blending, per colour attachment.
        for i, blend in enumerate(blends):
            plan.append((("blend", i), blend is not None,
                         lambda v, i=i: (gl.glEnablei if v else gl.glDisablei)(G.BLEND, i)))
        used = [(i, _blend_codes(b)) for i, b in enumerate(blends) if b is not None]
        if not used:
            return plan
        if len({codes for _, codes in used}) == 1:
            src, dst, op = used[0][1]
            plan += [("blend_func", (src, dst), lambda v: gl.glBlendFuncSeparate(v[0], v[1], v[0], v[1])),
                     ("blend_eq", op, lambda v: gl.glBlendEquationSeparate(v, v)),
                     # per-buffer values set earlier no longer hold after the global call
                     (_DROP, ("blend_func_i", "blend_eq_i"), None)]
            return plan
        if not self._per_buffer_blend:
            raise RenderError(f"pass '{where}': its outputs blend in different ways, which needs OpenGL 4.0 "
                              f"(per-buffer blending); give them the same blend", node=where)
        plan.append((_DROP_KEYS, None, None))
        for i, (src, dst, op) in used:
            plan += [(("blend_func_i", i), (src, dst),
                      lambda v, i=i: gl.glBlendFuncSeparatei(i, v[0], v[1], v[0], v[1])),
                     (("blend_eq_i", i), op, lambda v, i=i: gl.glBlendEquationSeparatei(i, v, v))]
        return plan

    def clear(self, color=None, depth: float | None = None, stencil: int | None = None) -> None:
        """Clear the bound framebuffer's colour, depth and stencil buffers with one ``glClear``.

        Like every clear it honours the colour masks, the depth write mask,
        the stencil write mask and the scissor box. The clear values are
        cached like any other state.
        """
        mask = 0
        if color is not None:
            self._set("clear_color", tuple(color), lambda v: self.gl.glClearColor(*v))
            mask |= G.COLOR_BUFFER_BIT
        if depth is not None:
            self._set("clear_depth", depth, self.gl.glClearDepth)
            mask |= G.DEPTH_BUFFER_BIT
        if stencil is not None:
            self._set("clear_stencil", stencil, self.gl.glClearStencil)
            mask |= G.STENCIL_BUFFER_BIT
        if mask:
            # llvmpipe clears a whole framebuffer with glClear far faster than
            # attachment by attachment with glClearBuffer*.
            self.gl.glClear(mask)

    def stencil_write_mask(self, mask: int) -> None:
        """Set the stencil write mask alone (stencil clears honour it even with the test off)."""
        self._set("stencil_write", mask, lambda v: self.gl.glStencilMaskSeparate(G.FRONT_AND_BACK, v))

    def reset_defaults(self) -> None:
        """Put the global state back to OpenGL's defaults (for code sharing the context)."""
        gl = self.gl
        gl.glDisable(G.CULL_FACE)
        gl.glCullFace(G.BACK)
        gl.glDisable(G.DEPTH_TEST)
        gl.glDepthFunc(G.COMPARE["less"])
        gl.glDisable(G.STENCIL_TEST)
        gl.glStencilFuncSeparate(G.FRONT_AND_BACK, G.COMPARE["always"], 0, 0xFFFFFFFF)
        gl.glStencilOpSeparate(G.FRONT_AND_BACK, G.STENCIL_OPS["keep"], G.STENCIL_OPS["keep"], G.STENCIL_OPS["keep"])
        gl.glStencilMaskSeparate(G.FRONT_AND_BACK, 0xFFFFFFFF)
        gl.glDisable(G.BLEND)
        gl.glBlendFuncSeparate(1, 0, 1, 0)
        gl.glBlendEquationSeparate(G.BLEND_OPS["add"], G.BLEND_OPS["add"])
        gl.glEnable(G.MULTISAMPLE)
        self.invalidate()


_UNSET = object()
_DROP = object()        # plan entry: forget the per-buffer blend values
_DROP_KEYS = object()   # plan entry: forget the global blend values
