"""Solutes: diffusion against the error function, conservation, saturation, no-op cases."""

import math

import numpy as np
import pytest

from taichi_sph import LiquidGroup, ParticleSystem

DX = 0.005


def lattice(nx, ny, x0=0.0, y0=0.0, dx=DX):
    xs, ys = np.meshgrid(x0 + (np.arange(nx) + 0.5) * dx, y0 + (np.arange(ny) + 0.5) * dx)
    return np.stack([xs.ravel(), ys.ravel()], axis=1)


SCHEMES = ["muller2003", "delta_sph"]


def make_system(scheme, groups, dx=DX, wall_model=None, **kw):
    """A system of ``scheme``: Mueller 2003 at h = 2.1 spacings with the given wall model,
    delta-SPH at its own h = 1.5 spacings with its walls of particles and each liquid's
    sound speed that of its bulk modulus (where the test gives none)."""
    if scheme == "delta_sph":
        groups = [
            g.model_copy(update={"sound_speed": g.sound_speed or g.bulk_sound_speed})
            for g in groups
        ]
        return ParticleSystem(
            smoothing_length=1.5 * dx, groups=groups, scheme=scheme, particle_spacing=dx, **kw
        )
    return ParticleSystem(smoothing_length=2.1 * dx, groups=groups, wall_model=wall_model, **kw)


def run(system, seconds, dt=None):
    dt = dt or system.stable_step().dt
    steps = int(math.ceil(seconds / dt - 1e-9))
    for _ in range(steps):
        system.step(dt)
    return steps * dt


@pytest.mark.parametrize("scheme", SCHEMES)
def test_diffusion_of_a_step_follows_the_error_function(ti_f64, scheme):
    """A concentration step in a liquid at rest without gravity spreads as
    ``C = erfc((x - x0) / (2 sqrt(D t))) / 2``: within 5 % of the step at two times."""
    d = 1e-4
    water = LiquidGroup(
        name="w", reference_density=1000.0, bulk_modulus=10.0, viscosity=0.5, diffusivity=d
    )
    system = make_system(
        scheme, [water], domain=((0, 0), (0.4, 0.1)), gravity=(0.0, 0.0), wall_model="mirror"
    )
    x = lattice(80, 20)
    system.add_particles(0, x, concentrations=(x[:, 0] < 0.2).astype(float))
    t = 0.0
    for target in (0.4, 1.0):
        t += run(system, target - t)
        p, c = system.positions(), system.concentrations()
        exact = np.array([0.5 * math.erfc((xx - 0.2) / (2 * math.sqrt(d * t))) for xx in p[:, 0]])
        assert np.max(np.abs(c - exact)) <= 0.05, (t, np.max(np.abs(c - exact)))
        assert np.sqrt(np.mean((c - exact) ** 2)) <= 0.01
    # and it did spread: the profile is far from the initial step
    assert np.max(np.abs(c - (x[:, 0] < 0.2))) > 0.3


def block(x):
    """The salt block of :func:`salt_tank`: 10 x 5 particles on the floor."""
    return (x[:, 0] > 0.1) & (x[:, 0] < 0.2) & (x[:, 1] < 0.05)


def salt_tank(
    saturated=False,
    dissolution_rate=2e-4,
    diffusivity=5e-5,
    solid=block,
    expansion=0.7,
    scheme="muller2003",
):
    """Water (``beta = expansion``) in a 0.3 m tank with salt where ``solid(positions)`` is
    true."""
    water = LiquidGroup(
        name="water",
        reference_density=1000.0,
        bulk_modulus=200.0,
        viscosity=0.5,
        numerical_viscosity=0.12,
        diffusivity=diffusivity,
        solutal_expansion=expansion,
        concentration=0.26 if saturated else 0.0,
    )
    salt = LiquidGroup(
        name="salt",
        reference_density=2160.0,
        bulk_modulus=200.0,
        viscosity=0.5,
        solid=True,
        saturation=0.26,
        dissolution_rate=dissolution_rate,
    )
    dx = 0.01
    system = make_system(
        scheme, [water, salt], dx, domain=((0, 0), (0.3, 0.25)), wall_model="mirror"
    )
    x = lattice(30, 20, dx=dx)
    salt_here = solid(x)
    system.add_particles(0, x[~salt_here])
    system.add_particles(1, x[salt_here])
    return system


