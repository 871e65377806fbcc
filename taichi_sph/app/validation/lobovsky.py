"""Lobovsky et al. (2014), H = 300 mm: the pressure at sensor S2 on the far wall against the
experiment's 2.5-97.5 % band (:func:`~taichi_sph.app.validation.reference.lobovsky_s2`).

With ``T = t sqrt(g / H)`` and ``P = p / (rho0 g H)``, the figures compared are those of the
issue that set the case: the impact time (``P`` first above :data:`IMPACT_LEVEL`), the mean of
``P`` over :data:`PLATEAU_RANGE` (against the band's own means there), the time of the second
peak (the largest ``P`` over :data:`SECOND_PEAK_RANGE`), and the fraction of the samples over
:data:`BAND_RANGE` inside the band. The first peak is reported. The experiment's figures are
those of its median as it stands, the issue's (impact 2.46, second peak 6.12); the
simulation's second peak is located on its curve smoothed by a running mean
:data:`SMOOTHING` wide, since a single sample of a 2D impact is noise.
Every sensor of the scene is recorded (S1-S4 in the built-in scene).

The plateau and the second peak are also compared with a converged 2D computation of the same
geometry (:func:`~taichi_sph.app.validation.reference.two_d_s2`, 400 particles across ``H``):
what a 2D model of the flow must reach, the plateau within :data:`TWO_D_LIMIT` and the second
peak's time (its largest sample there) within :data:`SECOND_PEAK_LIMIT`. 2D computations put the
plateau about 50 % above the experiment's (0.88 against 0.59) and the second peak later (6.43
against 6.12): the experiment's bore is 3D and turbulent.
"""

import time

import numpy as np

from ...core.probes import Probe, ProbeSampler
from ...scene.build import build_system
from ...scene.schema import SceneConfig
from .checks import Check, at_resolution, for_information, run_resolutions
from .reference import lobovsky_s2, two_d_s2

SENSOR = "S2"
"""The sensor compared with the experiment."""
IMPACT_LEVEL = 0.2
PLATEAU_RANGE = (3.5, 5.5)
SECOND_PEAK_RANGE = (5.5, 7.0)
FIRST_PEAK_RANGE = (2.3, 3.2)
BAND_RANGE = (2.5, 7.0)
SMOOTHING = 0.1
"""Width in ``T`` of the running mean that locates the second peak."""
IMPACT_LIMIT, SECOND_PEAK_LIMIT, BAND_FRACTION = 0.08, 0.25, 0.6
"""Tolerances: impact time and second-peak time (in ``T``), samples inside the band."""
TWO_D_LIMIT = 0.1
"""Largest relative difference of the plateau from the 2D computation's (whose own two curves
lie 3-7 % apart)."""
ENERGY_LIMIT = 0.005
"""Largest rise of kinetic plus potential energy above its running minimum, as a fraction of
the initial potential energy (above the floor)."""
ENERGY_EVERY = 20
"""Steps between energy samples."""
ENERGY_NAMES = ("energy rise",)
"""The start of the energy checks' names, reported for the coarser resolutions too."""
REPORTED_CHECKS = 6
"""The checks reported for the coarser resolutions and the other wall models: impact, plateau
(against the band and the 2D computation), second peak (against the experiment and the 2D
computation)."""


def column_height(scene: SceneConfig) -> float:
    """``H`` (m): the height of the first liquid's first box."""
    shape = scene.liquids[0].shapes[0]
    return float(shape.upper[1] - shape.lower[1])


