"""``python -m taichi_sph validate [CASE...] [--resolution N[,N...]] [--schemes S[,S...]]
[--no-wall-study]``.

Each case runs with the accurate scheme, whose tolerances are enforced, and with Mueller 2003,
whose figures are reported beside them (:data:`REPORTED`: the method description's pressure
term is half a pressure gradient, so its pressures and what they drive cannot meet them).
``report.json`` is written as each case and scheme finishes, so that a command stopped by
Ctrl-C or SIGTERM (exit 130) keeps every run it finished and says which one it stopped in.
"""

import argparse
import sys
import time
from pathlib import Path

from ..options import (
    EXIT_BAD_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_UNSTABLE,
    add_arch_option,
    add_set_option,
    fail,
)

CASES = {
    "hydrostatic": "40",
    "lobovsky_2014": "40,60,80",
    "martin_moyce": "40,80",
    "lock_exchange": "20,30,40",
    "salt_dissolve": "22",
}
"""Validation cases (each a scene in ``configs/``) and their default resolutions."""
CASE_SETTINGS = {"hydrostatic": ["simulation.duration=10.0"]}
"""Scene values a case sets before the command's own ``--set`` (the tank settles for 10 s)."""
ENFORCED = "delta_sph"
"""The scheme whose figures must meet the tolerances."""
REPORTED = {"muller2003": {"wall_model": "mirror"}}
"""Schemes reported beside it, at the finest resolution, with the settings of their own
validation (Mueller 2003: mirrored walls, full support and free slip; README: validation)."""


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="python -m taichi_sph validate",
        description="Run the validation cases, write a PNG plot per case and scheme and "
        "report.json, print a table, and exit 1 when an enforced tolerance is missed.",
    )
    p.add_argument(
        "cases",
        nargs="*",
        metavar="CASE",
        help=f"cases to run (default: all of {', '.join(CASES)})",
    )
    p.add_argument(
        "--resolution",
        metavar="N[,N...]",
        help="particles across the column width (martin_moyce), its height (lobovsky_2014) "
        "or the depth (hydrostatic); several for a convergence study (default: "
        + "; ".join(f"{k} {v}" for k, v in CASES.items())
        + ")",
    )
    p.add_argument(
        "--schemes",
        default=",".join([ENFORCED, *REPORTED]),
        metavar="S[,S...]",
        help=f"schemes to run (default: {ENFORCED}, enforced, and {', '.join(REPORTED)})",
    )
    p.add_argument(
        "--no-wall-study",
        action="store_true",
        help=f"run {ENFORCED} with its scene's wall model only, not also with its other wall "
        "models at the finest resolution (reported for information, about half of the whole "
        "command's time): the same verdict",
    )
    p.add_argument("--out", type=Path, default=Path("out") / "validate", metavar="DIR")
    add_arch_option(p)
    add_set_option(p, "override a scene value in every case (repeatable)")
    return p


def _resolutions(text: str) -> list[int]:
    try:
        values = [int(v) for v in text.split(",") if v.strip()]
    except ValueError:
        values = []
    if not values or min(values) < 2:
        raise ValueError("--resolution takes integers >= 2, e.g. 40 or 20,40,80")
    return values


def scheme_scene(case: str, scheme: str, overrides):
    """Case ``case``'s scene run by ``scheme``: as its file gives it for the scene's own
    scheme, else with that scheme's values from the file (``by_scheme``) and its own
    smoothing length and wall model (or those of :data:`REPORTED`)."""
    from ...scene.build import with_simulation
    from ...scene.loading import load_scene

    scene = load_scene(case, [*CASE_SETTINGS.get(case, []), *overrides])
    if scene.simulation.scheme == scheme:
        return scene
    scene = load_scene(case, [*CASE_SETTINGS.get(case, []), *overrides], scheme=scheme)
    return with_simulation(scene, **REPORTED[scheme]) if scheme in REPORTED else scene


def reported(result: dict, scheme: str) -> dict:
    """``result`` with every check for information, named after ``scheme``."""
    checks = [{**c, "name": f"{c['name']} [{scheme}]", "enforced": False} for c in result["checks"]]
    return {**result, "checks": checks}


def main(argv: list[str]) -> int:
    """Entry point of the ``validate`` command; returns the exit status."""
    from ...core.runtime import RuntimeSetupError, init
    from ...scene.errors import ConfigError
    from ..interrupts import StopRequest, StopSignalError
    from . import hydrostatic, lobovsky, lock_exchange, martin_moyce, report, salt_front

    args = parser().parse_args(argv)
    cases = args.cases or list(CASES)
    unknown = [c for c in cases if c not in CASES]
    if unknown:
        return fail(f"unknown validation case {unknown[0]!r}; cases are {', '.join(CASES)}")
    schemes = [s.strip() for s in args.schemes.split(",") if s.strip()]
    known = [ENFORCED, *REPORTED]
    if not schemes or any(s not in known for s in schemes):
        return fail(f"--schemes takes a list of {', '.join(known)}; got {args.schemes!r}")
    try:
        resolutions = {c: _resolutions(args.resolution or CASES[c]) for c in cases}
        scenes = {(c, s): scheme_scene(c, s, args.overrides) for c in cases for s in schemes}
    except (ConfigError, ValueError) as exc:
        return fail(str(exc))
    try:
        init(args.arch, "f32")
    except RuntimeSetupError as exc:
        return fail(str(exc))
    runners = {
        "martin_moyce": martin_moyce.run_case,
        "hydrostatic": hydrostatic.run_case,
        "lobovsky_2014": lobovsky.run_case,
        "lock_exchange": lock_exchange.run_case,
        "salt_dissolve": salt_front.run_case,
    }
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        return fail(f"cannot write to {args.out}: {exc.strerror or exc}")
    results = []
    start = time.perf_counter()
    runs = [(case, scheme) for case in cases for scheme in schemes]
    with StopRequest(raising=True) as stop:
        try:
            for case, scheme in runs:
                enforced = scheme == ENFORCED
                levels = resolutions[case] if enforced else [max(resolutions[case])]
                print(
                    f"validate: {case} with {scheme} at {', '.join(map(str, levels))} ...",
                    flush=True,
                )
                scene = scenes[case, scheme]
                study = enforced and not args.no_wall_study
                result = runners[case](scene, levels, compare_walls=study)
                result["scheme"] = scheme
                if not enforced:
                    result = reported(result, scheme)
                report.plot(result, args.out / f"{case}_{scheme}.png")
                results.append(result)
                report.write_report(results, args.out / "report.json")
        except StopSignalError:
            stop.raising = False  # a second signal now only waits for the report
            report.write_report(results, args.out / "report.json")
            if results:
                print(report.table(results))
            case, scheme = runs[min(len(results), len(runs) - 1)]
            print(
                f"validate: {stop.reason} during {case} with {scheme}; "
                f"{args.out / 'report.json'} holds the {len(results)} of {len(runs)} case runs "
                "finished",
                file=sys.stderr,
            )
            return EXIT_INTERRUPTED
    print(report.table(results))
    print(
        f"wrote {args.out / 'report.json'} and a plot per case and scheme in "
        f"{time.perf_counter() - start:.0f} s",
        file=sys.stderr,
    )
    if report.failed(results):
        return EXIT_UNSTABLE
    return EXIT_OK if results else EXIT_BAD_INPUT
