"""The finished members' trajectories as an ML training dataset that LagrangeBench reads right
(what it assumes is :mod:`.lagrangebench`).

``dataset/train.h5``, ``valid.h5`` and ``test.h5`` hold one group per trajectory (``00000``,
``00001``, ...) with

- ``position`` (frames, particles, 2; float32, m): the scene's particles, then the solid-wall
  particles (constant), in the dataset's coordinates: the scene's less ``metadata["origin"]``;
- ``particle_type`` (particles,): LagrangeBench's codes, 0 for every liquid, 1 for the tank
  walls, obstacles and solid groups (salt: it stays in place while it dissolves);
- ``liquid`` (particles,): the particle's liquid, an index into ``metadata["liquids"]``, -1
  for a wall particle;

and the attribute ``member``, the sweep member. ``dataset/metadata.json`` has LagrangeBench's
keys (``dim``, ``dx``, ``dt``, ``write_every``, ``bounds``, ``default_connectivity_radius``,
``num_particles_max``, ``periodic_boundary_conditions``, ``sequence_length_SPLIT`` = frames - 1
and ``num_trajs_SPLIT`` as its generator counts them, ``vel_mean``, ``vel_std``, ``acc_mean``,
``acc_std``) and this project's: ``origin``, ``liquids``, ``particle_types``,
``smoothing_length``, ``connectivity_radius_spacings``, ``gravity``, ``members`` (by split) and
``solver_dt`` (each member's step). When members' steps differ (``dt = "auto"`` follows the
viscosity) but their frame interval is the same, ``dt`` is the frame interval and
``write_every`` 1: LagrangeBench uses only their product. ``dataset/force.py`` has
``force_fn``, the scene's gravity.

The split is by member (a trajectory never straddles two splits), shuffled with the sweep's
seed: 10 % of the members (at least one each) for validation and for testing, the rest for
training; a dataset needs at least three finished members.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ...outputs.jsonio import atomic_write, write_json
from . import lagrangebench as lb

FORMATS = ("lagrangebench",)
SPLITS = ("train", "valid", "test")
HELD_OUT_FRACTION = 0.1
"""Share of the members in the validation split and, again, in the test split."""
TRAJECTORY = "trajectory.npz"
"""A member's positions for a dataset, in its folder (see :func:`trajectory_arrays`)."""
TRAJECTORY_VERSION = 2
"""Layout of a member's ``trajectory.npz`` (2: LagrangeBench codes, liquids, wall particles)."""


def split_members(members: list[int], seed: int) -> dict[str, list[int]]:
    """Members by split (see the module text)."""
    order = list(np.random.default_rng(seed).permutation(sorted(members)))
    held = 0 if len(order) < lb.MIN_MEMBERS else max(1, round(HELD_OUT_FRACTION * len(order)))
    return {
        "valid": sorted(int(m) for m in order[:held]),
        "test": sorted(int(m) for m in order[held : 2 * held]),
        "train": sorted(int(m) for m in order[2 * held :]),
    }


def check_plan(spec) -> None:
    """Before a sweep with a dataset runs: enough members, long enough runs, and members that
    agree on what the dataset shares (members whose parameters are bad are left to fail)."""
    from ...scene.build import frame_count, frame_interval
    from ...scene.errors import ConfigError
    from ...scene.loading import load_scene

    lb.members_needed(len(spec.members()))
    records, first = {}, None
    for index, values in enumerate(spec.members()):
        try:
            scene = load_scene(spec.scene, spec.overrides(values))
        except ConfigError:
            continue
        first = first or scene
        sim, domain = scene.simulation, scene.domain
        records[index] = lb.shared_record(
            frame_interval(scene),
            frame_count(scene, None),
            sim.particle_spacing,
            domain.lower,
            domain.upper,
            sim.gravity,
        )
    if records:
        frames = records[min(records)]["frames"]
        lb.frames_needed(frames, first.render.fps, first.simulation.duration)
        lb.check_shared(records)


def trajectory_arrays(scene, positions: list[np.ndarray], groups: np.ndarray, derived: dict):
    """What a member keeps for a dataset (``trajectory.npz``): its particles' positions at
    every frame, their liquids and LagrangeBench codes, and the solid-wall particles."""
    from ...scene.shapes import scene_obstacles

    solid = np.array([liquid.solid for liquid in scene.liquids], dtype=bool)
    segments = [o.segments for o in scene_obstacles(scene)]
    sim = scene.simulation
    return {
        "version": np.int64(TRAJECTORY_VERSION),
        "position": np.stack(positions).astype(np.float32),  # (frames, particles, 2)
        "liquid": groups.astype(np.int32),
        "particle_type": np.where(solid[groups], lb.SOLID_WALL, lb.FLUID).astype(np.int32),
        "wall_position": lb.wall_points(
            scene.domain.lower, scene.domain.upper, sim.particle_spacing, segments
        ),
        "dt": np.float64(derived["dt"]),
        "steps_per_frame": np.int64(derived["steps_per_frame"]),
    }