@pytest.mark.parametrize("scheme", SCHEMES)
def test_salt_dissolves_and_the_solute_is_conserved(ti_f64, scheme):
    system = salt_tank(scheme=scheme)
    solid = system.group_ids() == 1
    start = system.total_solute()
    solid_start = system.solid_fractions()[solid].sum()
    run(system, 1.0)
    assert system.non_finite_count() == 0
    assert abs(system.total_solute() / start - 1) <= 1e-6
    c = system.concentrations()[~solid]
    assert c.max() > 0.05 and c.min() >= 0 and c.max() <= 0.26 + 1e-9
    assert system.solid_fractions()[solid].sum() < solid_start  # some salt has gone
    brine = c > 0.01
    assert system.positions()[~solid][brine, 1].mean() < 0.1  # the brine stays low
    m = system.particle_masses[system.group_ids()]
    expected = np.sum(m[~solid] * (1 + 0.7 * c)) + np.sum(
        m[solid] * system.solid_fractions()[solid]
    )
    assert system.total_mass() == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_a_solid_in_saturated_liquid_keeps_its_mass(ti_f64, scheme):
    system = salt_tank(saturated=True, scheme=scheme)
    solid = system.group_ids() == 1
    before = system.solid_fractions()[solid].copy()
    run(system, 0.5)
    assert np.array_equal(system.solid_fractions()[solid], before)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_without_diffusion_or_solids_every_concentration_stays(ti_f32, scheme):
    water = LiquidGroup(
        name="w",
        reference_density=1000.0,
        bulk_modulus=100.0,
        viscosity=1.0,
        solutal_expansion=0.7,  # solutes on, but nothing moves them
    )
    system = make_system(scheme, [water], domain=((0, 0), (0.2, 0.2)))
    x = lattice(40, 20)
    c0 = np.random.default_rng(3).uniform(0, 0.3, len(x))
    system.add_particles(0, x, concentrations=c0)
    run(system, 0.2)
    assert system.max_speed() > 0  # the liquid did move
    assert np.array_equal(system.concentrations(), c0.astype(np.float32))


def plain_and_dissolving(scheme, wall_model, steps=300):
    """A column of water with and without a diffusing concentration (``beta = 0``), after
    ``steps`` steps of a dam break in a small tank."""

    def column(**solutes):
        water = LiquidGroup(
            name="w", reference_density=1000.0, bulk_modulus=200.0, viscosity=2.0, **solutes
        )
        system = make_system(scheme, [water], domain=((0, 0), (0.4, 0.3)), wall_model=wall_model)
        x = lattice(20, 40)
        system.add_particles(0, x, concentrations=(x[:, 1] < 0.1).astype(float))
        return system

    plain, dissolving = column(), column(diffusivity=1e-4)
    assert dissolving.solutes and not plain.solutes
    dt = min(plain.stable_step().dt, dissolving.stable_step().dt)
    for system in (plain, dissolving):
        for _ in range(steps):
            system.step(dt)
    c = dissolving.concentrations()
    assert np.count_nonzero((c > 0) & (c < 1)) > 50  # the solute did diffuse meanwhile
    return plain, dissolving


@pytest.mark.parametrize("wall_model", ["reflect", "mirror"])
def test_solutes_without_expansion_leave_the_flow_unchanged(ti_f32, wall_model):
    """A diffusing concentration with beta = 0 changes no position or velocity bit (Mueller
    2003)."""
    plain, dissolving = plain_and_dissolving("muller2003", wall_model)
    assert np.array_equal(plain.positions(), dissolving.positions())
    assert np.array_equal(plain.velocities(), dissolving.velocities())


def test_delta_sph_solutes_without_expansion_leave_the_flow_unchanged(ti_f64):
    """With delta-SPH the solutes' pairs take the scalar walk and the plain liquid's the
    chunked walk on a CPU (:meth:`~taichi_sph.core.schemes.delta_walk.DeltaPairWalk.chunked`),
    which add the same terms in other orders, so the flows agree to rounding, in float64:
    positions to 1e-9 of a spacing (1.7e-11 seen after 300 steps; in float32 the rounding
    grew from 3e-5 to 2e-3 of a spacing between the 200th and the 300th step)."""
    plain, dissolving = plain_and_dissolving("delta_sph", None)
    assert np.max(np.abs(plain.positions() - dissolving.positions())) < 1e-9 * DX
    speed = np.max(np.abs(plain.velocities()))
    assert np.max(np.abs(plain.velocities() - dissolving.velocities())) < 1e-9 * speed


@pytest.mark.parametrize("scheme", SCHEMES)
def test_a_grain_dissolves_away_and_the_liquid_fills_its_place_smoothly(ti_f64, scheme):
    """A grain of salt (two particles) dissolving fast in a tank at rest: it is used up,
    the solute it held is in the water, and nothing in the tank moves faster than a small
    fraction of sqrt(g D) while the water fills its place (no pressure shock)."""
    grain = salt_tank(
        dissolution_rate=2e-3,
        diffusivity=2e-4,
        solid=lambda x: (np.abs(x[:, 0] - 0.15) < 0.01) & (x[:, 1] < 0.01),
        scheme=scheme,
    )
    start = grain.total_solute()
    top = 0.0
    settle = run(grain, 0.3)  # the tank's own start-up motion first
    assert settle > 0
    for _ in range(80):
        run(grain, 0.1)
        top = max(top, grain.max_speed())
        phi = grain.solid_fractions()[grain.group_ids() == 1]
        if np.all(phi == 0.0):
            break
    assert np.all(phi == 0.0)  # used up: gone
    assert abs(grain.total_solute() / start - 1) <= 1e-6
    assert top < 0.05 * math.sqrt(9.81 * 0.2)


