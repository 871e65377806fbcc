"""The public Python API: names, construction checks, stable ids, growing a running system."""

import numpy as np
import pytest

import taichi_sph
from taichi_sph import Liquid, LiquidGroup, ParticleSystem


def water(**kw):
    args = {"name": "water", "reference_density": 1000.0, "bulk_modulus": 400.0, "viscosity": 5.0}
    return LiquidGroup(**{**args, **kw})


def test_public_names():
    assert {"LiquidGroup", "ParticleSystem", "Liquid", "init"} <= set(taichi_sph.__all__)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"reference_density": 0.0}, "reference_density must be > 0"),
        ({"bulk_modulus": -1.0}, "bulk_modulus must be > 0"),
        ({"viscosity": -1.0}, "viscosity must be >= 0"),
        ({"particle_mass": 0.0}, "particle_mass must be > 0"),
        ({"colour": "teal"}, "colour must be"),
    ],
)
def test_liquid_group_rejects_bad_values(kwargs, message):
    with pytest.raises(ValueError, match=message):
        water(**kwargs)


def test_system_rejects_bad_construction(ti_f32):
    with pytest.raises(ValueError, match="smoothing_length"):
        ParticleSystem(domain=((0, 0), (1, 1)), smoothing_length=-1.0, groups=[water()])
    with pytest.raises(ValueError, match="upper corner"):
        ParticleSystem(domain=((0, 0), (0, 1)), smoothing_length=0.1, groups=[water()])
    with pytest.raises(ValueError, match="wall_restitution"):
        ParticleSystem(
            domain=((0, 0), (1, 1)), smoothing_length=0.1, groups=[water()], wall_restitution=2.0
        )
    system = ParticleSystem(domain=((0, 0), (1, 1)), smoothing_length=0.1, groups=[water()])
    with pytest.raises(ValueError, match="outside the domain"):
        system.add_particles("water", np.array([[0.5, 1.5]]))
    with pytest.raises(ValueError, match="no group named"):
        system.add_particles("oil", np.array([[0.5, 0.5]]))


def test_liquid_record_and_growing_a_running_system(ti_f32):
    group = water(particle_mass=1.0)
    system = ParticleSystem(domain=((0, 0), (1, 1)), smoothing_length=0.1, groups=[group])
    ids = system.add_particles(
        group, np.array([[0.2, 0.5], [0.8, 0.5]]), np.array([[1.0, 0.0], [0.0, 0.0]])
    )
    assert ids.tolist() == [0, 1]
    system.step(1e-3)
    more = system.add_particles(group, np.array([[0.5, 0.9]]))
    assert more.tolist() == [2] and system.n_particles == 3
    system.step(1e-3)
    record = system.liquid(0)
    assert isinstance(record, Liquid) and record.group == "water"
    assert record.position[0] == pytest.approx(0.2 + 2e-3, abs=1e-5)
    assert system.positions()[2][1] < 0.9  # the new particle falls


def test_momentum_and_energies_match_their_definitions(ti_f64):
    rng = np.random.default_rng(2)
    group = water(particle_mass=0.7)
    system = ParticleSystem(
        domain=((0, 0), (1, 1)), smoothing_length=0.05, gravity=(0.5, -9.81), groups=[group]
    )
    x, v = rng.uniform(0.1, 0.9, (50, 2)), rng.normal(size=(50, 2))
    system.add_particles(group, x, v)
    system.compute_density()  # reorders the particles: sums must not depend on it
    assert system.total_momentum() == pytest.approx(0.7 * v.sum(axis=0), rel=1e-12)
    assert system.kinetic_energy() == pytest.approx(0.5 * 0.7 * np.sum(v * v), rel=1e-12)
    assert system.potential_energy() == pytest.approx(-0.7 * np.sum(x @ [0.5, -9.81]), rel=1e-12)
    assert system.total_mass() == pytest.approx(0.7 * 50, rel=1e-15)
    assert system.max_speed() == pytest.approx(np.linalg.norm(v, axis=1).max(), rel=1e-12)
