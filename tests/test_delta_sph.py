"""The delta-SPH scheme against the numpy oracle of its equations (oracle_delta.py), and its
defining behaviours: hydrostatic initial state, walls of particles, probes, checkpoints."""

import numpy as np
import pytest
import taichi as ti
from oracle_delta import face_shear, friction_velocity, rates, wall_shear, wendland

from taichi_sph import LiquidGroup, ParticleSystem
from taichi_sph.core import runtime
from taichi_sph.core.chunks import CHUNK
from taichi_sph.core.fields import WALL
from taichi_sph.core.obstacles import Obstacle
from taichi_sph.core.schemes.delta_walk import DENSE_BUCKETS

TOLERANCE = {"f32": 1e-4, "f64": 1e-10}
DX = 0.01
H = 1.5 * DX
GRAVITY = (0.4, -9.81)


def groups():
    return [
        LiquidGroup(name="water", reference_density=1000.0, viscosity=0.05, sound_speed=12.0),
        LiquidGroup(name="oil", reference_density=800.0, viscosity=0.02, sound_speed=15.0),
    ]


def random_system(
    rng,
    wall_model,
    n_groups=2,
    options=None,
    obstacles=(),
    speed=0.3,
    upper=(0.2, 0.15),
    crowd=1,
):
    """A jittered block in a small tank (``upper``: its far corner), random velocities (each
    component's spread ``speed``) and densities (by restore); none inside a box obstacle;
    ``crowd`` times as many particles a spacing (of the same mass: a crowd, not a liquid)."""
    system = ParticleSystem(
        obstacles=obstacles,
        options=options,
        domain=((0.0, 0.0), upper),
        smoothing_length=H,
        groups=groups()[:n_groups],
        gravity=GRAVITY,
        scheme="delta_sph",
        particle_spacing=DX,
        wall_model=wall_model,
    )
    dx = DX / crowd
    xs, ys = np.meshgrid((np.arange(16 * crowd) + 0.5) * dx, (np.arange(10 * crowd) + 0.5) * dx)
    x = np.stack([xs.ravel(), ys.ravel()], 1) + rng.uniform(-0.2, 0.2, (xs.size, 2)) * dx
    label = (x[:, 0] > 0.08).astype(int) if n_groups == 2 else np.zeros(len(x), int)
    for obstacle in obstacles:
        label[obstacle.contains(x)] = -1
    for g in range(n_groups):
        system.add_particles(g, x[label == g])
    saved = system.restorable()
    n = system.n_particles
    saved["velocities"] = rng.normal(0.0, speed, (n, 2))
    rho0 = np.array([g.reference_density for g in system.groups])[system.group_ids()]
    saved["rho"] = rho0 * (1.0 + rng.uniform(-0.01, 0.01, n))
    system.restore(saved)
    return system


@ti.kernel
def _density_rates(
    scheme: ti.template(),
    state: ti.template(),
    params: ti.template(),
    grid: ti.template(),
    n: ti.i32,
    out: ti.template(),
):
    params.half_dt[None] = 0.0  # the rate at the current positions and velocities
    for i in range(n):
        if state.kind[i] != WALL:
            acc = ti.cast(0.0, float)
            scheme.pairs(grid, state, params, i, scheme.continuity_term, acc)
            out[state.pid[i]] = acc


def density_rates(system):
    out = ti.field(float, shape=system.n_slots)
    _density_rates(
        system.scheme, system.state, system.params, system.spatial_hash, system.n_slots, out
    )
    return out.to_numpy()[: system.n_particles].astype(np.float64)


