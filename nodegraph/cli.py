"""The ``passgraph`` command line: compile, validate, render, combine, edit, demo.

Each command is a function taking the parsed arguments and returning the
exit status: 0 when all is well, 1 for problems in the input (printed as
``FILE: node 'ID' (TYPE): error: MESSAGE``, one a line, on stderr), 2 for
wrong usage (argparse's own status). Bad input never prints a traceback: every
:class:`codegen.diagnostics.PassgraphError` becomes diagnostics and every
``OSError`` on a file one line naming it (:mod:`nodegraph.cli_report`).
``validate`` lives in :mod:`nodegraph.validation` and ``render --scene``'s
model placement in :mod:`nodegraph.scene_file`; this module holds the
parser, the other commands and the dispatch.

``compile`` and ``validate`` need no OpenGL: the renderer (moderngl), the
effect combiner and the editor (Dear PyGui) are imported inside the commands
that use them, never at the top of this module.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from pathlib import Path

from codegen import glslang
from codegen.diagnostics import Diagnostic, PassgraphError
from codegen.targets import TARGETS, get_target, target_names
from nodegraph import limits
from nodegraph.cli_report import load_and_compile, os_error, report
from nodegraph.examples import example_path
from nodegraph.scene_file import drop_models, show_scene_file
from nodegraph.validation import cmd_validate, merge_passes

DEFAULT_EXAMPLE = "shadow_mapping"


# ---------------------------------------------------------------------------
# the shaders and the plan written into a folder

def _write_outputs(out_dir: Path, sources, plan) -> list[Path]:
    """Write every pass's shaders, then ``plan.json`` and its scene files (:func:`nodegraph.plan.write_plan`)."""
    from nodegraph.plan import write_plan

    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for s in sources:
        for suffix, stage in (("vert", s.vertex), ("frag", s.fragment)):
            path = out_dir / f"{s.name}.{suffix}"
            path.write_text(stage.text, encoding="utf-8")
            written.append(path)
    return written + write_plan(out_dir, plan)


def _print_sources(sources, header: str) -> None:
    print(f"// {header}")
    for s in sources:
        for suffix, stage in (("vert", s.vertex), ("frag", s.fragment)):
            print(f"// ===== {s.name}.{suffix} =====")
            text = stage.text
            print(text, end="" if text.endswith("\n") else "\n")


# ---------------------------------------------------------------------------
# commands

def _spirv_target() -> str:
    """The target ``--spirv`` implies: the first whose record compiles to SPIR-V (``vulkan``)."""
    return next(t.name for t in TARGETS if t.spirv)


def _write_spirv(out_dir: Path, sources, target: str) -> tuple[list[Path], list[Diagnostic]]:
    """``PASS.vert.spv`` and ``PASS.frag.spv`` beside the sources, by ``glslangValidator -V``."""
    written, problems = [], []
    for s in sources:
        in_pass = []
        for suffix, stage in (("vert", s.vertex), ("frag", s.fragment)):
            path = out_dir / f"{s.name}.{suffix}.spv"
            found = glslang.write_spirv(stage, target, path)
            in_pass += found
            if not any(d.severity == "error" for d in found):
                written.append(path)
        problems.append((s.name, in_pass))
    return written, merge_passes(problems)


def cmd_compile(args) -> int:
    """``passgraph compile GRAPH [-o DIR] [--glsl T] [--spirv]``.

    ``--spirv`` (with ``-o``) also compiles every shader to SPIR-V with
    ``glslangValidator -V``; it implies ``--glsl vulkan`` (main() refuses it
    with a target that is not compiled to SPIR-V).
    """
    spirv = getattr(args, "spirv", False)
    if spirv and not glslang.available():
        print(f"passgraph: error: --spirv needs {glslang.EXECUTABLE} to write SPIR-V; install Debian's "
              f"glslang-tools", file=sys.stderr)
        return 1
    glsl = args.glsl or (_spirv_target() if spirv else None)
    doc, result, status = load_and_compile(args.graph, glsl)
    if result is None:
        return status
    status = report(args.graph, result.diagnostics, doc)
    if status:
        return status
    target = glsl or result.effect.glsl
    culled_passes = list((result.schedule.culled if result.schedule else ()) or result.effect.culled)
    if args.output:
        from nodegraph.plan import build_plan  # loads the scenes (no OpenGL): only when a plan is written

        try:
            plan = build_plan(result.effect, result.sources, culled_passes, None, target, directory=args.output)
            written = _write_outputs(Path(args.output), result.sources, plan)
            if spirv:
                modules, problems = _write_spirv(Path(args.output), result.sources, target)
                written += modules
                if report(args.graph, problems, doc):
                    return 1
        except PassgraphError as exc:
            return report(args.graph, exc.diagnostics, doc)
        except OSError as exc:
            return os_error(exc)
        culled = f", culled: {', '.join(culled_passes)}" if culled_passes else ""
        print(f"{args.graph}: {len(result.sources)} passes{culled}; wrote {len(written)} files to {args.output}")
    else:
        culled = f"; culled: {', '.join(culled_passes)}" if culled_passes else ""
        order = ", ".join(p.name for p in result.effect.passes)
        _print_sources(result.sources, f"{args.graph}: GLSL {target}, passes in order: {order}{culled}")
    return 0


