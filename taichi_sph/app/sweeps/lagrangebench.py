"""What LagrangeBench (its 0.2.0 loader ``H5Dataset``, runner and dataset generator) assumes of
a dataset, as constants, checks and helpers for :mod:`.dataset`.

- **Particle types** have fixed meanings (its ``NodeType``): 0 fluid, 1 solid wall, 2 moving
  wall. Walls are kinematic: left out of the loss and given their true positions in rollouts.
  Every liquid here is fluid; the tank walls, the obstacles and solid groups (salt) are solid
  walls. Which liquid a particle belongs to is a dataset of its own (``liquid``).
- **One sequence length per split**, read from its first trajectory, so every trajectory has
  as many frames. A training window takes ``input_seq_length + 1 + pushforward`` frames (10 at
  its defaults 6 and 3), a validation or test window ``input_seq_length + n_rollout_steps``
  (26 at 6 and 20); fewer fail its loader's assertion.
- **All three splits** are opened, so none may be empty.
- **One frame interval** ``dt * write_every``, one ``dx``, ``bounds``, connectivity radius and
  external force for the whole dataset.
- **Positions in** ``[0, box)``: its neighbour search is given only the box
  ``bounds[:, 1] - bounds[:, 0]``, so the dataset's coordinates are the scene's less ``origin``
  (one spacing beyond the tank's lower corner) and its bounds run from 0 to the tank's size
  plus a spacing on each side: the wall particles, half a spacing outside the walls, and a
  particle exactly on an upper wall are inside.
- **Statistics** as its generator computes them: over every split, fluid particles only, the
  velocity ``x[t+1] - x[t]`` and acceleration ``x[t+1] - 2 x[t] + x[t-1]`` (per saved frame);
  the mean is the mean of the trajectories' means, the standard deviation the square root of
  the mean of their mean squared deviations, and a standard deviation below ``1e-7`` is 1.
- **Connectivity radius**: its own 2D datasets use about 1.45 spacings (about 6 neighbours);
  the solvers here interact over ``h`` = 2.1 (Müller 2003) or 3 (delta-SPH, ``2 h`` at 1.5)
  spacings. The dataset takes LagrangeBench's 1.45 unless told otherwise (``--connectivity-
  radius``) and records the solver's ``smoothing_length`` beside it.
"""

from __future__ import annotations

import math

import numpy as np

FLUID, SOLID_WALL = 0, 1
"""LagrangeBench's particle type codes used here (it also has 2, a moving wall)."""
INPUT_SEQ_LENGTH = 6
"""Its default number of input positions."""
PUSHFORWARD_STEPS = 3
"""Its default largest pushforward unroll during training."""
ROLLOUT_STEPS = 20
"""Its default number of rollout steps in validation and testing."""
TRAIN_FRAMES = INPUT_SEQ_LENGTH + 1 + PUSHFORWARD_STEPS
EVAL_FRAMES = INPUT_SEQ_LENGTH + ROLLOUT_STEPS
CONNECTIVITY_SPACINGS = 1.45
"""Its own 2D datasets' connectivity radius, in particle spacings."""
STD_FLOOR = 1e-7
"""A standard deviation below this is written as 1, as its generator does."""
SAME = 1e-9
"""Relative difference below which two members' frame intervals are the same."""


class DatasetError(ValueError):
    """A dataset that LagrangeBench would misread, with a one-line reason."""


def frames_needed(frames: int, fps: float, duration: float) -> None:
    """Refuse trajectories too short for LagrangeBench's default windows."""
    if frames < EVAL_FRAMES:
        need = math.ceil((EVAL_FRAMES - 1) / fps * 1000) / 1000
        raise DatasetError(
            f"a LagrangeBench dataset needs at least {EVAL_FRAMES} frames per run "
            f"({INPUT_SEQ_LENGTH} inputs + {ROLLOUT_STEPS} rollout steps in validation and "
            f"testing; {TRAIN_FRAMES} in training), and these runs have {frames} ({duration:g} s "
            f"at {fps:g} frames per second): make simulation.duration at least {need:g} s"
        )


MIN_MEMBERS = 3
"""Members a dataset needs: one each for training, validation and testing."""


def members_needed(count: int) -> None:
    """Refuse a dataset with an empty split."""
    if count < MIN_MEMBERS:
        raise DatasetError(
            f"a LagrangeBench dataset needs at least 3 finished members (one or more each for "
            f"training, validation and testing, which take 10 % each); this one has {count}"
        )