def oracle_for(system, sight=True, renormalised=None):
    """The oracle's rates for ``system`` (without ``sight``: as if its obstacles were not
    there, though their wall particles are; ``renormalised`` in place of the scheme's own
    choice of diffusion)."""
    sc = system.scheme
    walls = system.read.walls()
    obstacles = None
    if system.obstacles and sight:
        segments = np.concatenate([o.segments for o in system.obstacles])
        box = np.concatenate([[o.box is not None] * len(o.segments) for o in system.obstacles])
        obstacles = (segments, box)
    return rates(
        {
            "x": system.positions().astype(np.float64),
            "v": system.velocities().astype(np.float64),
            "rho": system.densities().astype(np.float64),
            "group": system.group_ids(),
            "xw": walls["x"].astype(np.float64),
            "face": walls["face"].astype(np.float64),
            "div": system.restorable()["div"][: system.n_particles].astype(np.float64),
        },
        {
            "mass": system.particle_masses,
            "rho0": np.array([g.reference_density for g in system.groups]),
            "c0": np.asarray(sc.sound_speeds, dtype=np.float64),
            "mu": np.array([g.viscosity for g in system.groups]),
            "g": GRAVITY,
            "h": H,
            "dx": DX,
            "alpha": sc.options.alpha,
            "delta": sc.options.delta,
            "no_slip": sc.no_slip,
            "box": (system.spec.lower, system.spec.upper),
            "subtract": sc.subtract_hydrostatic,
            "renormalised": sc.renormalised if renormalised is None else renormalised,
            "cut": sc.options.cut_support if sc.cut and renormalised is None else None,
            "rho_h": min(g.reference_density for g in system.groups),
            "lid": 0.15,
            "obstacles": obstacles,
        },
    )


def with_divergence(system):
    """``system`` with every particle's ``div r`` (which a step keeps for the next one's
    pairs) the oracle's, so that the cut supports are those of its particles."""
    saved = system.restorable()
    saved["div"][: system.n_particles] = oracle_for(system)["div"]
    system.restore(saved)
    return system