def simulate(scene: SceneConfig, resolution: int) -> dict:
    """Run the dam break at ``resolution`` particles across ``H``; every sensor's ``P(T)``."""
    H = column_height(scene)
    scene = at_resolution(scene, H, resolution)
    system = build_system(scene)
    probes = [Probe(p.name, tuple(p.position), p.quantity, p.size) for p in scene.probes]
    sim = scene.simulation
    sampler = ProbeSampler(
        probes,
        system.scheme,
        scene.domain.lower,
        scene.domain.upper,
        sim.particle_spacing,
        system.obstacles,
    )
    g = float(np.hypot(*sim.gravity))
    rho0 = scene.liquids[0].reference_density
    dt = system.stable_step().dt
    steps = int(np.ceil(sim.duration / dt))
    system.compute_density()
    samples = [system.read.probes(sampler)]
    floor = scene.domain.lower[1]
    weight = system.total_mass() * g * floor  # the potential energy's zero on the floor
    energy = [system.kinetic_energy() + system.potential_energy() - weight]
    elastic = [system.elastic_energy()]
    start = time.perf_counter()
    status = "completed"
    for k in range(1, steps + 1):
        system.step(dt)
        samples.append(system.read.probes(sampler))
        if k % ENERGY_EVERY == 0:
            energy.append(system.kinetic_energy() + system.potential_energy() - weight)
            elastic.append(system.elastic_energy())
        if k % 500 == 0 and system.instability(k * dt):
            status = "unstable"
            break
    t = np.arange(len(samples)) * dt
    P = np.array(samples) / (rho0 * g * H)
    return {
        "resolution": resolution,
        "particles": system.n_particles,
        "h_over_dx": system.smoothing_length / sim.particle_spacing,
        "dt": dt,
        "steps": len(samples) - 1,
        "wall_time": time.perf_counter() - start,
        "status": status,
        "wall_model": system.wall_model,
        "T": (t * np.sqrt(g / H)).tolist(),
        "P": {name: P[:, k].tolist() for k, name in enumerate(sampler.columns())},
        "energy": energy,
        "elastic_energy": None if elastic[0] is None else elastic,
        "energy_every": ENERGY_EVERY,
    }


def within(values: np.ndarray, bounds) -> np.ndarray:
    """Mask of ``bounds[0] <= values <= bounds[1]``."""
    return (values >= bounds[0]) & (values <= bounds[1])


def running_mean(T: np.ndarray, P: np.ndarray, width: float) -> np.ndarray:
    """``P`` averaged over a window ``width`` wide in ``T`` (evenly sampled)."""
    step = float(np.median(np.diff(T))) if len(T) > 1 else width
    n = max(1, int(round(width / step)))
    return np.convolve(P, np.ones(n) / n, mode="same")


def figures(T: np.ndarray, P: np.ndarray, smoothing: float | None = SMOOTHING) -> dict:
    """The compared figures of one ``P(T)`` curve: a simulation's, whose second peak is taken
    on its running mean ``smoothing`` wide, or (``smoothing=None``) the experiment's median,
    whose second peak is its own largest sample there."""
    wet = np.nonzero(P > IMPACT_LEVEL)[0]
    impact = float(T[wet[0]]) if wet.size else float("inf")
    plateau = within(T, PLATEAU_RANGE)
    smooth = P if smoothing is None else running_mean(T, P, smoothing)
    late = within(T, SECOND_PEAK_RANGE)
    early = within(T, FIRST_PEAK_RANGE)
    return {
        "impact": impact,
        "plateau": float(P[plateau].mean()) if plateau.any() else float("nan"),
        "second_peak_time": float(T[late][np.argmax(smooth[late])]) if late.any() else np.nan,
        "first_peak": float(P[early].max()) if early.any() else float("nan"),
    }


