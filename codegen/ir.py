"""The pass IR: plain, frozen dataclasses describing an effect and its passes.

This is the contract between the graph layer (which builds it), the GLSL
generator and the effect combiner (which read and rewrite it) and the renderer
(which runs it). No OpenGL and no GUI here, and no behaviour beyond small
derived properties.

Every element records ``origin``, the id of the node it came from, so a
diagnostic, a generated line or a timing can point back at that node.

Conventions
-----------
* Names (``name`` fields) are GLSL identifiers, already checked by the graph
  layer against :data:`codegen.names.IDENTIFIER_PATTERN`.
* Stages are ``"vertex"``, ``"fragment"`` or ``"both"``.
* Vectors are tuples of floats.
* A pass refers to textures by value (:class:`TextureSpec`), so a pass is
  self-contained: the combiner can compare and merge passes of different
  effects without looking anything up.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from codegen.paths import ANYWHERE, PathPolicy
from codegen.targets import DEFAULT_TARGET

STAGES = ("vertex", "fragment", "both")
SEMANTICS = ("pre", "surface", "post")
ATTRIBUTES = ("position", "normal", "tangent", "texcoord", "color")

# format -> (channels, is_depth, has_stencil, is_float, bytes per texel)
TEXTURE_FORMATS: dict[str, tuple[int, bool, bool, bool, int]] = {
    "r8": (1, False, False, False, 1),
    "rg8": (2, False, False, False, 2),
    "rgb8": (3, False, False, False, 3),
    "rgba8": (4, False, False, False, 4),
    "r16f": (1, False, False, True, 2),
    "rg16f": (2, False, False, True, 4),
    "rgb16f": (3, False, False, True, 6),
    "rgba16f": (4, False, False, True, 8),
    "r32f": (1, False, False, True, 4),
    "rg32f": (2, False, False, True, 8),
    "rgb32f": (3, False, False, True, 12),
    "rgba32f": (4, False, False, True, 16),
    "depth16": (1, True, False, False, 2),
    "depth24": (1, True, False, False, 4),
    "depth32f": (1, True, False, True, 4),
    "depth24_stencil8": (1, True, True, False, 4),
}


@dataclass(frozen=True)
class Size:
    """A texture or viewport size: fixed pixels, or a scale of the viewport.

    ``Size(1024, 1024)`` is fixed; ``Size(scale=0.5)`` is half the viewport;
    ``Size()`` is the viewport itself.
    """

    width: int | None = None
    height: int | None = None
    scale: float = 1.0

    @property
    def relative(self) -> bool:
        return self.width is None

    def resolve(self, viewport: tuple[int, int]) -> tuple[int, int]:
        """Pixel size for a given viewport ``(width, height)``."""
        if self.width is not None and self.height is not None:
            return (self.width, self.height)
        return (max(1, round(viewport[0] * self.scale)), max(1, round(viewport[1] * self.scale)))


@dataclass(frozen=True)
class DataSource:
    """Where a data texture's texels come from (``codegen.data_textures`` makes them).

    ``kind`` is ``"noise"`` (``seed``, ``distribution`` ``"uniform"`` or
    ``"signed"``), ``"ssao_kernel"`` (``samples`` points, ``seed``) or
    ``"file"`` (``path``, absolute, of a ``.npy`` array).
    """

    kind: str
    seed: int = 0
    distribution: str = "uniform"
    samples: int = 0
    path: str | None = None


@dataclass(frozen=True)
class TextureSpec:
    """A texture: a render target written by passes, or an image file.

    ``kind`` is ``"color"``, ``"depth"`` or ``"depth_stencil"``. ``image``
    holds the path of an image file (absolute, resolved by the graph layer)
    for textures that are loaded instead of rendered. ``keep`` marks a
    texture whose writers must not be culled. ``semantic`` is the thesis's
    texture semantic (``"surface"`` for the final image, ``"shadow"``...).
    """

    name: str
    kind: str = "color"
    format: str = "rgba8"
    size: Size = Size()
    samples: int = 0
    semantic: str = ""
    filter: str = "linear"          # "linear" or "nearest": magnification, and minification when min_filter is "auto"
    wrap: str = "clamp"             # "clamp", "repeat", "mirror" or "border" (codegen.samplers.WRAPS)
    mipmaps: bool = False
    min_filter: str = "auto"        # codegen.samplers.MIN_FILTERS
    border_color: tuple = (0.0, 0.0, 0.0, 0.0)   # RGBA read outside [0, 1] with wrap "border"
    anisotropy: float = 1.0         # max anisotropy (1: none)
    compare: str = "none"           # depth textures: the compare function of a sampler2DShadow
    image: str | None = None
    data: DataSource | None = None  # texels made from data (noise, a kernel, a .npy file), not rendered
    shape: str = "2d"               # "2d", or "cube": six square faces read by direction (samplerCube)
    faces: tuple[str, ...] = ()     # a cube from six images, +x -x +y -y +z -z (absolute paths)
    srgb: bool = False
    keep: bool = False
    origin: str = ""

    @property
    def channels(self) -> int:
        return TEXTURE_FORMATS[self.format][0]

    @property
    def loaded(self) -> bool:
        """True for a texture no pass renders: an image file or data."""
        return self.image is not None or self.data is not None or bool(self.faces)

    @property
    def is_cube(self) -> bool:
        """True for a cube texture: six faces, written by a pass face by face, sampled by direction."""
        return self.shape == "cube"

    @property
    def sampler_key(self) -> tuple:
        """Every field of the sampler state: two textures sample alike when their keys are equal."""
        return (self.filter, self.wrap, self.mipmaps, self.min_filter, tuple(self.border_color), self.anisotropy,
                self.compare, self.shape)

    @property
    def is_depth(self) -> bool:
        return TEXTURE_FORMATS[self.format][1]

    @property
    def has_stencil(self) -> bool:
        return TEXTURE_FORMATS[self.format][2]

    @property
    def is_float(self) -> bool:
        return TEXTURE_FORMATS[self.format][3]

    @property
    def bytes_per_texel(self) -> int:
        return TEXTURE_FORMATS[self.format][4]


@dataclass(frozen=True)
class InputSpec:
    """A texture a pass samples, as a ``sampler2D`` named ``texture.name``."""

    texture: TextureSpec
    stage: str = "fragment"
    origin: str = ""


@dataclass(frozen=True)
class Blend:
    """Blending of an output into its target: ``src*sfactor OP dst*dfactor``.

    Factors are GL names in lower case without ``GL_``: ``"one"``, ``"zero"``,
    ``"src_alpha"``, ``"one_minus_src_alpha"``, ``"dst_color"``...
    ``op`` is ``"add"``, ``"subtract"``, ``"reverse_subtract"``, ``"min"``
    or ``"max"``.
    """

    src: str = "one"
    dst: str = "one"
    op: str = "add"


@dataclass(frozen=True)
class OutputSpec:
    """A colour target of a pass and the code that writes it.

    ``code`` is one or more GLSL statements whose last one assigns the
    output variable, which the generator declares with the texture's name
    (``color_buffer = vec4(shading(), 1.0);``). Its ``layout(location = N)``
    and colour attachment are its index in ``Pass.outputs``.
    """

    texture: TextureSpec
    code: str
    blend: Blend | None = None
    color_mask: tuple[bool, bool, bool, bool] = (True, True, True, True)
    priority: int = 0
    origin: str = ""


@dataclass(frozen=True)
class UniformSource:
    """Where the renderer takes a uniform's value from each frame.

    ``node`` is a camera or light id of the effect (``Effect.cameras`` or
    ``Effect.lights``) and ``pin`` one of its value pins: cameras have
    ``view_projection``, ``view``, ``projection``, ``position``; lights
    ``position``, ``direction``.
    """

    node: str
    pin: str


@dataclass(frozen=True)
class UniformSpec:
    """A user uniform.

    ``type`` is the GLSL type without array size (``"float"``, ``"mat4"``);
    ``array`` is the array length (0 for a scalar). ``value`` is the static
    value flattened into a tuple of numbers (None: zeros), and ``source`` a
    per-frame source that overrides it. One instance is shared by both
    stages when ``stage == "both"``.
    """

    name: str
    type: str
    stage: str = "fragment"
    array: int = 0
    value: tuple | None = None
    source: UniformSource | None = None
    ui_range: tuple[float, float] | None = None
    origin: str = ""


@dataclass(frozen=True)
class VaryingSpec:
    """A value interpolated from the vertex to the fragment stage.

    ``vertex_code`` is a whole GLSL function ``TYPE tout_NAME() { ... }``;
    ``fragment_code`` an optional ``TYPE tin_NAME(TYPE v) { ... }``. In the
    fragment shader a global named ``name`` holds the (transformed) value.
    """

    name: str
    type: str
    vertex_code: str
    fragment_code: str = ""
    flat: bool = False
    origin: str = ""


@dataclass(frozen=True)
class Param:
    """A GLSL function parameter: ``qualifier type name``."""

    type: str
    name: str
    qualifier: str = ""             # "", "in", "out", "inout"

    def __init__(self, type: str, name: str, qualifier: str = "") -> None:
        # Written straight into the instance, not field by field through object.__setattr__ as the
        # generated __init__ of a frozen dataclass does: a compile reads one for every parameter it meets.
        d = self.__dict__
        d["type"], d["name"], d["qualifier"] = type, name, qualifier


@dataclass(frozen=True)
class FunctionSpec:
    """A user GLSL function: whole source plus its parsed signature.

    ``priority`` decides which of two same-name functions survives a merge
    of effects (the higher one); equal priority means the passes cannot merge.
    """

    name: str
    code: str
    return_type: str
    params: tuple[Param, ...] = ()
    stage: str = "fragment"
    priority: int = 0
    origin: str = ""

    def __init__(self, name: str, code: str, return_type: str, params: tuple[Param, ...] = (),
                 stage: str = "fragment", priority: int = 0, origin: str = "") -> None:
        # Written straight into the instance (see Param.__init__): one for every function a compile reads.
        d = self.__dict__
        d["name"], d["code"], d["return_type"], d["params"] = name, code, return_type, params
        d["stage"], d["priority"], d["origin"] = stage, priority, origin

    @property
    def prototype(self) -> str:
        # filter(None, ...) leaves out the empty words as a generator would, without a frame per parameter
        args = ", ".join(" ".join(filter(None, (p.qualifier, p.type, p.name))) for p in self.params)
        return f"{self.return_type} {self.name}({args});"


@dataclass(frozen=True)
class Stencil:
    """Stencil test and operations, GL names in lower case (``"always"``, ``"incr_wrap"``)."""

    func: str = "always"
    ref: int = 0
    mask: int = 0xFF
    fail: str = "keep"
    depth_fail: str = "keep"
    depth_pass: str = "keep"
    # per-face operations for z-fail shadow volumes: (fail, depth_fail, depth_pass)
    back: tuple[str, str, str] | None = None
    write_mask: int = 0xFF


@dataclass(frozen=True)
class Clear:
    """What a pass clears before drawing; ``color`` None keeps the colour."""

    color: tuple[float, float, float, float] | None = (0.0, 0.0, 0.0, 1.0)
    depth: float | None = 1.0
    stencil: int | None = 0


@dataclass(frozen=True)
class RenderState:
    """The rendering context of one pass (thesis 5.x), applied by difference.

    ``cull`` is ``"none"``, ``"back"``, ``"front"`` or ``"both"``.
    2D passes always have ``cull == "none"``, no depth test or write and no
    stencil. ``samples`` 0 means not multisampled.
    """

    cull: str = "back"
    depth_test: bool = True
    depth_write: bool = True
    depth_func: str = "less"
    stencil: Stencil | None = None
    scissor: tuple[int, int, int, int] | None = None
    samples: int = 0
    early_depth: bool = False
    clear: Clear = Clear()


@dataclass(frozen=True)
class LightSpec:
    """A light; ``direction`` points from the light into the scene, normalised.

    ``kind`` is ``"directional"``, ``"point"`` or ``"spot"``; ``attenuation``
    is (constant, linear, quadratic).
    """

    id: str
    kind: str = "point"
    position: tuple[float, float, float] = (0.0, 5.0, 0.0)
    direction: tuple[float, float, float] = (0.0, -1.0, 0.0)
    intensity: tuple[float, float, float] = (1.0, 1.0, 1.0)
    attenuation: tuple[float, float, float] = (1.0, 0.0, 0.0)
    cutoff_deg: float = 180.0
    exponent: float = 0.0
    enabled: bool = True


@dataclass(frozen=True)
class CameraSpec:
    """A camera. Two cameras with equal fields are the same camera.

    ``mode`` is ``"viewer"`` (driven by the user's mouse), ``"static"`` or
    ``"light"`` (made from ``light``: spot -> perspective with 2*cutoff,
    directional -> orthographic fitted to the scene, point -> perspective).
    ``fov_deg`` None for a light camera means "derive from the light".
    """

    id: str
    mode: str = "viewer"
    position: tuple[float, float, float] = (0.0, 1.5, 5.0)
    target: tuple[float, float, float] = (0.0, 0.0, 0.0)
    up: tuple[float, float, float] = (0.0, 1.0, 0.0)
    projection: str = "perspective"
    fov_deg: float | None = 60.0
    near: float = 0.01
    far: float = 100.0
    ortho_size: float | None = None
    light: str | None = None


@dataclass(frozen=True)
class ModelSpec:
    """One model of a scene: a file path (absolute) or ``builtin:NAME``.

    ``paths`` is where the files the model names (its MTL and textures,
    glTF buffers and images) may lie: the graph's policy for a graph's
    model, anywhere for an effect built by hand.

    Per-model parameters: ``name`` and ``tags`` let a pass draw a subset
    (``Pass.models``); ``uniforms`` holds ``(uniform name, numbers)`` pairs
    a pass declaring that uniform writes while drawing this model;
    ``material`` holds ``(field, value)`` pairs replacing the fields of every
    material of the model (``textures``: ``(kind, absolute image path)``
    pairs); ``cull`` replaces the pass's face culling for this model (None:
    the pass's); ``flip_normals`` turns its normals round.
    """

    source: str
    translate: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotate_deg: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: tuple[float, float, float] = (1.0, 1.0, 1.0)
    paths: PathPolicy = ANYWHERE
    name: str = ""
    tags: tuple[str, ...] = ()
    uniforms: tuple[tuple[str, tuple], ...] = ()
    material: tuple[tuple[str, object], ...] = ()
    cull: str | None = None
    flip_normals: bool = False


@dataclass(frozen=True)
class SceneSpec:
    """A scene: models and the ids of its lights (the lights are in ``Effect.lights``)."""

    id: str
    models: tuple[ModelSpec, ...] = ()
    lights: tuple[str, ...] = ()


@dataclass(frozen=True)
class Pass:
    """One rendering pass.

    ``kind`` is ``"2d"`` (a full-screen triangle) or ``"3d"`` (draws
    ``scene`` through ``camera``). ``lights`` is how many lights the pass
    uses (0: no lights block). ``space`` is the space lights and geometry
    varyings are given in (``"world"`` or ``"view"``). ``attributes`` lists
    the standard vertex attributes the pass interpolates (3D only).
    ``depth`` is the depth(-stencil) target; None on a 3D pass with depth
    testing means "the renderer adds a private depth buffer".
    ``after`` names passes this one must follow (kept for planning only).
    ``models`` are the indices of the scene's models a 3D pass draws
    (None: all of them).
    """

    name: str
    kind: str = "3d"
    semantics: str = "surface"
    state: RenderState = RenderState()
    camera: CameraSpec | None = None
    scene: SceneSpec | None = None
    lights: int = 0
    materials: bool = False
    attributes: tuple[str, ...] = ()
    space: str = "world"
    inputs: tuple[InputSpec, ...] = ()
    outputs: tuple[OutputSpec, ...] = ()
    depth: TextureSpec | None = None
    uniforms: tuple[UniformSpec, ...] = ()
    varyings: tuple[VaryingSpec, ...] = ()
    functions: tuple[FunctionSpec, ...] = ()
    mergeable: bool = True
    after: tuple[str, ...] = ()
    origin: str = ""
    models: tuple[int, ...] | None = None

    @property
    def viewport(self) -> Size:
        """The pass's viewport: the size of its first target (all must agree)."""
        if self.outputs:
            return self.outputs[0].texture.size
        if self.depth is not None:
            return self.depth.size
        return Size()


@dataclass(frozen=True)
class Effect:
    """A named, ordered sequence of passes and what they share.

    ``textures`` holds every texture by name; ``screen`` is the name of the
    texture shown on screen (or saved). ``lifetimes`` maps a transient
    texture's name to the (first, last) indices into ``passes`` of its
    writers and readers. ``culled`` names the passes that were dropped
    because nothing shown depends on them.
    """

    name: str
    passes: tuple[Pass, ...] = ()
    textures: dict[str, TextureSpec] = field(default_factory=dict)
    screen: str | None = None
    cameras: dict[str, CameraSpec] = field(default_factory=dict)
    lights: dict[str, LightSpec] = field(default_factory=dict)
    scenes: dict[str, SceneSpec] = field(default_factory=dict)
    lifetimes: dict[str, tuple[int, int]] = field(default_factory=dict)
    culled: tuple[str, ...] = ()
    size: tuple[int, int] = (800, 600)
    #: combining's diagnostics of effects that no longer reach the screen (empty alone)
    lost: tuple[str, ...] = ()
    glsl: str = DEFAULT_TARGET
    description: str = ""