def _graph_or_default(graph: str | None) -> str:
    return str(example_path(DEFAULT_EXAMPLE)) if graph is None else graph


def _load_effects(graphs, glsl):
    """Compile every graph for combining: (effects, paths, the first graph's settings), or an exit status."""
    effects, paths, settings = [], [], None
    for path in graphs:
        doc, result, status = load_and_compile(path, glsl)
        if result is None:
            return status
        if report(path, result.diagnostics, doc):
            return 1
        if glsl is None and effects and result.effect.glsl != effects[0].glsl:
            print(f"{path}: error: its settings.glsl is {result.effect.glsl} but {paths[0]}'s is "
                  f"{effects[0].glsl}; choose the target of the combination with --glsl", file=sys.stderr)
            return 1
        effects.append(result.effect)
        paths.append(path)
        if settings is None:
            settings = doc.settings   # the first graph's, like the size rendered at
    return effects, paths, settings


def _report_lost(label: str, effect, allow_partial: bool) -> bool:
    """Print the effects a combination no longer shows; True when that should stop the command."""
    for line in effect.lost:
        print(f"{label}: {'warning' if allow_partial else 'error'}: {line}", file=sys.stderr)
    if effect.lost and not allow_partial:
        print(f"{label}: the combination would lose an effect; --allow-partial keeps going", file=sys.stderr)
        return True
    return False


def _render_combined(args) -> int:
    """``passgraph render A.json B.json ...``: the effects combined on the fly, then rendered."""
    loaded = _load_effects(args.graphs, None)
    if isinstance(loaded, int):
        return loaded
    effects, paths, settings = loaded
    label = " + ".join(paths)
    output = Path(args.output) if args.output else Path("out") / ("+".join(Path(p).stem for p in paths) + ".png")
    try:
        from codegen.combine import combine_effects

        effect, _ = combine_effects(effects)
        if _report_lost(label, effect, args.allow_partial):
            return 1
        size = args.size or tuple(effect.size)
        if report(label, limits.effect_problems(effect, size, settings)):
            return 1
        import renderer  # moderngl: only when an image is asked for

        output.parent.mkdir(parents=True, exist_ok=True)
        timings = renderer.render_png(effect, output, size=size, frames=args.frames, time=args.time,
                                      profile=args.profile, base_dir=Path(paths[0]).resolve().parent)
    except PassgraphError as exc:
        return report(label, exc.diagnostics)
    except OSError as exc:
        return os_error(exc)
    if args.profile:
        print(renderer.format_profile(timings))
    print(f"{label}: {len(effects)} effects, {sum(len(e.passes) for e in effects)} passes combined into "
          f"{len(effect.passes)}")
    print(f"wrote {output}")
    return 0