def evaluate(run: dict) -> dict:
    """The figures against the experiment's."""
    ref = lobovsky_s2()
    T, P = np.asarray(run["T"]), np.asarray(run["P"][SENSOR])
    sim, exp = figures(T, P), figures(ref[:, 0], ref[:, 2], smoothing=None)
    plateau = within(ref[:, 0], PLATEAU_RANGE)
    low, high = ref[plateau, 1].mean(), ref[plateau, 3].mean()
    two_d = two_d_s2()
    two_d_plateau = float(two_d[within(two_d[:, 0], PLATEAU_RANGE), 1].mean())
    two_d_late = two_d[within(two_d[:, 0], SECOND_PEAK_RANGE)]
    two_d_peak = float(two_d_late[np.argmax(two_d_late[:, 1]), 0])
    band = within(T, (BAND_RANGE[0], min(BAND_RANGE[1], ref[-1, 0])))
    lo = np.interp(T[band], ref[:, 0], ref[:, 1])
    hi = np.interp(T[band], ref[:, 0], ref[:, 3])
    inside = float(np.mean((P[band] >= lo) & (P[band] <= hi))) if band.any() else 0.0
    complete = run["status"] == "completed"
    rise = largest_rise(np.asarray(run["energy"]))
    elastic = elastic_rise(run)
    energy = [Check("energy rise above its running minimum / initial PE", rise, ENERGY_LIMIT)]
    if elastic is not None:
        name = "energy rise with the energy of compression / initial PE"
        energy.append(Check(name, elastic, ENERGY_LIMIT))
    checks = [
        Check("S2 impact time |T - exp|", abs(sim["impact"] - exp["impact"]), IMPACT_LIMIT),
        Check(f"S2 plateau mean P, above the band's low {low:.3f}", sim["plateau"], low, "", True),
        Check(f"S2 plateau mean P, below the band's high {high:.3f}", sim["plateau"], high),
        Check(
            f"S2 plateau vs the converged 2D computation's {two_d_plateau:.3f}, relative",
            abs(sim["plateau"] / two_d_plateau - 1.0),
            TWO_D_LIMIT,
        ),
        Check(
            "S2 second peak time |T - exp|",
            abs(sim["second_peak_time"] - exp["second_peak_time"]),
            SECOND_PEAK_LIMIT,
        ),
        Check(
            f"S2 second peak time vs the converged 2D computation's {two_d_peak:.2f}",
            abs(sim["second_peak_time"] - two_d_peak),
            SECOND_PEAK_LIMIT,
        ),
        Check("S2 samples inside the band, fraction", inside, BAND_FRACTION, at_least=True),
        Check(
            f"S2 first peak P (experiment's median: {exp['first_peak']:.2f})",
            sim["first_peak"],
            exp["first_peak"],
            enforced=False,
        ),
        *energy,
        Check("run completed (1 = yes)", float(complete), 1.0, at_least=True),
    ]
    return {
        "energy_rise": rise,
        "energy_rise_with_elastic": elastic,
        **{f"sim_{k}": v for k, v in sim.items()},
        **{f"exp_{k}": v for k, v in exp.items()},
        "band_fraction": inside,
        "two_d_plateau": two_d_plateau,
        "two_d_second_peak_time": two_d_peak,
        "checks": [c.as_dict() for c in checks],
    }


def largest_rise(E: np.ndarray) -> float:
    """The largest rise of ``E`` above its running minimum, over ``E[0]`` (infinite for no
    samples)."""
    return float(np.max(E - np.minimum.accumulate(E)) / E[0]) if E.size else float("inf")


def elastic_rise(run: dict) -> float | None:
    """Where the scheme stores energy in compression (delta-SPH), the largest rise of kinetic
    plus potential plus that energy (else None). The enforced check counts kinetic plus
    potential energy alone, so a compressed layer's rebound, which returns stored energy as
    motion, reads there as a rise (at 40 across ``H``: the returning flow's strike on the
    wall near the end of the run)."""
    elastic = run.get("elastic_energy")
    if elastic is None:
        return None
    return largest_rise(np.asarray(run["energy"]) + np.asarray(elastic))


def run_case(scene: SceneConfig, resolutions: list[int], compare_walls: bool = True) -> dict:
    """Every resolution with the scene's wall model (the tolerances judged at the finest; the
    figures of each show the convergence); the other wall models at the finest, reported."""
    runs, others = run_resolutions(scene, resolutions, compare_walls, simulate, evaluate)
    finest = runs[-1]
    checks = [Check(**{k: v for k, v in c.items() if k != "passed"}) for c in finest["checks"]]
    checks.append(
        Check("finest resolution (particles across H)", finest["resolution"], 80, "", True)
    )
    for run in runs[:-1]:
        tag = f"{run['resolution']} across"
        checks += for_information(run, tag, REPORTED_CHECKS, ENERGY_NAMES)
    for run in others:
        checks += for_information(run, run["wall_model"], REPORTED_CHECKS)
    return {
        "case": "lobovsky_2014",
        "runs": runs,
        "wall_models": others,
        "checks": [c.as_dict() for c in checks],
    }
