"""Density and acceleration kernels against the all-pairs numpy oracle of the same equations."""

import numpy as np
import pytest
from oracle import acceleration, density

from taichi_sph import LiquidGroup, ParticleSystem

TOLERANCE = {"f32": 1e-4, "f64": 1e-10}
H = 0.05


def random_particles(rng, n=1200, box=0.6):
    """Random points plus points exactly on cell edges and corners and coincident pairs."""
    x = rng.uniform(0.0, box, size=(n, 2))
    edges = np.arange(1, int(box / H)) * H
    x[:40, 0] = rng.choice(edges, 40)
    x[40:80, 1] = rng.choice(edges, 40)
    x[80:100] = np.stack([rng.choice(edges, 20), rng.choice(edges, 20)], axis=1)
    x[100:110] = x[110:120]  # coincident pairs: no division by zero
    return x


def two_groups():
    return [
        LiquidGroup(
            name="water",
            reference_density=1000.0,
            bulk_modulus=900.0,
            viscosity=2.0,
            particle_mass=0.9,
        ),
        LiquidGroup(
            name="oil",
            reference_density=800.0,
            bulk_modulus=1500.0,
            viscosity=0.5,
            particle_mass=0.6,
        ),
    ]


def build(groups, x, v, labels, gravity=(0.3, -9.81)):
    system = ParticleSystem(
        domain=((0.0, 0.0), (0.6, 0.6)), smoothing_length=H, gravity=gravity, groups=groups
    )
    for g in range(len(groups)):
        sel = labels == g
        system.add_particles(g, x[sel], v[sel])
    order = np.concatenate([np.flatnonzero(labels == g) for g in range(len(groups))])
    return system, order


@pytest.mark.parametrize("n_groups", [1, 2])
def test_density_and_acceleration_match_oracle(precision, n_groups):
    """One group: the method's equations; two: the number-density form with the harmonic
    viscosity mean (see taichi_sph.physics)."""
    rng = np.random.default_rng(7)
    groups = two_groups()[:n_groups]
    x = random_particles(rng)
    v = rng.normal(0.0, 1.0, size=x.shape)
    labels = rng.integers(0, n_groups, size=len(x))
    system, order = build(groups, x, v, labels)
    x, v, labels = x[order], v[order], labels[order]  # ids follow the order of adding
    real = np.float32 if precision == "f32" else np.float64
    x = x.astype(real).astype(np.float64)  # compare on the positions the kernels see
    v = v.astype(real).astype(np.float64)
    mass = np.array([g.particle_mass for g in groups])[labels]

    system.compute_density()
    rho = system.densities().astype(np.float64)
    expected = density(x, mass, H, number_density=n_groups > 1)
    assert np.max(np.abs(rho - expected) / expected) <= TOLERANCE[precision]

    system.compute_acceleration()
    a = system.accelerations().astype(np.float64)
    pick = np.array([[g.reference_density, g.bulk_modulus, g.viscosity] for g in groups])[labels]
    expected_a, scale = acceleration(
        x,
        v,
        rho,
        mass,
        pick[:, 0],
        pick[:, 1],
        pick[:, 2],
        H,
        np.array([0.3, -9.81]),
        harmonic=n_groups > 1,
    )
    error = np.linalg.norm(a - expected_a, axis=1) / scale
    assert np.max(error) <= TOLERANCE[precision]
    assert np.isfinite(a).all()