def cmd_render(args) -> int:
    """``passgraph render [GRAPH...] [-o out.png] [--size WxH] [--scene FILE] [--frames N] [--time T] [--profile]``.

    With several graphs their effects are combined first, in the order
    given, as ``passgraph combine`` does (status 1 when the combination
    loses an effect, unless ``--allow-partial``).
    """
    if len(args.graphs) > 1:
        if args.scene:
            print("passgraph: error: --scene works with one graph, not a combination", file=sys.stderr)
            return 2
        return _render_combined(args)
    args.graph = args.graphs[0] if args.graphs else None
    try:
        graph = _graph_or_default(args.graph)
    except PassgraphError as exc:
        return report("passgraph", exc.diagnostics)
    output = Path(args.output) if args.output else Path("out") / f"{Path(graph).stem}.png"
    adjust = (lambda doc: drop_models(doc, args.scene)) if args.scene else None
    # compiled for the target OpenGL draws (450 for vulkan): the renderer draws these sources as they are
    doc, result, status = load_and_compile(graph, None, adjust, draw=True)
    if result is None:
        return status
    if report(graph, result.diagnostics, doc):
        return 1
    effect = result.effect
    size = args.size or tuple(effect.size)
    if args.scene:
        try:
            # the viewer cameras are fitted to the model in the frame drawn, of this size
            effect = show_scene_file(effect, args.scene, doc.settings.get("allow_outside_paths") is True,
                                     args.scene_scale, aspect=size[0] / size[1])
        except PassgraphError as exc:
            return report(graph, exc.diagnostics, doc)
    # compile checked the graph's own size; --size may ask for more
    if report(graph, limits.effect_problems(effect, size, doc.settings), doc):
        return 1
    try:
        import renderer  # moderngl: only this command and demo need it

        output.parent.mkdir(parents=True, exist_ok=True)
        # returns the timings table that renderer.format_profile prints
        timings = renderer.render_png(effect, output, size=size, frames=args.frames, time=args.time,
                                      profile=args.profile, base_dir=Path(graph).resolve().parent,
                                      sources=result.sources)
    except PassgraphError as exc:
        return report(graph, exc.diagnostics, doc)
    except OSError as exc:
        return os_error(exc)
    if args.profile:
        print(renderer.format_profile(timings))
    print(f"wrote {output}")
    return 0


def cmd_combine(args) -> int:
    """``passgraph combine GRAPH GRAPH... [-o DIR] [--render PNG] [--size WxH] [--glsl T]``.

    Compiles every graph, combines their effects in the order given
    (:func:`codegen.combine.combine_effects`) and prints the merge log: one
    line for every pair of passes tried, merged or kept apart with the
    condition that failed, then a line for each function or output that a
    higher priority replaced, then the passes of the combination. ``-o DIR``
    writes the combined shaders and ``plan.json`` as ``compile`` does (the
    plan also holds the merge log); ``--render`` draws the combination
    headless into a PNG.

    Every graph is loaded and checked before anything is printed; a graph
    with problems stops the command with status 1, and so do graphs written
    for different GLSL targets when ``--glsl`` does not choose one.
    """
    loaded = _load_effects(args.graphs, args.glsl)
    if isinstance(loaded, int):
        return loaded
    effects, paths, settings = loaded
    label = " + ".join(paths)
    target = args.glsl or effects[0].glsl

    try:
        from codegen.combine import combine_effects, format_log

        effect, log = combine_effects(effects)
        print(format_log(log))
        for entry in log:
            for decision in entry.replaced:
                print(decision.format())
        own_culled = {n for e in effects for n in e.culled}
        for name in effect.culled:
            if name not in own_culled:
                print(f"culled '{name}': nothing shown depends on it")
        if _report_lost(label, effect, args.allow_partial):
            return 1
        before = sum(len(e.passes) for e in effects)
        print(f"{label}: {len(effects)} effects, {before} passes combined into {len(effect.passes)}: "
              f"{', '.join(p.name for p in effect.passes)}")
        from codegen.glsl import generate_effect
        from codegen.targets import drawn_target

        sources = None
        if args.output:
            from nodegraph.plan import build_plan

            sources = generate_effect(effect, target=target)
            plan = build_plan(effect, sources, target=target, directory=args.output, combined_from=paths,
                              merge_log=log)
            written = _write_outputs(Path(args.output), sources, plan)
            print(f"wrote {len(written)} files to {args.output}")
        if args.render:
            size = args.size or tuple(effect.size)
            if report(label, limits.effect_problems(effect, size, settings)):
                return 1
            import renderer  # moderngl: only when an image is asked for

            # the shaders written above when OpenGL draws them, else those of the target drawn in
            # their place: generated once here, so the renderer generates nothing
            drawn = drawn_target(target)
            if sources is None or drawn != target:
                sources = generate_effect(effect, target=drawn)
            out = Path(args.render)
            out.parent.mkdir(parents=True, exist_ok=True)
            renderer.render_png(dataclasses.replace(effect, glsl=target), out,
                                size=size, frames=1, time=0.0, profile=False,
                                base_dir=Path(paths[0]).resolve().parent, sources=sources)
            print(f"wrote {out}")
    except PassgraphError as exc:
        return report(label, exc.diagnostics)
    except OSError as exc:
        return os_error(exc)
    return 0


