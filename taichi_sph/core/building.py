"""Building a system's device state: taken over from a finished system of the same shape, or
made afresh; then the particles' upload, the mass fit and the solute Laplacian's calibration.

Taichi compiles every kernel afresh for each set of fields it is given, and a step kernel
takes longer to compile than thousands of steps of a small system take to run. So a device
state whose system is gone is kept (:func:`release`) for the next system of the same shape
(:func:`acquire`): the same scheme flags, particle count, groups' count, tank, smoothing length,
obstacle counts and hash layout. That system reuses the compiled kernels; its results are the
same bits as on a fresh state, since everything it reads is written again.
"""

import numpy as np

from . import hashing, runtime, stepping
from .device import DeviceState
from .hashing import SpatialHash
from .masses import fit_masses

IDLE_BYTES = 256 * 1024**2
"""Most memory that device states of finished systems keep while they wait for reuse."""


def shape_key(scheme, groups, n, h, lower, upper, obstacles, n_walls=0) -> tuple:
    """What a device state is built for, beyond the values its fields hold."""
    solutes = any(g.solid or g.has_solutes for g in groups)
    return (
        runtime.generation(),
        scheme.compile_key(),
        int(n),
        int(n_walls),
        len(groups),
        any(g.solid for g in groups),
        solutes,
        float(h),
        tuple(map(float, lower)),
        tuple(map(float, upper)),
        sum(len(o.segments) for o in obstacles),
        sum(o.box is not None for o in obstacles),
        hashing.scan_strategy(
            SpatialHash.table_size_for(
                max(n + n_walls, 1),
                lower,
                upper,
                h * scheme.support_per_h / scheme.cells_per_support,
                scheme.cells_per_support,
                scheme.hash_buckets(solutes),
            )
        ),
    )


_idle: dict[tuple, list[DeviceState]] = {}


def acquire(
    scheme, groups, *, n, h, gravity, lower, upper, obstacles, n_walls=0, constants=None
) -> DeviceState:
    """A device state for a new system: one that a finished system of the same shape left,
    or a new one."""
    key = shape_key(scheme, groups, n, h, lower, upper, obstacles, n_walls)
    waiting = _idle.get(key)
    if waiting:
        device = waiting.pop()
        device.reuse(scheme, groups, gravity, obstacles, constants)
        return device
    kw = {"n": n, "h": h, "gravity": gravity, "lower": lower, "upper": upper}
    device = DeviceState(
        scheme, groups, obstacles=obstacles, n_walls=n_walls, constants=constants, **kw
    )
    device.key = key
    return device


def release(device: DeviceState) -> None:
    """Keep ``device`` for reuse (its system is gone), within :data:`IDLE_BYTES`."""
    for key in [k for k in _idle if k[0] != runtime.generation()]:
        del _idle[key]  # Taichi restarted: those fields no longer exist
    if device.key[0] != runtime.generation():
        return
    _idle.setdefault(device.key, []).append(device)
    waiting = [d for ds in _idle.values() for d in ds]
    while sum(d.bytes() for d in waiting) > IDLE_BYTES and waiting:
        oldest = waiting.pop(0)
        _idle[oldest.key].remove(oldest)
        oldest.destroy()


def build_device(spec, scheme, host: dict, masses: np.ndarray, laplacian_scale: float | None):
    """A :class:`DeviceState` of the particles ``host`` (arrays ``x``, ``v``, ``group``,
    ``solute`` by id) and the scheme's wall particles after them, for the system ``spec`` and
    ``scheme``, with the groups' ``masses`` chosen where they are NaN (fitted,
    :func:`~taichi_sph.core.masses.fit_masses`, or the scheme's defaults) and, with solutes,
    the Laplacian's scale calibrated unless given; returns ``(device, masses, scale)``."""
    n = len(host["x"])
    scheme.prepare(spec, host["x"], host["group"])
    walls = scheme.wall_particles(spec)
    x = np.concatenate([host["x"], walls])
    group = np.concatenate([host["group"], np.zeros(len(walls), np.int32)])
    device = acquire(
        scheme,
        spec.groups,
        n=n,
        n_walls=len(walls),
        h=spec.h,
        gravity=spec.gravity,
        lower=spec.lower,
        upper=spec.upper,
        obstacles=spec.obstacles,
        constants=scheme.constants(spec),
    )
    v = np.concatenate([host["v"], np.zeros_like(walls)])
    solute = np.concatenate([host["solute"], np.zeros(len(walls))])
    extra = scheme.initial_columns(spec, x, group, n, solute)
    device.upload(x, v, group, solute, spec.solid_groups, extra)
    if np.any(np.isnan(masses)) and not scheme.fits_masses:
        masses = np.where(np.isnan(masses), scheme.default_masses(spec), masses)
    if np.any(np.isnan(masses)):
        own = host["group"][:, None] == np.arange(len(spec.groups))[None, :]
        rho0 = np.array([g.reference_density for g in spec.groups])
        unit = device.unit_density()[:, None] * own
        masses = fit_masses(unit, host["group"], rho0, masses)
    device.load_parameters(masses)
    if spec.solutes:
        if laplacian_scale is None:
            laplacian_scale = _laplacian_calibration(device, spec, host["group"])
        device.load_parameters(masses, laplacian_scale)
    device.sum_density()  # every reader sees the densities the first step starts from
    return device, masses, laplacian_scale


def _laplacian_calibration(device: DeviceState, spec, group_of: np.ndarray) -> float:
    """The solute Laplacian's scale ``1 / M`` from the initial liquid particles' moments
    (:mod:`taichi_sph.core.solutes`)."""
    device.sum_density()  # the areas the moments need
    device.run_phase(stepping.laplacian_moments)
    moments = device.arrays()["rate"].astype(np.float64)
    liquid = ~spec.solid_groups[group_of]
    median = float(np.median(moments[liquid])) if np.any(liquid) else 1.0
    return 1.0 / median if median > 0 else 1.0