def has_trajectory(folder: Path) -> bool:
    """Whether ``folder`` holds a trajectory of the current layout."""
    try:
        with np.load(Path(folder) / TRAJECTORY) as f:
            return int(f["version"]) == TRAJECTORY_VERSION
    except (OSError, KeyError, ValueError):
        return False


def _member(folder: Path) -> dict:
    with np.load(folder / TRAJECTORY) as f:
        t = {k: f[k] for k in f.files}
    config = json.loads((folder / "config.json").read_text())
    sim, domain = config["simulation"], config["domain"]
    t["record"] = lb.shared_record(
        float(t["dt"]) * int(t["steps_per_frame"]),
        t["position"].shape[0],
        sim["particle_spacing"],
        domain["lower"],
        domain["upper"],
        sim["gravity"],
    )
    t["config"] = config
    return t


def _dataset_arrays(t: dict, origin: np.ndarray, box: np.ndarray) -> dict[str, np.ndarray]:
    walls = np.broadcast_to(t["wall_position"], (len(t["position"]), *t["wall_position"].shape))
    position = (np.concatenate([t["position"], walls], axis=1) - origin).astype(np.float32)
    if not np.all((position >= 0) & (position < box)):
        raise lb.DatasetError("a particle left the tank: the dataset's bounds would not hold it")
    n_walls = len(t["wall_position"])
    return {
        "position": position,
        "particle_type": np.concatenate([t["particle_type"], np.full(n_walls, lb.SOLID_WALL)]),
        "liquid": np.concatenate([t["liquid"], np.full(n_walls, -1)]).astype(np.int32),
    }


def write_lagrangebench(
    out: Path,
    folders: dict[int, Path],
    seed: int,
    name: str,
    connectivity_spacings: float = lb.CONNECTIVITY_SPACINGS,
) -> Path:
    """Write the dataset of the members ``{index: folder}`` (each with a trajectory) into
    ``out / "dataset"`` and return that folder; :class:`lagrangebench.DatasetError` when
    LagrangeBench would misread it (too few members, members that differ)."""
    import h5py

    lb.members_needed(len(folders))
    members = {m: _member(Path(folders[m])) for m in sorted(folders)}
    lb.check_shared({m: t["record"] for m, t in members.items()})
    first = members[min(members)]
    config, record = first["config"], first["record"]
    dx = record["dx"]
    lower, upper = (np.asarray(b, dtype=np.float64) for b in record["bounds"])
    origin = lower - dx
    box = upper - lower + 2 * dx
    target = out / "dataset"
    target.mkdir(parents=True, exist_ok=True)
    splits = split_members(list(members), seed)
    kept = []
    for split in SPLITS:
        tmp = target / f"{split}.h5.tmp"
        with h5py.File(tmp, "w") as f:
            for k, m in enumerate(splits[split]):
                arrays = _dataset_arrays(members[m], origin, box)
                group = f.create_group(f"{k:05d}")
                for key, value in arrays.items():
                    group.create_dataset(key, data=value)
                group.attrs["member"] = m
                kept.append((arrays["position"], arrays["particle_type"]))
        tmp.replace(target / f"{split}.h5")
    steps = {m: (float(t["dt"]), int(t["steps_per_frame"])) for m, t in members.items()}
    dt, write_every = steps[min(steps)]
    if len(set(steps.values())) > 1:  # same frame interval (checked), different steps
        dt, write_every = record["frame_interval"], 1
    metadata = {
        "case": name,
        "solver": f"taichi_sph ({config['simulation']['scheme']})",
        "dim": 2,
        "dx": dx,
        "dt": dt,
        "write_every": write_every,
        "t_end": config["simulation"]["duration"],
        "bounds": [[0.0, float(box[0])], [0.0, float(box[1])]],
        "origin": origin.tolist(),
        "default_connectivity_radius": connectivity_spacings * dx,
        "connectivity_radius_spacings": connectivity_spacings,
        "smoothing_length": config["derived"]["smoothing_length"],
        "num_particles_max": max(len(p[0]) for p, _ in kept),
        "periodic_boundary_conditions": [False, False],
        "gravity": list(record["gravity"]),
        "liquids": {str(k): liquid["name"] for k, liquid in enumerate(config["liquids"])},
        "particle_types": {
            str(lb.FLUID): "fluid (every liquid)",
            str(lb.SOLID_WALL): "solid wall (tank walls, obstacles, solid groups)",
        },
        **lb.statistics(kept),
        "members": splits,
        "solver_dt": {str(m): s[0] for m, s in steps.items()},
    }
    for split in SPLITS:
        metadata[f"num_trajs_{split}"] = len(splits[split])
        metadata[f"sequence_length_{split}"] = record["frames"] - 1
    write_json(target / "metadata.json", metadata)
    source = lb.force_source(record["gravity"])
    atomic_write(target / "force.py", lambda f: f.write(source.encode()))
    return target
