"""How LagrangeBench 0.2.0 reads a dataset, rewritten from its source with numpy and h5py only
(the library itself needs JAX and PyTorch to import). Each rule names where it comes from:

- ``data/data.py``, ``H5Dataset``: loads ``force.py``'s ``force_fn`` if there is one; takes the
  trajectory keys of the split file and one ``sequence_length`` from ``00000/position``; in
  training a sample is a window of ``input_seq_length + 1 + extra_seq_length`` frames, with
  ``sequence_length - subseq_length + 1`` windows per trajectory; in validation and testing
  ``extra_seq_length`` must be positive and each trajectory is cut into
  ``sequence_length // (input_seq_length + extra_seq_length)`` pieces; both assert
  ``sequence_length >= subseq_length``. A sample is ``(positions (particles, frames, dim),
  particle_type)``.
- ``runner.py``, ``setup_data``: opens all three splits, training with the largest pushforward
  unroll (3 by default) and the others with ``n_rollout_steps`` (20); ``train/trainer.py``
  asserts the rollout fits the validation windows.
- ``utils.py``, ``NodeType`` and ``get_kinematic_mask``: 0 fluid, 1 solid wall, 2 moving wall,
  -1 padding; walls and padding are kinematic.
- ``runner.py`` and ``case_setup/case.py``: the neighbour search gets the box
  ``bounds[:, 1] - bounds[:, 0]``, in free space, so positions must lie in ``[0, box)``;
  ``case_setup/features.py``: the ``bound`` feature is the distance to the lower and upper bounds
  over the connectivity radius, clipped to [-1, 1]; ``force_fn`` is applied per particle.
- ``data_gen/lagrangebench_data/gen_dataset.py``, ``compute_statistics_h5``: two passes over every
  split, fluid particles only, means of the trajectories' means, standard deviations below
  1e-7 set to 1.
"""

import bisect
import importlib.util
import json
from pathlib import Path

import h5py
import numpy as np

PAD, FLUID, SOLID_WALL, MOVING_WALL = -1, 0, 1, 2
INPUT_SEQ_LENGTH, PUSHFORWARD_UNROLL, N_ROLLOUT_STEPS = 6, 3, 20


class H5Dataset:
    def __init__(self, split, path, input_seq_length=INPUT_SEQ_LENGTH, extra_seq_length=0):
        path = Path(path)
        assert split in ("train", "valid", "test")
        assert input_seq_length > 1
        self.file_path = path / f"{split}.h5"
        self.input_seq_length = input_seq_length
        self.external_force_fn = None
        force = path / "force.py"
        if force.exists():
            spec = importlib.util.spec_from_file_location("force_module", force)
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            self.external_force_fn = module.force_fn
        self.metadata = json.loads((path / "metadata.json").read_text())
        with h5py.File(self.file_path, "r") as f:
            self.traj_keys = list(f.keys())
            self.sequence_length = f["00000/position"].shape[0]  # KeyError on an empty split
        if split == "train":
            self.subseq_length = input_seq_length + 1 + extra_seq_length
            per_traj = self.sequence_length - self.subseq_length + 1
            self._cumulative = list(np.cumsum([per_traj] * len(self.traj_keys)))
            self.num_samples = per_traj * len(self.traj_keys)
            self.getter = self.get_window
        else:
            assert extra_seq_length > 0
            self.subseq_length = input_seq_length + extra_seq_length
            self._pieces = self.sequence_length // self.subseq_length
            self.num_samples = self._pieces * len(self.traj_keys)
            self.getter = self.get_trajectory
        assert self.sequence_length >= self.subseq_length, (
            f"# steps in dataset trajectory ({self.sequence_length}) must be >= "
            f"subsequence length ({self.subseq_length})"
        )

    def get_window(self, idx):
        traj = bisect.bisect(self._cumulative, idx)
        start = idx - (self._cumulative[traj - 1] if traj else 0)
        with h5py.File(self.file_path, "r") as f:
            group = f[self.traj_keys[traj]]
            pos = group["position"][start : start + self.subseq_length]
            return pos.transpose((1, 0, 2)), group["particle_type"][:]

    def get_trajectory(self, idx):
        if self._pieces > 1:
            traj, piece = divmod(idx, self._pieces)
            lo, hi = piece * self.subseq_length, (piece + 1) * self.subseq_length
        else:
            traj, lo, hi = idx, 0, self.sequence_length
        with h5py.File(self.file_path, "r") as f:
            group = f[self.traj_keys[traj]]
            return group["position"][lo:hi].transpose((1, 0, 2)), group["particle_type"][:]

    def __getitem__(self, idx):
        return self.getter(idx)

    def __len__(self):
        return self.num_samples