def test_single_group_reduces_to_method_formula(ti_f64):
    """With one group, p_i + p_j = k (rho_i + rho_j - 2 rho_0): the method's own bracket."""
    rng = np.random.default_rng(3)
    group = LiquidGroup(
        name="w", reference_density=1000.0, bulk_modulus=500.0, viscosity=1.0, particle_mass=1.0
    )
    x = rng.uniform(0.0, 0.6, size=(1000, 2))
    v = rng.normal(size=x.shape)
    system, _ = build([group], x, v, np.zeros(len(x), int), gravity=(0.0, -9.8))
    system.compute_density()
    system.compute_acceleration()
    rho = system.densities()
    x_ij = x[:, None] - x[None]
    r = np.linalg.norm(x_ij, axis=-1)
    near = (r < H) & ~np.eye(len(x), dtype=bool)
    q = np.where(near, r / H, 1.0)
    k, rho0, mu, m = 500.0, 1000.0, 1.0, 1.0
    bracket = (15 * k * (rho[:, None] + rho[None] - 2 * rho0) * ((1 - q) / q))[
        ..., None
    ] * x_ij - 40 * mu * (v[:, None] - v[None])
    f = np.where(near, m / (np.pi * H**4 * rho[None]) * (1 - q), 0.0)[..., None] * bracket
    a = f.sum(axis=1) / rho[:, None] + np.array([0.0, -9.8])
    scale = np.linalg.norm(f, axis=-1).sum(axis=1) / rho + 9.8
    assert np.max(np.linalg.norm(system.accelerations() - a, axis=1) / scale) <= 1e-10


def test_default_mass_is_least_squares_fit(ti_f64):
    """``m = rho0 sum s_i / sum s_i^2`` with ``s_i`` the unit-mass lattice density."""
    group = LiquidGroup(name="w", reference_density=1000.0, bulk_modulus=500.0, viscosity=1.0)
    dx = 0.02
    xs, ys = np.meshgrid(np.arange(20) * dx + 0.1, np.arange(15) * dx + 0.1)
    x = np.stack([xs.ravel(), ys.ravel()], axis=1)
    system = ParticleSystem(domain=((0, 0), (0.6, 0.6)), smoothing_length=2.1 * dx, groups=[group])
    system.add_particles(group, x)
    s = density(x, np.ones(len(x)), 2.1 * dx)
    expected = 1000.0 * s.sum() / (s * s).sum()
    assert system.particle_masses[0] == pytest.approx(expected, rel=1e-10)
    system.compute_density()
    residual = system.densities() - 1000.0
    assert abs(np.dot(residual, system.densities())) <= 1e-6 * np.dot(s, s) * expected**2


def test_coincident_particles_stay_finite(ti_f32):
    group = LiquidGroup(
        name="w", reference_density=1000.0, bulk_modulus=500.0, viscosity=1.0, particle_mass=1.0
    )
    system = ParticleSystem(domain=((0, 0), (1, 1)), smoothing_length=0.1, groups=[group])
    system.add_particles(
        group,
        np.array([[0.5, 0.5], [0.5, 0.5], [0.55, 0.5]]),
        np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 0.0]]),
    )
    system.compute_density()
    system.compute_acceleration()
    assert np.isfinite(system.accelerations()).all()
    rho = system.densities()
    assert rho[0] == pytest.approx(rho[1])


@pytest.mark.parametrize(("upper", "n"), [((0.6, 0.4), 1000), ((0.2, 0.15), 200)])
def test_mirror_walls_match_explicit_ghost_particles(precision, upper, n):
    """Wall images seen through the visitor equal a numpy sum over explicit image particles
    (the small tank fills its bucket table exactly, so an image's stencil at the table's end
    would read past it without the hash's padding)."""
    from oracle import acceleration_with_ghosts, density_with_ghosts

    rng = np.random.default_rng(9)
    group = two_groups()[0]
    lower = (0.0, 0.0)
    x = rng.uniform(0.0, 1.0, size=(n, 2)) * np.array(upper)
    x[:30, 0] = 0.0  # on the wall itself
    x[30:60, 1] = rng.uniform(0.0, 0.2 * H, 30)  # hugging the floor
    x[60:70] = rng.uniform(0.0, 0.5 * H, (10, 2))  # in the corner
    v = rng.normal(0.0, 1.0, size=x.shape)
    system = ParticleSystem(
        domain=(lower, upper),
        smoothing_length=H,
        gravity=(0.0, -9.81),
        groups=[group],
        wall_model="mirror",
    )
    system.add_particles(group, x, v)
    real = np.float32 if precision == "f32" else np.float64
    x = x.astype(real).astype(np.float64)
    v = v.astype(real).astype(np.float64)
    mass = np.full(len(x), group.particle_mass)
    system.compute_density()
    rho = system.densities().astype(np.float64)
    expected = density_with_ghosts(x, mass, H, lower, upper)
    assert np.max(np.abs(rho - expected) / expected) <= TOLERANCE[precision]
    system.compute_acceleration()
    ones = np.ones(len(x))
    expected_a, scale = acceleration_with_ghosts(
        x,
        v,
        rho,
        mass,
        1000.0 * ones,
        900.0 * ones,
        2.0 * ones,
        H,
        np.array([0.0, -9.81]),
        lower,
        upper,
    )
    error = np.linalg.norm(system.accelerations() - expected_a, axis=1) / scale
    assert np.max(error) <= TOLERANCE[precision]