def cmd_edit(args) -> int:
    """``passgraph edit [GRAPH]``: the Dear PyGui editor."""
    if args.graph is not None and not Path(args.graph).is_file():
        print(f"{args.graph}: error: no such file", file=sys.stderr)
        return 1
    try:
        from nodegraph.editor.app import run

        status = run(args.graph)
    except PassgraphError as exc:
        return report(args.graph or "passgraph", exc.diagnostics)
    except OSError as exc:
        return os_error(exc)
    return int(status or 0)


def cmd_demo(args) -> int:
    """``passgraph demo``: the editor on the shadow-mapping example, or a PNG of it without a display."""
    try:
        graph = str(example_path(DEFAULT_EXAMPLE))
    except PassgraphError as exc:
        return report("passgraph", exc.diagnostics)
    if os.environ.get("DISPLAY"):
        return cmd_edit(argparse.Namespace(graph=graph))
    print("no display: rendering the example instead of opening the editor")
    return cmd_render(argparse.Namespace(graphs=[graph], output=str(Path("out") / f"{DEFAULT_EXAMPLE}.png"),
                                         size=None, scene=None, frames=1, time=0.0, profile=False))


# ---------------------------------------------------------------------------
# arguments

def _size_arg(text: str) -> tuple[int, int]:
    try:
        w, h = text.lower().split("x")
        size = (int(w), int(h))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must be WIDTHxHEIGHT, like 800x600, got {text!r}") from None
    if min(size) < 1 or max(size) > limits.MAX_TEXTURE_SIZE:
        raise argparse.ArgumentTypeError(f"size must be from 1x1 to {limits.MAX_TEXTURE_SIZE}x"
                                         f"{limits.MAX_TEXTURE_SIZE}, got {text!r}")
    return size