def shared_record(frame_interval: float, frames: int, dx: float, lower, upper, gravity) -> dict:
    """What one dataset holds once, of one member (compared by :func:`check_shared`)."""
    return {
        "frame_interval": frame_interval,
        "frames": frames,
        "dx": dx,
        "bounds": [list(lower), list(upper)],
        "gravity": list(gravity),
    }


def check_shared(records: dict[int, dict]) -> None:
    """Refuse members whose :func:`shared_record` differ, naming the keys."""
    first = min(records)
    differ = []
    for key in records[first]:
        ref = np.asarray(records[first][key], dtype=np.float64)
        for m, record in records.items():
            value = np.asarray(record[key], dtype=np.float64)
            if value.shape != ref.shape or not np.allclose(value, ref, rtol=SAME, atol=0):
                differ.append(f"{key} ({_show(ref)} in member {first}, {_show(value)} in {m})")
                break
    if differ:
        raise DatasetError(
            "the members differ in what one LagrangeBench dataset shares: " + "; ".join(differ)
        )


def _show(value: np.ndarray) -> str:
    return f"{float(value):g}" if value.ndim == 0 else str(np.round(value, 9).tolist())


def wall_points(lower, upper, spacing: float, segments: list[np.ndarray]) -> np.ndarray:
    """Solid-wall particles (W, 2): one row half a spacing outside each tank wall (the first
    row of the delta-SPH wall lattice, corners filled) and every obstacle segment sampled at
    most a spacing apart, ends included, points shared by two segments once."""
    from ...core.schemes.delta_setup import wall_lattice

    points = [wall_lattice(lower, upper, spacing, 1)]
    obstacle = []
    for seg in segments:
        for a, b in np.asarray(seg, dtype=np.float64).reshape(-1, 2, 2):
            n = max(1, math.ceil(np.linalg.norm(b - a) / spacing - 1e-9))
            t = np.linspace(0.0, 1.0, n + 1)[:, None]
            obstacle.append(a + t * (b - a))
    if obstacle:
        joined = np.concatenate(obstacle)
        _, first = np.unique(np.round(joined / spacing, 6), axis=0, return_index=True)
        points.append(joined[np.sort(first)])
    return np.concatenate(points)


def statistics(trajectories: list[tuple[np.ndarray, np.ndarray]]) -> dict[str, list[float]]:
    """``vel_mean``, ``vel_std``, ``acc_mean``, ``acc_std`` of ``(position (T, N, 2), type
    (N,))`` pairs, as LagrangeBench's generator computes them (see the module text)."""
    vels = [np.diff(p[:, t == FLUID].astype(np.float64), axis=0) for p, t in trajectories]
    accs = [np.diff(v, axis=0) for v in vels]
    vel_mean = np.mean([v.mean(axis=(0, 1)) for v in vels], axis=0)
    acc_mean = np.mean([a.mean(axis=(0, 1)) for a in accs], axis=0)
    vel_std = np.mean([np.square(v - vel_mean).mean(axis=(0, 1)) for v in vels], axis=0) ** 0.5
    acc_std = np.mean([np.square(a - acc_mean).mean(axis=(0, 1)) for a in accs], axis=0) ** 0.5
    vel_std = np.where(vel_std < STD_FLOOR, 1.0, vel_std)
    acc_std = np.where(acc_std < STD_FLOOR, 1.0, acc_std)
    return {
        "vel_mean": vel_mean.tolist(),
        "vel_std": vel_std.tolist(),
        "acc_mean": acc_mean.tolist(),
        "acc_std": acc_std.tolist(),
    }


FORCE_PY = '''"""External force of this dataset for LagrangeBench: the scene's gravity, {g} m/s^2,
the same at every position and time (written by taichi_sph)."""

try:
    import jax.numpy as jnp
except ImportError:  # read without JAX: numpy has the same call
    import numpy as jnp

GRAVITY = ({gx!r}, {gy!r})


def force_fn(r, t=None, **kwargs):
    """The acceleration (2,) of a particle at position ``r`` (2,) in m/s^2."""
    return jnp.array(GRAVITY)
'''


def force_source(gravity) -> str:
    """The text of ``force.py`` for ``gravity`` (gx, gy) in m/s^2."""
    gx, gy = (float(g) for g in gravity)
    return FORCE_PY.format(g=[gx, gy], gx=gx, gy=gy)