def relative(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


OBSTACLES = (  # a thin platform through the block, a tilted box in it, a lip on the floor
    Obstacle.polyline([(0.02, 0.052), (0.09, 0.06), (0.135, 0.045)]),
    Obstacle.rotated_box((0.14, 0.075), (0.04, 0.022), angle=20.0),
    Obstacle.polyline([(0.06, 0.0), (0.06, 0.025)]),
)


def test_renormalised_diffusion_vanishes_on_a_linear_density_field_to_the_free_surface(ti_f64):
    """On a lattice at rest whose density is linear, ``rho0 (1 + a x + b y)`` (not the
    hydrostatic profile: tilted, and steeper), the renormalised diffusion's rate is zero at
    every particle two supports or more from the walls (whose densities are the fluid's
    extrapolated pressure, not the field), the free-surface row included (its ``L`` corrects
    the cut support), while the hydrostatic one's is not. The hydrostatic ``psi`` with the
    renormalised one in the pairs where the surface cuts a support (``div r`` below 1.9: the
    top two rows) is zero there, but not consistent: the third and fourth rows, whose pairs
    are part of each kind, take the surface's rates instead (a known limit of a pair-by-pair
    switch, pinned here so that a change to it is seen)."""

    def rates(diffusion):
        system = ParticleSystem(
            domain=((0.0, 0.0), (0.2, 0.15)),
            smoothing_length=H,
            groups=groups()[:1],
            gravity=GRAVITY,
            scheme="delta_sph",
            particle_spacing=DX,
            options={"diffusion": diffusion},
        )
        xs, ys = np.meshgrid((np.arange(20) + 0.5) * DX, (np.arange(10) + 0.5) * DX)
        x = np.stack([xs.ravel(), ys.ravel()], 1)
        system.add_particles(0, x)
        saved = system.restorable()
        saved["velocities"] = np.zeros_like(saved["velocities"])
        xi = saved["positions"]
        saved["rho"] = 1000.0 * (1.0 + 0.02 * xi[:, 0] / 0.2 - 0.03 * xi[:, 1] / 0.1)
        system.restore(saved)
        if diffusion == "surface_renormalised":
            with_divergence(system)  # the top two rows' supports are cut
        system.compute_acceleration()  # the renormalised gradients
        inner = (x[:, 0] > 4 * H) & (x[:, 0] < 0.2 - 4 * H) & (x[:, 1] > 4 * H)
        surface = inner & (x[:, 1] > 0.09)
        return density_rates(system), inner, surface, x[:, 1]

    plain, inner, surface, y = rates("hydrostatic")
    renormalised, _, _, _ = rates("renormalised")
    cut, _, _, _ = rates("surface_renormalised")
    scale = np.max(np.abs(plain[inner]))
    assert scale > 1.0  # kg/m^3/s: the hydrostatic diffusion acts on this field
    assert np.max(np.abs(renormalised[inner])) < 1e-9 * scale
    assert surface.sum() == 8 and np.max(np.abs(plain[surface])) > 0.1 * scale
    top_two = inner & (y > 0.08)
    next_two = inner & (y > 0.06) & (y < 0.08)
    assert np.max(np.abs(cut[top_two])) < 1e-9 * scale  # 1.8e-11 and 2.9e-11 of 358 seen
    assert np.max(np.abs(cut[next_two])) > 0.5 * scale  # 356 and 63 (the top two's 358, 63)


@pytest.mark.parametrize(
    "wall_model, subtract, obstacles, diffusion, n_groups",
    [
        ("free_slip", False, (), "hydrostatic", 2),
        ("no_slip", False, (), "hydrostatic", 2),
        ("free_slip", True, (), "hydrostatic", 2),
        ("no_slip", False, OBSTACLES, "hydrostatic", 2),
        ("free_slip", False, (), "renormalised", 1),
        ("no_slip", False, (), "renormalised", 2),
        ("free_slip", False, (), "surface_renormalised", 2),
        ("free_slip", False, (), "surface_renormalised", 1),
        ("no_slip", True, (), "hydrostatic", 1),
    ],
)
def test_rates_and_wall_states_match_the_oracle(
    precision, wall_model, subtract, obstacles, diffusion, n_groups
):
    """Wall pressure, density and velocity; every fluid particle's acceleration and density
    rate, on random particles of two liquids against walls of particles (and with the
    hydrostatic pressure of the lighter liquid under the lid subtracted; with obstacles of
    wall particles, which no pair sees through; with the renormalised diffusion, for one
    liquid, whose density gradient takes the walls in, and for two; with it only in the
    pairs where the free surface cuts a support, for two and for one). One liquid without
    obstacles takes the chunked walk on a CPU (its pair terms vectorised), the rest the
    scalar walk."""
    options = {"subtract_hydrostatic": True} if subtract else {}
    options["diffusion"] = diffusion
    renormalised = diffusion != "hydrostatic"
    rng = np.random.default_rng(3)
    system = random_system(rng, wall_model, n_groups, options=options, obstacles=obstacles)
    system.compute_density()  # pressures, volumes and the walls' states
    system.compute_acceleration()
    on_cpu = runtime.current().arch in ("cpu", "x64", "arm64")
    assert system.params.dense_cells  # a small tank: a bucket a cell
    assert system.scheme.chunked(system.params) == (on_cpu and n_groups == 1 and not obstacles)
    if system.scheme.cut:
        with_divergence(system).compute_density()
        system.compute_acceleration()
    want = oracle_for(system)
    if system.scheme.cut:
        cut = want["div"] < system.scheme.options.cut_support
        assert 0 < cut.sum() < 0.5 * len(cut)  # the block's top rows and its loose edges
    walls = system.read.walls()
    tol = TOLERANCE[precision]
    assert relative(walls["p"], want["pw"]) < tol
    assert relative(walls["rho"], want["rhow"]) < tol
    assert relative(walls["v"], want["vw"]) < tol
    assert relative(system.pressures(), want["p"]) < tol
    assert relative(system.accelerations(), want["a"]) < tol
    assert relative(density_rates(system), want["drho"]) < tol
    if renormalised:  # the renormalised psi matters: the hydrostatic one's rates differ
        plain = oracle_for(system, renormalised=False)
        assert relative(density_rates(system), plain["drho"]) > 0.01
    if system.scheme.cut:  # and so does the cut: renormalised everywhere differs
        everywhere = oracle_for(system, renormalised=True)
        assert relative(density_rates(system), everywhere["drho"]) > 0.01
    if obstacles:  # the sight rules matter here: without them the rates differ
        blind = oracle_for(system, sight=False)
        assert relative(system.accelerations(), blind["a"]) > 0.05
        assert relative(walls["p"], blind["pw"]) > 0.05


@pytest.mark.parametrize("n_groups", [1, 2])
def test_one_liquid_takes_a_dense_hash_where_others_share_buckets(ti_f32, n_groups):
    """A tank of about four times as many padded cells as particles: one liquid's hash is
    dense (its pairs vectorise: ``DENSE_BUCKETS``), two liquids' shares buckets (the
    default table of about twice the particles)."""
    system = random_system(np.random.default_rng(6), "free_slip", n_groups, upper=(1.2, 0.8))
    system.compute_density()
    grid = system.spatial_hash
    padded = (grid.nx + 2 * grid.pad) * (grid.ny + 2 * grid.pad)
    assert 3 * grid.capacity < padded < DENSE_BUCKETS * grid.capacity
    assert grid.dense == (n_groups == 1)
    assert system.params.dense_cells == grid.dense


@pytest.mark.parametrize("crowd", [1, 2])
def test_the_chunked_walk_gives_the_scalar_walks_sums(ti_f64, crowd):
    """The same random block of one liquid in the small tank (a dense hash: the chunked walk
    on a CPU) and in a tank 15 times as long and 13 times as high (shared buckets: the scalar
    walk), whose far walls are out of its reach: the same accelerations and density rates, to
    the order of their sums; also for a crowd of particles, whose rows of five cells hold more
    candidates than a chunk's lanes (the chunked walk's second and third chunks)."""
    small = random_system(np.random.default_rng(5), "free_slip", 1, crowd=crowd)
    large = random_system(np.random.default_rng(5), "free_slip", 1, upper=(3.0, 2.0), crowd=crowd)
    fluid = small.positions()
    cells = np.floor(fluid / H).astype(int)  # the hash's cells are h wide
    per_cell = np.zeros(cells.max(0) + 5, int)
    np.add.at(per_cell, (cells[:, 0] + 2, cells[:, 1] + 2), 1)
    rows = sum(per_cell[k : len(per_cell) - 4 + k] for k in range(5))  # five cells wide
    assert (rows.max() > CHUNK) == (crowd > 1)
    on_cpu = runtime.current().arch in ("cpu", "x64", "arm64")
    assert small.params.dense_cells and not large.params.dense_cells
    assert small.scheme.chunked(small.params) == on_cpu
    assert not large.scheme.chunked(large.params)
    for system in (small, large):
        system.compute_density()
        system.compute_acceleration()
    assert relative(small.accelerations(), large.accelerations()) < 1e-10
    assert relative(density_rates(small), density_rates(large)) < 1e-10


def test_shifts_in_the_continuity_keep_the_volumes_to_the_particle_spacing(ti_f32):
    """A dam break of water in a small closed tank for 2 s with ``shift_density =
    "continuity"``: inside the liquid (``div r`` above 1.9: a full support) the Shepard sum
    ``sum_j V_j W_ij`` of the volumes ``V = m / rho`` (walls: ``dx^2``), evaluated here with
    numpy, stays within 1.5 % of one: 0.9920, 0.9900 and 0.9894 seen (224-243 of the 400
    particles inside) in three builds that differ in the order of their pair sums alone, the
    splashing flow amplifying the rounding. With the Taylor correction of the density (``rho
    += dr . grad rho``, the default) the same run's particles spread wider than their volumes
    say: by 2 s only 7 to 18 of them have a full support (two of those builds)."""
    from taichi_sph.scene.build import build_system
    from taichi_sph.scene.loading import parse_scene

    column = {"kind": "box", "lower": [0.0, 0.0], "upper": [0.2, 0.2]}
    raw = {
        "name": "closed dam break",
        "domain": {"lower": [0.0, 0.0], "upper": [0.6, 0.3]},
        "simulation": {"scheme": "delta_sph", "particle_spacing": DX, "duration": 2.0},
        "liquids": [{"name": "water", "viscosity": 0.001, "shapes": [column]}],
        "delta_sph": {"shift_density": "continuity", "sound_speed_factor": 10.0},
    }
    system = build_system(parse_scene(raw, "closed dam break"))
    dt = system.stable_step().dt
    fastest = 0.0
    for k in range(int(np.ceil(2.0 / dt))):
        system.step(dt)
        if k % 200 == 0:
            fastest = max(fastest, system.max_speed())
    xf, xw = system.positions(), system.read.walls()["x"]
    x = np.concatenate([xf, xw])
    vol = np.concatenate([system.read.array("vol"), np.full(len(xw), DX * DX)])
    h = system.smoothing_length
    w = wendland(np.linalg.norm(xf[:, None] - x[None], axis=2), h)[0]  # the oracle's W
    inside = system.read.array("div") > 1.9
    assert inside.sum() >= 100
    assert abs((w @ vol)[inside].mean() - 1.0) <= 0.015
    assert fastest > 1.0  # a dam break's surge (3.6 m/s), not a tank at rest


def test_elastic_energy_is_the_work_of_compression(ti_f64):
    """``sum m e(rho)``, ``e`` the integral of ``p / rho^2`` from ``rho0`` to ``rho`` with ``p =
    c0^2 (rho - rho0)`` (by the trapezoid rule here), on random densities of two liquids;
    none for Müller 2003, whose pressure is not the derivative of an energy."""
    system = random_system(np.random.default_rng(7), "free_slip")
    rho, group = system.densities().astype(np.float64), system.group_ids()
    rho0 = np.array([g.reference_density for g in system.groups])[group]
    c0 = np.array([g.sound_speed for g in system.groups])[group]
    expected = 0.0
    for r, r0, c, m in zip(rho, rho0, c0, system.masses(), strict=True):
        grid = np.linspace(r0, r, 2001)
        work = c * c * (grid - r0) / grid**2
        expected += m * float(np.sum((work[1:] + work[:-1]) / 2 * np.diff(grid)))
    assert expected > 0
    assert system.elastic_energy() == pytest.approx(expected, rel=1e-6)
    muller = ParticleSystem(domain=((0, 0), (1, 1)), smoothing_length=0.05, groups=groups())
    muller.add_particles(0, np.array([[0.5, 0.5]]))
    assert muller.elastic_energy() is None


def free_and_wall_function(seed, obstacles=()):
    """The same random state of one liquid (speeds up to 3 m/s) with free-slip and with
    ``wall_function`` walls, accelerations computed: both systems, the positions, velocities
    and each particle's kinematic viscosity (f64)."""
    systems = []
    for model in ("free_slip", "wall_function"):
        rng = np.random.default_rng(seed)
        system = random_system(rng, model, 1, obstacles=obstacles, speed=3.0)
        system.compute_density()
        system.compute_acceleration()
        systems.append(system)
    wall = systems[1]
    x, v = wall.positions().astype(np.float64), wall.velocities().astype(np.float64)
    nu = np.full(len(x), groups()[0].viscosity / groups()[0].reference_density)
    return systems[0], wall, x, v, nu


def test_the_wall_function_is_free_slip_and_the_law_of_the_walls_stress(ti_f64):
    """With ``wall_model = "wall_function"`` each fluid particle's acceleration is that of
    free-slip walls plus the oracle's stress of the tank's four walls (particles both in the
    viscous sublayer and in the log law's range: up to 3 m/s in water 50 times as viscous as
    water, the block 15 spacings wide against the tank's left wall); the floor force is free
    slip's plus the floor's stress on the fluid, and the walls' state is free slip's."""
    free, wall, x, v, nu = free_and_wall_function(seed=11)
    box = ((0.0, 0.0), (0.2, 0.15))
    want = wall_shear(x, v, *box, H, DX, nu)
    assert np.count_nonzero(want[:, 0]) > 20 and np.count_nonzero(want[:, 1]) > 8
    assert relative(wall.accelerations() - free.accelerations(), want) < 1e-10
    near = x[:, 1] < 2 * H  # the floor's rows: the sublayer's and the log law's
    plus = [
        friction_velocity(abs(u), max(y, DX / 2), nu[0]) * max(y, DX / 2) / nu[0]
        for u, y in zip(v[near, 0], x[near, 1], strict=True)
    ]
    assert min(plus) < 11.06 < max(plus)
    floor = wall.masses() @ wall_shear(x, v, *box, H, DX, nu, walls=("floor",))
    assert relative(wall.floor_force() - free.floor_force(), floor) < 1e-10
    for key in ("p", "rho", "v"):
        assert np.array_equal(wall.read.walls()[key], free.read.walls()[key])


def test_the_wall_function_acts_on_the_obstacles_faces_too(ti_f64):
    """With obstacles, the wall function adds the oracle's stress of their faces to that of
    the tank's walls: along each face, on both sides of the thin platform, on the particles
    whose foot on the face's line falls within it and that see it; the floor force keeps the
    floor's stress alone."""
    free, wall, x, v, nu = free_and_wall_function(seed=5, obstacles=OBSTACLES)
    box = ((0.0, 0.0), (0.2, 0.15))
    segments = np.concatenate([o.segments for o in OBSTACLES])
    flags = np.concatenate([[o.box is not None] * len(o.segments) for o in OBSTACLES])
    faces = face_shear(x, v, (segments, flags), H, DX, nu)
    platform = np.any(faces != 0, axis=1) & (x[:, 0] < 0.09)  # the first span, 0.02-0.09 m
    above = x[platform, 1] > 0.052 + (x[platform, 0] - 0.02) * 0.008 / 0.07
    assert 3 < above.sum() < len(above) - 3  # both of its sides
    assert np.count_nonzero(np.any(faces != 0, axis=1)) > 30
    want = wall_shear(x, v, *box, H, DX, nu) + faces
    assert relative(wall.accelerations() - free.accelerations(), want) < 1e-10
    assert relative(wall.accelerations() - free.accelerations(), want - faces) > 0.05
    blind = face_shear(x, v, (segments, flags), H, DX, nu, sight=False)  # through segments
    assert relative(wall.accelerations() - free.accelerations(), want - faces + blind) > 0.01
    floor = wall.masses() @ wall_shear(x, v, *box, H, DX, nu, walls=("floor",))
    assert relative(wall.floor_force() - free.floor_force(), floor) < 1e-10


def test_the_wendland_functions_vanish_outside_the_support_without_a_branch(ti_f64):
    """The device's Wendland functions (``s = max(1 - q/2, 0)``, no test of ``q < 2``) against
    the oracle's inside the support, and exactly zero at its edge and beyond it, out to the
    separation that the chunked walk gives the candidates past a row's end (``BEYOND``)."""
    from taichi_sph.core.chunks import BEYOND
    from taichi_sph.core.wendland import grad_factor_wendland, w_wendland, wendland_pair

    r = np.concatenate([np.linspace(0.0, 3.0 * H, 61), [2.0 * H, np.sqrt(BEYOND)]])
    n = len(r)
    at = ti.field(float, shape=n)
    out = ti.field(float, shape=(n, 4))
    at.from_numpy(r)

    @ti.kernel
    def evaluate(h: float):
        for k in range(n):
            pair = wendland_pair(at[k], h)
            out[k, 0], out[k, 1] = w_wendland(at[k], h), grad_factor_wendland(at[k], h)
            out[k, 2], out[k, 3] = pair[0], pair[1]

    evaluate(H)
    got = out.to_numpy()
    w, f = wendland(r, H)
    for column, expected in ((0, w), (1, f), (2, w), (3, f)):
        assert np.max(np.abs(got[:, column] - expected)) <= 1e-12 * np.max(np.abs(expected))
    outside = r >= 2.0 * H
    assert np.count_nonzero(outside) > 10 and np.all(got[outside] == 0.0)
    assert np.all(got[~outside, 0] > 0.0) and np.all(got[~outside, 1] < 0.0)


def lone_particle(wall_model, velocity, steps):
    """One fluid particle a spacing from the left wall of an empty tank, no gravity, at its
    reference density and ``velocity``, stepped ``steps`` steps: its velocities (steps, 2)."""
    system = ParticleSystem(
        domain=((0.0, 0.0), (0.2, 0.15)),
        smoothing_length=H,
        groups=[LiquidGroup(name="water", reference_density=1000.0, sound_speed=12.0)],
        gravity=(0.0, 0.0),
        scheme="delta_sph",
        particle_spacing=DX,
        wall_model=wall_model,
    )
    system.add_particles(0, np.array([[DX, 0.05]]))
    saved = system.restorable()
    saved["velocities"] = np.array([velocity], dtype=np.float64)
    system.restore(saved)
    dt = system.stable_step().dt
    out = []
    for _ in range(steps):
        system.step(dt)
        out.append(system.velocities()[0].astype(np.float64))
    return np.array(out)


def test_a_lone_particle_by_a_free_slip_wall_stops_bouncing_and_slides_freely(ti_f64):
    """A particle with no fluid beside it, thrown at a free-slip wall (0.6 m/s, 5 % of
    ``c0``), bounces on the pressure its density builds against the wall's particles; the
    artificial viscosity between it and their mirrored velocity damps the bounce (its speed
    over the last 300 of 1,500 steps 0.19 of the throw; 0.99 when free-slip walls took no
    part in the viscous terms, the undamped bounce of VALIDATION.md's energy event), and
    leaves a slide along the wall alone (0.07 % lost in 300 steps; no slip takes 16 %)."""
    bounce = lone_particle("free_slip", (-0.6, 0.0), 1500)
    assert np.abs(bounce[-300:, 0]).max() < 0.25 * 0.6
    assert np.abs(bounce[:, 1]).max() < 1e-12  # straight at the wall: no slide
    slide = lone_particle("free_slip", (0.0, 0.6), 300)
    assert abs(slide[-1, 1] - 0.6) < 0.005 * 0.6 and np.abs(slide[:, 0]).max() < 0.05
    stuck = lone_particle("no_slip", (0.0, 0.6), 300)
    assert stuck[-1, 1] < 0.9 * 0.6
