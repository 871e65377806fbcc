"""Command line: ``python -m taichi_sph SCENE [options]`` and ``python -m taichi_sph list``."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import __version__
from .runtime import ARCHES

EXIT_OK, EXIT_UNSTABLE, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130

DESCRIPTION = """\
Run a 2D SPH scene headless and write an MP4 of it, with the resolved configuration
(config.json) and a run manifest (manifest.json) beside it.

commands:
  python -m taichi_sph SCENE [options]   run a built-in scene (by name) or a scene TOML file
  python -m taichi_sph list              list the built-in scenes
  python -m taichi_sph validate [CASE]   compare with experiment and analytic solutions
  python -m taichi_sph bench             particle-steps per second by particle count
"""


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m taichi_sph",
        description=DESCRIPTION,
        formatter_class=argparse.RawDescriptionHelpFormatter,
        epilog="exit status: 0 done, 1 the run went unstable, 2 bad input, 130 interrupted",
    )
    p.add_argument("scene", help="built-in scene name (see 'list') or path to a scene .toml")
    p.add_argument(
        "--out", type=Path, default=None, metavar="DIR", help="output folder (default: ./out/SCENE)"
    )
    p.add_argument(
        "--arch",
        choices=ARCH_CHOICES,
        default="cpu",
        help="Taichi backend; gpu falls back to the CPU when no GPU is found (default: cpu)",
    )
    length = p.add_mutually_exclusive_group()
    length.add_argument(
        "--duration",
        type=float,
        metavar="SECONDS",
        help="simulated time (overrides simulation.duration)",
    )
    length.add_argument("--frames", type=int, metavar="N", help="number of video frames")
    add_set_option(p, "override a config value (repeatable)")
    p.add_argument("--seed", type=int, help="seed of the initial jitter (simulation.seed)")
    p.add_argument("--quiet", action="store_true", help="no progress bar or summary")
    p.add_argument("--list", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--version", action="version", version=f"taichi_sph {__version__}")
    return p


ARCH_CHOICES = list(ARCHES)


def add_set_option(p: argparse.ArgumentParser, help_text: str) -> None:
    """The repeatable ``--set SECTION.KEY=VALUE`` option, shared by every command."""
    p.add_argument(
        "--set",
        dest="overrides",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help=help_text,
    )


def list_scenes() -> int:
    """Print the built-in scenes with their one-line descriptions."""
    from .config_io import scene_descriptions

    rows = scene_descriptions()
    width = max((len(name) for name, _ in rows), default=0)
    for name, description in rows:
        print(f"{name:<{width}}  {description}")
    return EXIT_OK


def fail(message: str) -> int:
    """Print one error line and return the bad-input status."""
    print(f"error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    if argv and argv[0] == "list" or "--list" in argv:
        return list_scenes()
    if argv and argv[0] == "bench":
        from .bench import main as bench

        return bench(argv[1:])
    if argv and argv[0] == "validate":
        from .validation.command import main as validate

        return validate(argv[1:])
    args = _parser().parse_args(argv)
    from .config_io import load_scene
    from .errors import ConfigError
    from .runtime import RuntimeSetupError, init

    overrides = list(args.overrides)
    if args.duration is not None:
        overrides.append(f"simulation.duration={args.duration!r}")
    if args.seed is not None:
        overrides.append(f"simulation.seed={args.seed}")
    if args.frames is not None and args.frames < 1:
        return fail("--frames must be at least 1")
    try:
        scene = load_scene(args.scene, overrides)
    except ConfigError as exc:
        return fail(str(exc))
    try:
        init(args.arch, scene.simulation.precision, quiet=args.quiet)
    except RuntimeSetupError as exc:
        return fail(str(exc))
    from .run import COMPLETED, UNSTABLE, run_scene

    out = args.out if args.out is not None else Path("out") / scene.name
    try:
        report = run_scene(scene, out, frames=args.frames, quiet=args.quiet)
    except OSError as exc:
        return fail(f"cannot write to {out}: {exc.strerror or exc}")
    except ValueError as exc:
        return fail(f"{args.scene}: {exc}")
    if report.status == COMPLETED:
        if not args.quiet:
            print(
                f"wrote {report.video} ({report.frames} frames, {report.steps} steps, "
                f"{report.simulated_time:.2f} s simulated in {report.wall_time:.1f} s)"
            )
            if report.layering is not None:
                print(f"layers at the end: {report.layering.describe()}")
            if report.solute is not None:
                b = report.solute
                solid = (
                    f", {100 * b['solid_left']:.1f} % of the solid left"
                    if b["solid_left"] is not None
                    else ""
                )
                print(
                    f"solute: {b['final']:.6g} kg/m, {b['relative_change']:+.2e} relative "
                    f"change{solid}, largest concentration {b['max_concentration']:.3g}"
                )
        return EXIT_OK
    print(
        f"stopped: {report.reason}; wrote {report.video} ({report.frames} frames) and "
        f"{report.manifest}",
        file=sys.stderr,
    )
    return EXIT_UNSTABLE if report.status == UNSTABLE else EXIT_INTERRUPTED
