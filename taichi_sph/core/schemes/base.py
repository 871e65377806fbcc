"""What an SPH scheme declares, and the one generic step that runs it.

A scheme is a ``@ti.data_oriented`` class, built once per system from the liquids, the wall
model and its own options, and passed as a ``ti.template()`` to the generic kernels of
:mod:`taichi_sph.core.stepping`. It declares (class attributes unless noted):

- ``name``: the value of ``simulation.scheme`` that selects it;
- ``support_per_h``: the support radius in smoothing lengths; the spatial hash's cells and
  the neighbour visitor's cut-off are ``support_per_h * h`` (:meth:`support` in kernels);
- ``default_h_per_dx``: its smoothing length in particle spacings where a scene gives none;
- ``fields``: its own per-particle fields (:class:`~taichi_sph.core.fields.FieldSpec`);
- ``Options``: its table in a scene file (``[name]``), a :class:`~taichi_sph.core.validators.Strict`
  model with every default;
- ``wall_models``: the values of ``simulation.wall_model`` it understands;
- ``carries_solutes``: whether it carries solutes and solid (dissolving) liquids;
- ``static_flags``: the attributes, set from the groups, the wall model and the options, that
  its kernels are compiled with; two schemes with the same flags compare equal, so that
  Taichi reuses the kernels it compiled for one with the other;
- its particles beyond the liquids' (:meth:`wall_particles`), the initial values of its own
  fields (:meth:`initial_columns`), how the particle masses are chosen where a liquid gives
  none (``fits_masses``: the least-squares fit of the initial density, else
  :meth:`default_masses`), and its constants (``constant_names``, :meth:`constants`);
- :meth:`derived_columns`: per-group values it precomputes for the kernels;
- :meth:`step_limit` and :meth:`max_speed`: its stable time step and the speed that means a
  blow-up, and ``blow_up_hint``: the scene values to raise when a run outruns it;
- ``@ti.func`` members: :meth:`support`, the pair terms it hands to
  :func:`~taichi_sph.core.neighbours.for_each_neighbour`, ``advance_sorted`` (a whole step
  after the hash has sorted the particles into the buffers), and the phases of the method
  description that it can run one at a time (``density_phase``, ``acceleration_phase``).
"""

from collections.abc import Sequence
from typing import ClassVar

import numpy as np
import taichi as ti

from ..fields import FieldSpec
from ..hashing import BUCKETS
from ..liquid import LiquidGroup
from ..timestep import StepLimit
from ..validators import Strict


class NoOptions(Strict):
    """A scheme without options of its own."""


class Scheme:
    """The base of every scheme (see the module text); subclasses are ``@ti.data_oriented``."""

    name: ClassVar[str] = ""
    static_flags: ClassVar[tuple[str, ...]] = ()
    support_per_h: ClassVar[float] = 1.0
    cells_per_support: ClassVar[int] = 1  # the hash's cells are the support over this
    default_h_per_dx: ClassVar[float] = 2.0
    fields: ClassVar[tuple[FieldSpec, ...]] = ()
    Options: ClassVar[type[Strict]] = NoOptions
    wall_models: ClassVar[tuple[str, ...]] = ("reflect",)
    carries_solutes: ClassVar[bool] = True  # the generic step's solute terms (muller2003's)
    fits_masses: ClassVar[bool] = True
    needs_spacing: ClassVar[bool] = False
    constant_names: ClassVar[tuple[str, ...]] = ()
    mirror_walls = False  # whether the visitor adds mirror images across the box walls
    measures_floor_force = False  # whether it has a floor_force func (see Readout)
    # whether its pressure is the derivative of a stored energy, which its host method
    # elastic_energy(groups, rho, masses, group, conc) then gives (Müller 2003's pair
    # pressure, half a gradient, is not; see Readout)
    stores_elastic_energy: ClassVar[bool] = False
    blow_up_hint: ClassVar[str] = "the liquids' stiffness"  # what to raise past max_speed

    def __init__(self, groups: Sequence[LiquidGroup], wall_model: str | None = None, options=None):
        wall_model = wall_model or self.wall_models[0]  # the scheme's default
        if wall_model not in self.wall_models:
            raise ValueError(
                f"wall_model must be one of {self.wall_models} for scheme {self.name!r}, "
                f"got {wall_model!r}"
            )
        self.wall_model = wall_model
        self.options = options if options is not None else self.Options()

    def compile_key(self) -> tuple:
        """What the scheme's kernels are compiled with (see ``static_flags``)."""
        return (type(self), self.wall_model, *(getattr(self, f) for f in self.static_flags))

    def __eq__(self, other) -> bool:
        return isinstance(other, Scheme) and self.compile_key() == other.compile_key()

    def __hash__(self) -> int:
        return hash(self.compile_key())

    def hash_buckets(self, solutes: bool) -> int:
        """Buckets a particle of capacity that the spatial hash's table may take
        (:mod:`taichi_sph.core.hashing`; ``solutes``: whether the groups carry solutes or
        solids): the default 2."""
        return BUCKETS

    def prepare(self, spec, x: np.ndarray, group: np.ndarray) -> None:
        """Host-side values from the first build's particles (positions (N, 2), groups)."""

    def wall_particles(self, spec) -> np.ndarray:
        """Positions (M, 2) of the scheme's wall particles (none by default)."""
        return np.zeros((0, 2))

    def initial_columns(self, spec, x, group, n: int, solute=None) -> dict[str, np.ndarray]:
        """Initial values of the scheme's own input fields for all particles (the ``n`` fluid
        ones first, then the walls; ``solute``: every particle's ``C``, or ``phi`` of a
        solid's)."""
        return {}

    def default_masses(self, spec) -> np.ndarray:
        """Each group's particle mass where none is given and the masses are not fitted."""
        raise NotImplementedError

    def constants(self, spec) -> dict[str, float]:
        """The values of ``constant_names`` for the system ``spec``."""
        return {}

    def derived_columns(self, groups: Sequence[LiquidGroup], h: float) -> dict[str, list[float]]:
        """Per-group values (``{column: [value per group]}``) the kernels read as
        ``params.<column>[g]``."""
        return {}

    def derived_names(self) -> tuple[str, ...]:
        """The names of :meth:`derived_columns` (the same for any groups)."""
        return ()

    def step_limit(
        self, groups: Sequence[LiquidGroup], h: float, gravity: Sequence[float]
    ) -> StepLimit:
        """The stable time step at smoothing length ``h`` (m) and ``gravity`` (m/s^2)."""
        raise NotImplementedError

    def max_speed(self, groups: Sequence[LiquidGroup]) -> float:
        """A particle faster than this (m/s) means the run has blown up."""
        raise NotImplementedError

    @ti.func
    def weight(self, r2, h):
        """The scheme's smoothing function ``W`` at squared distance ``r2`` (1/m^2), for
        probes and diagnostics."""
        raise NotImplementedError

    @ti.func
    def sees(self, state: ti.template(), params: ti.template(), i, j):
        """Whether particles ``i`` and ``j`` see each other past the obstacles (always,
        unless the scheme says otherwise)."""
        return True

    @ti.func
    def solid_area(self, state: ti.template(), params: ti.template(), s):
        """``V_s`` of solid particle ``s`` in its dissolution flux (its ``vol``)."""
        return state.vol[s]

    @ti.func
    def support(self, params: ti.template()):
        """The support radius (m)."""
        return self.support_per_h * params.h[None]