def lattice_sums(ratio: float) -> tuple[float, float]:
    """On a unit square lattice with ``h = ratio`` spacings: the moment
    ``|sum_j V_j x_j d/dx W_spiky|`` with ``V_j = 1 / rho`` (1 for an exact discrete gradient)
    and the unit-mass poly6 density ``rho``."""
    k = int(np.ceil(ratio)) + 1
    ii, jj = np.meshgrid(np.arange(-k, k + 1), np.arange(-k, k + 1))
    x = np.stack([ii.ravel(), jj.ravel()], 1).astype(float)
    r = np.linalg.norm(x, axis=1)
    rho = (4 / (np.pi * ratio**8) * np.where(r < ratio, (ratio**2 - r**2) ** 3, 0)).sum()
    near = (r < ratio) & (r > 0)
    grad = -30 / (np.pi * ratio**5) * ((ratio - r[near]) ** 2 / r[near])[:, None] * -x[near]
    return float(abs(np.sum(x[near, 0] * grad[:, 0])) / rho), float(rho)


@pytest.mark.parametrize(("term", "factor"), [("method", 0.5), ("consistent", 1.0)])
def test_pressure_term_gradient_on_a_lattice(ti_f64, term, factor):
    """A linear pressure on a regular lattice: the method's ``p_i + p_j`` term gives half the
    gradient times the lattice moment ``M``; the consistent term gives ``M`` times it."""
    n, dx, k, rho0, slope = 30, 1.0 / 30, 1e5, 1000.0, 9810.0
    xs, ys = np.meshgrid(np.arange(n) * dx + dx / 2, np.arange(n) * dx + dx / 2)
    x = np.stack([xs.ravel(), ys.ravel()], 1)
    moment, unit_density = lattice_sums(2.1)
    group = LiquidGroup(
        name="w",
        reference_density=rho0,
        bulk_modulus=k,
        viscosity=0.0,
        particle_mass=rho0 * dx * dx / unit_density,
    )  # the lattice's own mass
    system = ParticleSystem(
        domain=((0, 0), (1, 1)),
        smoothing_length=2.1 * dx,
        gravity=(0, 0),
        groups=[group],
        pressure_term=term,
    )
    system.add_particles(group, x)
    system.compute_density()
    rho = rho0 + slope * (0.5 - x[:, 1]) / k  # p = slope (0.5 - y): grad p = -slope e_y
    slots = np.zeros(system.state.rho.shape)  # the fields' read-ahead slots stay zero
    slots[: len(x)] = rho[system.state.pid.to_numpy()[: len(x)]]
    system.state.rho.from_numpy(slots)
    system.compute_acceleration()
    centre = np.all(np.abs(x - 0.5) < 0.15, axis=1)
    a_y = system.accelerations()[centre, 1] * rho[centre]
    expected = factor * moment * slope
    np.testing.assert_allclose(a_y, expected, rtol=1e-3)