def _positive(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        n = 0
    if n < 1:
        raise argparse.ArgumentTypeError(f"expects a whole number of at least 1, got {text!r}")
    return n


def _scene_scale(text: str) -> float | None:
    """``fit`` (None: fitted to the built-in objects) or a positive scale factor."""
    if text.strip().lower() == "fit":
        return None
    try:
        value = float(text)
    except ValueError:
        value = 0.0
    if not (0.0 < value < float("inf")):
        raise argparse.ArgumentTypeError(f"expects 'fit' or a positive number, got {text!r}")
    return value


def _seconds(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expects a time in seconds, got {text!r}") from None


def _version() -> str:
    """``passgraph X.Y.Z``: the installed distribution's version, else the checkout's pyproject.toml's."""
    from importlib import metadata

    try:
        return f"passgraph {metadata.version('passgraph')}"
    except metadata.PackageNotFoundError:  # run from a checkout that was never installed
        pass
    import tomllib

    try:
        with open(Path(__file__).resolve().parents[1] / "pyproject.toml", "rb") as fh:
            return f"passgraph {tomllib.load(fh)['project']['version']}"
    except (OSError, tomllib.TOMLDecodeError, KeyError):
        return "passgraph (version unknown: not installed)"


def make_parser() -> argparse.ArgumentParser:
    """The argument parser of ``passgraph`` (exposed for the docs and tests)."""
    parser = argparse.ArgumentParser(
        prog="passgraph",
        description="Multi-pass rendering effects as node graphs: compile them to GLSL, check, render, combine, edit.")
    parser.add_argument("--version", action="version", version=_version())
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser("compile", help="GLSL per pass + plan.json (no OpenGL needed)",
                       description="Write PASS.vert and PASS.frag for each live pass and plan.json into DIR, "
                                   "or print the shaders when no DIR is given.")
    p.add_argument("graph", metavar="GRAPH")
    p.add_argument("-o", "--output", metavar="DIR", help="folder to write the shaders and plan.json into")
    p.add_argument("--glsl", choices=target_names(), help="GLSL target (default: the graph's settings.glsl)")
    p.add_argument("--spirv", action="store_true",
                   help=f"also write PASS.vert.spv and PASS.frag.spv with glslangValidator -V (needs -o; "
                        f"implies --glsl {_spirv_target()})")
    p.set_defaults(func=cmd_compile)

    p = sub.add_parser("validate", help="file format, graph checks and code generation; exit 1 on problems")
    p.add_argument("graphs", metavar="GRAPH", nargs="+")
    p.add_argument("--glsl", choices=target_names(),
                   help="GLSL target to generate and check for (default: each graph's settings.glsl)")
    p.add_argument("--no-glslang", action="store_true",
                   help="do not compile the generated shaders with glslangValidator")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("render", help="render a graph to a PNG (headless OpenGL)")
    p.add_argument("graphs", metavar="GRAPH", nargs="*",
                   help=f"default: examples/{DEFAULT_EXAMPLE}.json; several are combined in the order given")
    p.add_argument("-o", "--output", metavar="PNG", help="image to write (default: out/GRAPH.png)")
    p.add_argument("--size", type=_size_arg, metavar="WxH", help="image size (default: the graph's settings.size)")
    p.add_argument("--scene", metavar="FILE",
                   help="a model file (OBJ, glTF/GLB, PLY, STL, OFF) to show on the built-in ground instead of "
                        "the graph's scene; the viewer camera is moved to frame it")
    p.add_argument("--scene-scale", type=_scene_scale, default=None, metavar="fit|S",
                   help="size of the --scene model: 'fit' (default) scales it to the built-in objects' extent, "
                        "a number scales its own size by that factor (1: as it is)")
    p.add_argument("--frames", type=_positive, default=1, metavar="N", help="frames to render before saving (default 1)")
    p.add_argument("--time", type=_seconds, default=0.0, metavar="T", help="value of the 'time' uniform in seconds")
    p.add_argument("--profile", action="store_true", help="print the GPU time of each pass")
    p.add_argument("--allow-partial", action="store_true",
                   help="with several graphs: render even when the combination loses an effect")
    p.set_defaults(func=cmd_render)

    p = sub.add_parser("combine", help="merge several effects into one and print the merge log")
    p.add_argument("graphs", metavar="GRAPH", nargs="+")
    p.add_argument("-o", "--output", metavar="DIR", help="write the combined shaders and plan.json here")
    p.add_argument("--render", metavar="PNG", help="render the combined effect to this image (headless OpenGL)")
    p.add_argument("--size", type=_size_arg, metavar="WxH", help="size of the rendered image (default: the first graph's settings.size)")
    p.add_argument("--glsl", choices=target_names(), help="GLSL target (default: the graphs' settings.glsl, which must agree)")
    p.add_argument("--allow-partial", action="store_true",
                   help="keep going when an effect no longer reaches the screen (status 0, a warning)")
    p.set_defaults(func=cmd_combine)

    p = sub.add_parser("edit", help="the node editor")
    p.add_argument("graph", metavar="GRAPH", nargs="?")
    p.set_defaults(func=cmd_edit)

    p = sub.add_parser("demo", help="the editor on the shadow-mapping example (a PNG of it without a display)")
    p.set_defaults(func=cmd_demo)
    return parser


def main(argv=None) -> int:
    """Run ``passgraph`` with ``argv`` (default: the process's arguments); return the exit status."""
    parser = make_parser()
    try:
        args = parser.parse_args(argv)
        if args.command == "combine" and len(args.graphs) < 2:
            parser.error("combine needs at least two graphs")
        if args.command == "compile" and args.spirv:
            if not args.output:
                parser.error("--spirv writes files: give the folder with -o DIR")
            if args.glsl is not None and not get_target(args.glsl).spirv:
                parser.error(f"--spirv needs a SPIR-V target: use --glsl {_spirv_target()} "
                             f"(or leave --glsl out), not {args.glsl}")
    except SystemExit as exc:  # usage errors (2) and --help (0) end here, not in the caller
        return exc.code if isinstance(exc.code, int) else 2
    try:
        return args.func(args)
    except KeyboardInterrupt:  # Ctrl+C ends the command quietly, with the shell's status for it
        print("passgraph: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