def setup_data(path, rollout_steps=N_ROLLOUT_STEPS):
    """The runner's three datasets at LagrangeBench's defaults, with the trainer's check."""
    train = H5Dataset("train", path, extra_seq_length=PUSHFORWARD_UNROLL)
    valid = H5Dataset("valid", path, extra_seq_length=rollout_steps)
    test = H5Dataset("test", path, extra_seq_length=rollout_steps)
    assert rollout_steps <= valid.subseq_length - INPUT_SEQ_LENGTH
    return train, valid, test


def kinematic_mask(particle_type):
    return np.isin(particle_type, (SOLID_WALL, MOVING_WALL, PAD))


def check_case(metadata, positions, particle_type, force_fn):
    """What the case set-up and features need of a sample ``positions (N, T, 2)``: positions
    inside the neighbour search's box ``[0, box)``, a force per particle, known types."""
    bounds = np.array(metadata["bounds"], dtype=np.float64)
    box = bounds[:, 1] - bounds[:, 0]
    assert np.all(positions >= 0) and np.all(positions < box), "outside [0, box)"
    assert set(np.unique(particle_type)) <= {FLUID, SOLID_WALL, MOVING_WALL}
    latest = positions[:, -1].astype(np.float64)
    distance = np.concatenate([latest - bounds[:, 0], bounds[:, 1] - latest], axis=1)
    bound = np.clip(distance / metadata["default_connectivity_radius"], -1.0, 1.0)
    assert np.all(bound >= 0)
    if force_fn is not None:
        force = np.array([np.asarray(force_fn(r)) for r in latest])
        assert force.shape == latest.shape and np.all(np.isfinite(force))
        return force
    return None


def generator_statistics(path):
    """``compute_statistics_h5``: the velocity and acceleration statistics of every split."""
    path = Path(path)
    vels, accs, vels_sq, accs_sq = [], [], [], []
    vel_mean = acc_mean = 0.0
    for loop in ("mean", "std"):
        for split in ("train", "valid", "test"):
            with h5py.File(path / f"{split}.h5", "r") as f:
                for group in f.values():
                    tag = group["particle_type"][:]
                    r = group["position"][:][:, tag == FLUID].astype(np.float64)
                    vel = r[1:] - r[:-1]
                    if loop == "mean":
                        vels.append(vel.mean((0, 1)))
                        accs.append((vel[1:] - vel[:-1]).mean((0, 1)))
                    else:
                        vels_sq.append(np.square(vel - vel_mean).mean((0, 1)))
                        accs_sq.append(np.square(vel[1:] - vel[:-1] - acc_mean).mean((0, 1)))
        if loop == "mean":
            vel_mean, acc_mean = np.stack(vels).mean(0), np.stack(accs).mean(0)
    vel_std = np.stack(vels_sq).mean(0) ** 0.5
    acc_std = np.stack(accs_sq).mean(0) ** 0.5
    vel_std = np.where(vel_std < 1e-7, 1, vel_std)
    acc_std = np.where(acc_std < 1e-7, 1, acc_std)
    return {"vel_mean": vel_mean, "vel_std": vel_std, "acc_mean": acc_mean, "acc_std": acc_std}
