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
