"""The editor's look: fonts, the window theme, and colours for node categories and pin types.

Themes are Dear PyGui items; they are made once per context and shared by
every node and pin that uses them (binding a shared theme costs nothing per
frame, a theme per node would). Only the editor imports this module.
"""

from __future__ import annotations

from pathlib import Path

import dearpygui.dearpygui as dpg

# Title-bar colours per node category (the palette uses the same ones).
CATEGORY_COLORS: dict[str, tuple[int, int, int]] = {
    "passes": (46, 98, 168),
    "textures": (32, 128, 116),
    "values": (156, 108, 30),
    "outputs": (124, 66, 150),
    "scene": (62, 124, 60),
    "effects": (166, 62, 108),
    "groups": (92, 92, 118),
}
OTHER_CATEGORY = (88, 88, 96)
ERROR_TITLE = (196, 40, 40)
FOCUS_OUTLINE = (255, 200, 60)

# Pin colours per pin type: structural kinds first, then GLSL value types by family.
PIN_COLORS: dict[str, tuple[int, int, int]] = {
    "scene": (110, 200, 100),
    "camera": (230, 230, 120),
    "light": (255, 210, 90),
    "texture": (70, 200, 190),
    "target": (240, 120, 90),
    "output": (200, 130, 240),
    "pass": (150, 170, 255),
    "function": (240, 170, 70),
    "varying": (240, 110, 170),
    "uniform": (250, 200, 120),
    "any": (200, 200, 200),
    "float": (140, 210, 255),
    "int": (120, 230, 160),
    "uint": (120, 230, 160),
    "bool": (230, 120, 120),
    "vec2": (110, 170, 255),
    "vec3": (90, 130, 255),
    "vec4": (150, 110, 255),
    "mat": (255, 150, 210),
    "sampler2D": (70, 200, 190),
    "void": (110, 110, 110),
}

TEXT = (222, 224, 230)
TEXT_DIM = (150, 154, 166)
TEXT_ERROR = (255, 110, 100)
TEXT_WARNING = (240, 200, 90)
TEXT_OK = (130, 210, 130)

_FONT_DIRS = (Path("/usr/share/fonts/truetype/dejavu"), Path("/usr/share/fonts/TTF"),
              Path("/usr/share/fonts/dejavu"), Path("/Library/Fonts"), Path("C:/Windows/Fonts"))


def pin_color(pin_type: str) -> tuple[int, int, int]:
    """The colour of a pin of GLSL or structural type ``pin_type``."""
    base = pin_type.split("[", 1)[0]
    if base in PIN_COLORS:
        return PIN_COLORS[base]
    if base.startswith(("mat", "dmat")):
        return PIN_COLORS["mat"]
    if base[:1] in "iub" and base[1:] in PIN_COLORS:
        return PIN_COLORS[base[1:]]
    return PIN_COLORS["any"]


def category_color(category: str) -> tuple[int, int, int]:
    """The title-bar colour of node category ``category``."""
    return CATEGORY_COLORS.get(category, OTHER_CATEGORY)


def _lighter(c, amount=28):
    return tuple(min(255, v + amount) for v in c)