@pytest.mark.parametrize("scheme", SCHEMES)
def test_miscible_liquids_exchange_solute_and_immiscible_ones_do_not(ti_f64, scheme):
    def pair(d_other):
        dyed = LiquidGroup(
            name="dyed",
            reference_density=1000.0,
            bulk_modulus=10.0,
            viscosity=0.5,
            diffusivity=1e-4,
            concentration=1.0,
        )
        other = LiquidGroup(
            name="other",
            reference_density=1000.0,
            bulk_modulus=10.0,
            viscosity=0.5,
            diffusivity=d_other,
        )
        system = make_system(
            scheme,
            [dyed, other],
            domain=((0, 0), (0.2, 0.1)),
            gravity=(0.0, 0.0),
            wall_model="mirror",
        )
        x = lattice(40, 20)
        system.add_particles(0, x[x[:, 0] < 0.1])
        system.add_particles(1, x[x[:, 0] >= 0.1])
        run(system, 0.3)
        return system.concentrations()[system.group_ids() == 1]

    assert pair(1e-4).max() > 0.1  # miscible: the dye crosses the interface
    assert np.all(pair(0.0) == 0.0)  # immiscible: none crosses


SINK_SECONDS = 0.5
"""How long the blobs of the brine test sink or rise."""


@pytest.mark.parametrize("scheme", SCHEMES)
def test_a_blob_of_brine_sinks_in_fresh_water(ti_f32, scheme):
    """Brine (C = 0.26, beta = 0.7: 18 % denser) released in a tank of fresh water sinks
    against the same blob of fresh water, tracked by particle id."""

    def blob_height(c_blob):
        water = LiquidGroup(
            name="w",
            reference_density=1000.0,
            bulk_modulus=350.0,
            viscosity=0.5,
            numerical_viscosity=0.12,
            solutal_expansion=0.7,
        )
        dx = 0.01
        system = make_system(scheme, [water], dx, domain=((0, 0), (0.6, 0.45)), wall_model="mirror")
        x = lattice(60, 35, dx=dx)
        blob = np.hypot(x[:, 0] - 0.3, x[:, 1] - 0.2) < 0.05
        system.add_particles(0, x, concentrations=np.where(blob, c_blob, 0.0))
        run(system, SINK_SECONDS)
        return system.positions()[blob, 1].mean()

    # at 0.5 s: 0.172 m against 0.195 (Mueller 2003), 0.147 against 0.200 (delta-SPH)
    assert blob_height(0.26) < blob_height(0.0) - 0.01


@pytest.mark.parametrize(
    "scheme, settings",
    [
        ("muller2003", []),
        # coarse: 4 x 6 spacings of salt, and Mueller 2003's sound speed (10 sqrt(g H))
        ("delta_sph", ["simulation.particle_spacing=0.02", "delta_sph.sound_speed_factor=10"]),
    ],
)
def test_brine_from_the_salt_pillar_sinks_and_spreads_along_the_floor(ti_f64, scheme, settings):
    """``salt_dissolve`` for 2 s against the same run with a passive solute (``beta = 0``):
    the dissolved salt's centre of mass lies lower and spreads wider along the floor (Mueller
    2003 with its eddy diffusivity, delta-SPH with the scene's small one)."""
    from taichi_sph.scene.build import build_system, choose_stepping
    from taichi_sph.scene.loading import load_scene

    def dissolved(beta):
        chosen = [f"simulation.scheme={scheme}", *settings]
        scene = load_scene("salt_dissolve", [*chosen, f"liquids.water.solutal_expansion={beta}"])
        system = build_system(scene)
        stepping = choose_stepping(scene, system)
        for _ in range(60 * stepping.steps_per_frame):  # 2 s
            system.step(stepping.dt)
        liquid = ~system.solid_mask()
        x, c = system.positions()[liquid], system.concentrations()[liquid]
        floor = x[:, 1] < 0.05
        spread = np.sqrt(np.sum(c[floor] * (x[floor, 0] - 0.4) ** 2) / np.sum(c[floor]))
        return np.sum(c * x[:, 1]) / np.sum(c), spread, c.sum()

    sinking, passive = dissolved(0.7), dissolved(0.0)
    assert sinking[2] > 5 and passive[2] > 5  # plenty of salt has dissolved in both
    assert sinking[0] < passive[0] - 0.004  # measured 0.0976 m against 0.1060 m
    assert sinking[1] > passive[1] + 0.004  # measured 0.108 m against 0.098 m
