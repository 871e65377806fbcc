"""Building a :class:`~taichi_sph.ParticleSystem`'s Taichi fields from the particles added to
it: allocation (and growth, when particles are added to a built system), the parameters, the
fitted particle masses and the solute Laplacian's scale.

:class:`FieldAllocation` is the base class that gives :class:`~taichi_sph.ParticleSystem` this
part; it keeps ``_state``, ``_model``, ``_hash`` and ``_n`` from what the system holds on the
host (``_pending_*``, ``_masses``, ``groups``, the walls and ``smoothing_length``), and calls
the system's ``compute_density`` for the fits.
"""

from __future__ import annotations

import numpy as np

from .masses import fit_masses
from .readout import StateReadout
from .solutes import laplacian_moments, refresh_masses
from .spatial_hash import SpatialHash
from .state import DIM, Model, ParticleState


class FieldAllocation(StateReadout):
    """The fields of a particle system, built on first use (see the module text)."""

    def _pull_back(self) -> None:
        """Move live particles back to host arrays and free the fields (to grow them)."""
        x, v, g = self.positions(), self.velocities(), self.group_ids()
        c = self._solute_column()
        self._free()
        self._pending_x.insert(0, x)
        self._pending_v.insert(0, v)
        self._pending_g.insert(0, g)
        self._pending_c.insert(0, c)
        self._n = 0

    def _free(self) -> None:
        for part in (self._state, self._hash, self._model):
            if part is not None:
                part.destroy()
        self._state = self._hash = self._model = None
        self._hash_current = False

    def _ensure_ready(self) -> None:
        if self._state is not None and not self._pending_x:
            return
        if self._state is not None:
            self._pull_back()
        x = np.concatenate(self._pending_x) if self._pending_x else np.zeros((0, DIM))
        v = np.concatenate(self._pending_v) if self._pending_v else np.zeros((0, DIM))
        g = np.concatenate(self._pending_g) if self._pending_g else np.zeros(0, np.int32)
        c = np.concatenate(self._pending_c) if self._pending_c else np.zeros(0)
        self._pending_x, self._pending_v, self._pending_g, self._pending_c = [], [], [], []
        n = len(x)
        real = np.float64 if self._runtime.precision == "f64" else np.float32
        cap = max(n, 1)
        self._state = ParticleState(cap, solutes=self.solutes)
        self._model = Model(
            len(self.groups),
            mirror_walls=self.wall_model.startswith("mirror"),
            no_slip=self.wall_model == "mirror_no_slip",
            consistent_pressure=self.pressure_term == "consistent",
            solutes=self.solutes,
            solids=self.solids,
            number_density=any(gr.solutal_expansion > 0 for gr in self.groups),
        )
        self._hash = SpatialHash(cap, self.lower, self.upper, self.smoothing_length)
        pad = cap - n
        self._state.x.from_numpy(np.pad(x, ((0, pad), (0, 0))).astype(real))
        self._state.v.from_numpy(np.pad(v, ((0, pad), (0, 0))).astype(real))
        self._state.group.from_numpy(np.pad(g, (0, pad)).astype(np.int32))
        self._state.pid.from_numpy(np.arange(cap, dtype=np.int32))
        if self.solutes:
            solid = self._solid_groups[g]
            conc = np.pad(np.where(solid, 0.0, c), (0, pad)).astype(real)
            phi = np.pad(np.where(solid, c, 1.0), (0, pad), constant_values=1.0).astype(real)
            self._state.conc.from_numpy(conc)
            self._state.phi.from_numpy(phi)
        self._n = n
        self._hash_current = False
        self._load_model(np.nan_to_num(self._masses, nan=0.0))
        self._resolve_masses(g)
        if self.solutes:
            self._calibrate_laplacian(g)

    def _load_model(self, masses: np.ndarray) -> None:
        self._load_parameters(masses)
        if self.solutes and self._n:
            refresh_masses(self._state, self._model, self._n)

    def _load_parameters(self, masses: np.ndarray) -> None:
        self._model.load(
            mass=masses,
            rho0=[gr.reference_density for gr in self.groups],
            k=[gr.bulk_modulus for gr in self.groups],
            mu=[gr.effective_viscosity(self.smoothing_length) for gr in self.groups],
            h=self.smoothing_length,
            gravity=self.gravity,
            lower=self.lower,
            upper=self.upper,
            solutes={
                "diffusivity": [gr.diffusivity for gr in self.groups],
                "expansion": [gr.solutal_expansion for gr in self.groups],
                "solid": [int(gr.solid) for gr in self.groups],
                "saturation": [gr.saturation for gr in self.groups],
                "dissolution": [gr.dissolution_rate for gr in self.groups],
            },
        )

    def _resolve_masses(self, group_of: np.ndarray) -> None:
        """Fit the masses left unset (:func:`~taichi_sph.masses.fit_masses`). Every particle's
        density is its own group's mass times the unit-mass density ``delta_i`` (with one
        group trivially; with several by the number-density form of :mod:`~taichi_sph.physics`),
        so ``S_ig = delta_i`` where ``g`` is ``i``'s group and 0 elsewhere."""
        if not np.any(np.isnan(self._masses)):
            return
        self._load_model(np.ones(len(self.groups)))
        delta = self._density_by_id()
        own = group_of[:, None] == np.arange(len(self.groups))[None, :]
        rho0 = np.array([g.reference_density for g in self.groups])
        self._masses = fit_masses(delta[:, None] * own, group_of, rho0, self._masses)
        self._load_model(np.nan_to_num(self._masses, nan=0.0))

    def _calibrate_laplacian(self, group_of: np.ndarray) -> None:
        """Set the solute Laplacian's scale ``1 / M`` from the initial liquid particles
        (:mod:`taichi_sph.solutes`); kept from the first build of the system."""
        if self._laplacian_scale is None:
            self.compute_density()  # with the pressures and areas the moments need
            laplacian_moments(self._state, self._model, self._hash, self._n)
            moments = self._by_id(self._state.rate.to_numpy()[: self._n]).astype(np.float64)
            liquid = ~self._solid_groups[group_of]
            median = float(np.median(moments[liquid])) if np.any(liquid) else 1.0
            self._laplacian_scale = 1.0 / median if median > 0 else 1.0
        self._model.laplacian_scale[None] = self._laplacian_scale

    def _density_by_id(self) -> np.ndarray:
        self.compute_density()
        return self.densities().astype(np.float64)