class Theme:
    """Fonts and shared theme items of one Dear PyGui context.

    Create it after ``dpg.create_context()``; :meth:`node` and :meth:`pin`
    hand out cached theme ids.
    """

    def __init__(self, font_size: int = 15):
        self.font = None
        self.font_path = None  # the UI font's file: the canvas loads it at other sizes to zoom
        self.font_size = font_size
        self.mono = None
        self._nodes: dict[tuple[str, str], int] = {}
        self._pins: dict[tuple[int, int, int], int] = {}
        self._load_fonts(font_size)
        self.main = self._main_theme()
        self.error_text = self._text_theme(TEXT_ERROR)
        self.dim_text = self._text_theme(TEXT_DIM)
        self.code = self._code_theme()

    # ---- fonts -----------------------------------------------------------
    def _load_fonts(self, size: int) -> None:
        sans = _find_font(("DejaVuSans.ttf", "Arial.ttf", "arial.ttf"))
        mono = _find_font(("DejaVuSansMono.ttf", "Menlo.ttc", "consola.ttf"))
        with dpg.font_registry():
            if sans:
                self.font = _add_font(sans, size)
                self.font_path = sans
            if mono:
                self.mono = _add_font(mono, size - 1)
        if self.font is not None:
            dpg.bind_font(self.font)

    # ---- themes ----------------------------------------------------------
    def _main_theme(self) -> int:
        with dpg.theme() as theme:
            with dpg.theme_component(dpg.mvAll):
                c = dpg.add_theme_color
                s = dpg.add_theme_style
                c(dpg.mvThemeCol_WindowBg, (24, 26, 31))
                c(dpg.mvThemeCol_ChildBg, (28, 30, 36))
                c(dpg.mvThemeCol_PopupBg, (34, 36, 43))
                c(dpg.mvThemeCol_MenuBarBg, (34, 36, 43))
                c(dpg.mvThemeCol_Border, (52, 55, 66))
                c(dpg.mvThemeCol_FrameBg, (40, 43, 52))
                c(dpg.mvThemeCol_FrameBgHovered, (52, 56, 68))
                c(dpg.mvThemeCol_FrameBgActive, (60, 66, 82))
                c(dpg.mvThemeCol_TitleBg, (30, 32, 38))
                c(dpg.mvThemeCol_TitleBgActive, (38, 42, 52))
                c(dpg.mvThemeCol_Button, (48, 52, 64))
                c(dpg.mvThemeCol_ButtonHovered, (66, 96, 150))
                c(dpg.mvThemeCol_ButtonActive, (74, 110, 176))
                c(dpg.mvThemeCol_Header, (48, 56, 72))
                c(dpg.mvThemeCol_HeaderHovered, (60, 84, 124))
                c(dpg.mvThemeCol_HeaderActive, (70, 98, 146))
                c(dpg.mvThemeCol_Tab, (36, 40, 50))
                c(dpg.mvThemeCol_TabHovered, (66, 96, 150))
                c(dpg.mvThemeCol_TabSelected, (54, 78, 120))
                c(dpg.mvThemeCol_Separator, (52, 55, 66))
                c(dpg.mvThemeCol_Text, TEXT)
                c(dpg.mvThemeCol_TextDisabled, TEXT_DIM)
                c(dpg.mvThemeCol_CheckMark, (120, 170, 255))
                c(dpg.mvThemeCol_SliderGrab, (90, 130, 210))
                c(dpg.mvThemeCol_ScrollbarBg, (24, 26, 31))
                c(dpg.mvThemeCol_DragDropTarget, (255, 200, 60))
                s(dpg.mvStyleVar_WindowPadding, 8, 8)
                s(dpg.mvStyleVar_FramePadding, 6, 4)
                s(dpg.mvStyleVar_ItemSpacing, 8, 5)
                s(dpg.mvStyleVar_FrameRounding, 4)
                s(dpg.mvStyleVar_ChildRounding, 4)
                s(dpg.mvStyleVar_GrabRounding, 4)
                s(dpg.mvStyleVar_PopupRounding, 4)
                s(dpg.mvStyleVar_TabRounding, 4)
                s(dpg.mvStyleVar_WindowBorderSize, 0)
                s(dpg.mvStyleVar_ChildBorderSize, 1)
                s(dpg.mvStyleVar_ScrollbarSize, 12)
                n = dpg.mvThemeCat_Nodes
                c(dpg.mvNodeCol_GridBackground, (30, 32, 38), category=n)
                c(dpg.mvNodeCol_GridLine, (44, 47, 56), category=n)
                c(dpg.mvNodeCol_NodeBackground, (46, 49, 58), category=n)
                c(dpg.mvNodeCol_NodeBackgroundHovered, (52, 56, 66), category=n)
                c(dpg.mvNodeCol_NodeBackgroundSelected, (62, 72, 96), category=n)
                c(dpg.mvNodeCol_NodeOutline, (90, 94, 108), category=n)
                c(dpg.mvNodeCol_Link, (160, 170, 196), category=n)
                c(dpg.mvNodeCol_LinkHovered, (230, 230, 240), category=n)
                c(dpg.mvNodeCol_LinkSelected, (255, 200, 60), category=n)
                c(dpg.mvNodeCol_BoxSelector, (90, 130, 210, 50), category=n)
                c(dpg.mvNodeCol_BoxSelectorOutline, (90, 130, 210), category=n)
                s(dpg.mvNodeStyleVar_NodeCornerRounding, 5, category=n)
                s(dpg.mvNodeStyleVar_NodePadding, 8, 5, category=n)
                s(dpg.mvNodeStyleVar_LinkThickness, 2.5, category=n)
                s(dpg.mvNodeStyleVar_PinCircleRadius, 4.5, category=n)
                s(dpg.mvNodeStyleVar_PinQuadSideLength, 8, category=n)
                s(dpg.mvNodeStyleVar_PinOffset, 1, category=n)
                s(dpg.mvNodeStyleVar_GridSpacing, 28, category=n)
        dpg.bind_theme(theme)
        return theme

    def _text_theme(self, color) -> int:
        with dpg.theme() as theme:
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_color(dpg.mvThemeCol_Text, color)
        return theme

    def _code_theme(self) -> int:
        with dpg.theme() as theme:
            with dpg.theme_component(dpg.mvAll):
                dpg.add_theme_color(dpg.mvThemeCol_FrameBg, (20, 22, 27))
                dpg.add_theme_color(dpg.mvThemeCol_Text, (214, 222, 206))
        return theme

    def node(self, category: str, state: str = "normal") -> int:
        """The shared title-bar theme for ``category``; ``state`` is normal, error or focus."""
        key = (category, state)
        if key not in self._nodes:
            base = ERROR_TITLE if state == "error" else category_color(category)
            with dpg.theme() as theme:
                with dpg.theme_component(dpg.mvNode):
                    n = dpg.mvThemeCat_Nodes
                    dpg.add_theme_color(dpg.mvNodeCol_TitleBar, base, category=n)
                    dpg.add_theme_color(dpg.mvNodeCol_TitleBarHovered, _lighter(base), category=n)
                    dpg.add_theme_color(dpg.mvNodeCol_TitleBarSelected, _lighter(base, 48), category=n)
                    if state == "error":
                        dpg.add_theme_color(dpg.mvNodeCol_NodeOutline, ERROR_TITLE, category=n)
                    if state == "focus":
                        dpg.add_theme_color(dpg.mvNodeCol_NodeOutline, FOCUS_OUTLINE, category=n)
                        dpg.add_theme_style(dpg.mvNodeStyleVar_NodeBorderThickness, 3, category=n)
            self._nodes[key] = theme
        return self._nodes[key]

    def pin(self, pin_type: str) -> int:
        """The shared pin theme for pins of type ``pin_type``."""
        color = pin_color(pin_type)
        if color not in self._pins:
            with dpg.theme() as theme:
                with dpg.theme_component(dpg.mvNodeAttribute):
                    n = dpg.mvThemeCat_Nodes
                    dpg.add_theme_color(dpg.mvNodeCol_Pin, color, category=n)
                    dpg.add_theme_color(dpg.mvNodeCol_PinHovered, _lighter(color, 60), category=n)
            self._pins[color] = theme
        return self._pins[color]

    def category_button(self, category: str) -> int:
        """A palette button theme tinted with the category's colour."""
        key = (category, "button")
        if key not in self._nodes:
            base = category_color(category)
            with dpg.theme() as theme:
                with dpg.theme_component(dpg.mvButton):
                    dpg.add_theme_color(dpg.mvThemeCol_Button, tuple(int(v * 0.55) for v in base))
                    dpg.add_theme_color(dpg.mvThemeCol_ButtonHovered, base)
                    dpg.add_theme_color(dpg.mvThemeCol_ButtonActive, _lighter(base))
                    dpg.add_theme_style(dpg.mvStyleVar_ButtonTextAlign, 0.0, 0.5)
            self._nodes[key] = theme
        return self._nodes[key]


def _find_font(names) -> Path | None:
    for folder in _FONT_DIRS:
        for name in names:
            p = folder / name
            if p.is_file():
                return p
    return None


def _add_font(path: Path, size: int) -> int:
    # Dear PyGui 2 loads the glyph ranges it meets by itself
    return dpg.add_font(str(path), size)
