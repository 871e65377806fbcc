"""The Martin & Moyce (1952) dam break: surge front and residual height against experiment."""

import time

import numpy as np

from ...scene.build import build_system
from ...scene.schema import SceneConfig
from .checks import Check, advance, at_resolution, for_information, run_facts, run_resolutions
from .measure import column_height, surge_front
from .reference import MARTIN_MOYCE_ASPECT, MARTIN_MOYCE_N2, normalised_time, ritter_front

T_END = 3.5
"""Last normalised time simulated."""
SAMPLE_DT = 0.02
"""Interval between measurements, in normalised time."""
FIT_RANGE = (0.84, 3.33)
"""Normalised times over which the front is compared with the experiment."""
SLOPE_RANGE = (2.0, 3.2)
"""Normalised times over which the late front speed ``dZ/dT`` is fitted."""
RMS_LIMIT, SLOPE_LIMIT, CONVERGED_LIMIT = 0.12, 0.06, 0.02
"""Tolerances: RMS relative error in ``Z``, relative error in ``dZ/dT``, and the RMS relative
difference of ``Z`` between the two finest resolutions (converged)."""
WORST_REPORTED = 0.12
"""The worst relative error in ``Z``, reported against this."""


def simulate(scene: SceneConfig, resolution: int) -> dict:
    """Run the collapse at ``resolution`` particles across the column; the raw curves."""
    scene = at_resolution(scene, scene.column.width, resolution)
    system = build_system(scene)
    a, aspect = scene.column.width, scene.column.aspect
    g = float(np.hypot(*scene.simulation.gravity))
    spacing = scene.simulation.particle_spacing
    lower = scene.domain.lower
    dt = system.stable_step().dt
    t_of_T = 1.0 / float(normalised_time(1.0, a, aspect, g))
    steps_per_sample = max(1, int(round(SAMPLE_DT * t_of_T / dt)))
    samples = int(np.ceil(T_END / SAMPLE_DT))
    t, front, height = [], [], []
    start = time.perf_counter()
    status = "completed"
    for k in range(samples + 1):
        if k and advance(system, steps_per_sample, dt, t[-1]):
            status = "unstable"
            break
        x, counts = system.positions(), system.neighbour_counts()
        t.append(k * steps_per_sample * dt)
        front.append(surge_front(x, counts, spacing, lower))
        height.append(column_height(x, counts, spacing, lower))
    return {
        **run_facts(system, resolution, dt, (len(t) - 1) * steps_per_sample, start, status),
        "a": a,
        "aspect": aspect,
        "gravity": g,
        "h_over_dx": system.smoothing_length / spacing,
        "t": t,
        "front": front,
        "height": height,
    }


def evaluate(run: dict) -> dict:
    """Normalised curves and the figures of the comparison with the experiment."""
    T = normalised_time(run["t"], run["a"], run["aspect"], run["gravity"])
    Z = np.asarray(run["front"]) / run["a"]
    H = np.asarray(run["height"]) / run["a"]
    exp_T, exp_Z = MARTIN_MOYCE_N2[:, 0], MARTIN_MOYCE_N2[:, 1]
    sel = (exp_T >= FIT_RANGE[0]) & (exp_T <= FIT_RANGE[1]) & (exp_T <= T[-1])
    rel = (np.interp(exp_T[sel], T, Z) - exp_Z[sel]) / exp_Z[sel]
    rms = float(np.sqrt(np.mean(rel**2))) if rel.size else float("inf")
    worst = float(np.max(np.abs(rel))) if rel.size else float("inf")
    moving = T > 0  # Z = 1 at T = 0 by construction; the bound is strict afterwards
    ritter_excess = float(np.max(Z[moving] - ritter_front(T[moving])))
    late = (SLOPE_RANGE[0] <= T) & (SLOPE_RANGE[1] >= T)
    exp_late = (exp_T >= SLOPE_RANGE[0]) & (exp_T <= SLOPE_RANGE[1])
    sim_slope = float(np.polyfit(T[late], Z[late], 1)[0]) if late.sum() > 1 else float("nan")
    exp_slope = float(np.polyfit(exp_T[exp_late], exp_Z[exp_late], 1)[0])
    slope_error = abs(sim_slope - exp_slope) / exp_slope
    same_aspect = abs(run["aspect"] - MARTIN_MOYCE_ASPECT) < 1e-9
    complete = run["status"] == "completed"
    checks = [
        Check("front RMS relative error", rms, RMS_LIMIT, enforced=same_aspect),
        Check("front worst relative error", worst, WORST_REPORTED, enforced=False),
        Check("front speed dZ/dT relative error", slope_error, SLOPE_LIMIT, enforced=same_aspect),
        Check("front above Ritter's bound (max Z - (1 + 2T))", ritter_excess, 0.0),
        Check("run completed (1 = yes)", float(complete), 1.0, at_least=True),
    ]
    return {
        "T": T.tolist(),
        "Z": Z.tolist(),
        "H": H.tolist(),
        "rms": rms,
        "worst": worst,
        "slope": sim_slope,
        "experiment_slope": exp_slope,
        "ritter_excess": ritter_excess,
        "checks": [c.as_dict() for c in checks],
    }


def front_difference(a: dict, b: dict) -> float:
    """RMS relative difference of two runs' fronts at the experiment's times."""
    exp_T = MARTIN_MOYCE_N2[:, 0]
    T = exp_T[(exp_T >= FIT_RANGE[0]) & (exp_T <= min(FIT_RANGE[1], a["T"][-1], b["T"][-1]))]
    za, zb = np.interp(T, a["T"], a["Z"]), np.interp(T, b["T"], b["Z"])
    return float(np.sqrt(np.mean(((za - zb) / zb) ** 2))) if T.size else float("inf")


def run_case(scene: SceneConfig, resolutions: list[int], compare_walls: bool = True) -> dict:
    """All resolutions with the scene's wall model: tolerances are judged at the finest,
    convergence across them. The other wall models run at the finest resolution and are
    reported for information."""
    runs, others = run_resolutions(scene, resolutions, compare_walls, simulate, evaluate)
    finest = max(runs, key=lambda r: r["resolution"])
    checks = [Check(**{k: v for k, v in c.items() if k != "passed"}) for c in finest["checks"]]
    checks.append(
        Check("finest resolution (particles across a)", finest["resolution"], 40, at_least=True)
    )
    if len(runs) > 1:
        coarse, fine = sorted(runs, key=lambda r: r["resolution"])[-2:]
        checks.append(
            Check(
                f"front Z, RMS relative difference {coarse['resolution']} vs "
                f"{fine['resolution']} across",
                front_difference(coarse, fine),
                CONVERGED_LIMIT,
            )
        )
    for run in others:
        checks += for_information(run, run["wall_model"], 3)
    return {
        "case": "martin_moyce",
        "runs": runs,
        "wall_models": others,
        "checks": [c.as_dict() for c in checks],
    }
