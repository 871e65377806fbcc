"""Faults injected into runs: a disk that fills mid-run, damaged checkpoints, an output folder
that holds another run, runs too large to finish. Each must lose nothing already written, end
with one line and the right exit code, and resume once the cause is gone."""

import errno
import json
import shutil

import imageio.v2 as imageio
import numpy as np
import pytest
from conftest import TINY_SCENE, start

from taichi_sph.app import cli, limits
from taichi_sph.outputs import checkpoint, snapshots

RUN = ["--frames", "10", "--checkpoint-every", "2", "--snapshot-every", "1"]


@pytest.fixture
def scene(tmp_path):
    start("f32")
    path = tmp_path / "tiny.toml"
    path.write_text(TINY_SCENE)
    return path


def one_line(capsys) -> str:
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert len(err) == 1, err
    return err[0]


def fill_disk_at(monkeypatch, frame: int) -> None:
    """Snapshots from ``frame`` on fail as a full disk does."""
    real = snapshots.write_npz

    def write(path, fields, **meta):
        if meta["frame"] >= frame:
            raise OSError(errno.ENOSPC, "No space left on device", str(path))
        return real(path, fields, **meta)

    monkeypatch.setattr(snapshots, "write_npz", write)


def failed_run(scene, out, monkeypatch, capsys):
    """A run whose disk fills at frame 7: checkpoints after frames 5 and 7 (0-based 4, 6)."""
    with monkeypatch.context() as m:
        fill_disk_at(m, 7)
        assert cli.main([str(scene), "--out", str(out), "--quiet", *RUN]) == cli.EXIT_BAD_INPUT
    return one_line(capsys)


@pytest.mark.video
def test_a_disk_full_mid_run_is_recorded_as_failed_and_resumes(
    scene, tmp_path, monkeypatch, capsys
):
    whole = tmp_path / "whole"
    assert cli.main([str(scene), "--out", str(whole), "--quiet", *RUN]) == 0
    capsys.readouterr()
    out = tmp_path / "full"
    line = failed_run(scene, out, monkeypatch, capsys)
    assert "No space left on device" in line and f"--resume {out}" in line
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and "No space left on device" in manifest["reason"]
    assert manifest["frames"] == 7 and manifest["checkpoint"] is not None
    assert checkpoint.load(out / "checkpoint.npz").progress.frame == 7
    assert checkpoint.load(out / "checkpoint.prev.npz").progress.frame == 5
    # the collection lists exactly the snapshots on disk, and no part of frame 7 is left
    listed = {
        f.split('file="')[1].split('"')[0]
        for f in (out / "snapshots.pvd").read_text().splitlines()
        if 'file="' in f
    }
    on_disk = {f"snapshots/{p.name}" for p in (out / "snapshots").glob("*.vtp")}
    assert listed == on_disk and len(on_disk) == 7
    assert not list((out / "snapshots").glob("state_00007.*"))
    # a playable video: frames 0-7 (frame 7 was encoded before its snapshot failed)
    assert sum(1 for _ in imageio.get_reader(str(out / "tiny.mp4"))) == 8
    # the cause gone, the run resumes and ends where the uninterrupted one does
    assert cli.main(["--resume", str(out), "--quiet"]) == 0
    assert json.loads((out / "manifest.json").read_text())["status"] == "completed"
    assert not (out / "checkpoint.npz").exists() and not (out / "checkpoint.prev.npz").exists()
    a, b = np.load(whole / "snapshots/state_00009.npz"), np.load(out / "snapshots/state_00009.npz")
    for key in a.files:
        assert np.array_equal(a[key], b[key]), key
    assert sum(1 for _ in imageio.get_reader(str(out / "tiny.mp4"))) == 10


def truncate(path):
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])


def empty(path):
    path.write_bytes(b"")


def overwrite_32_bytes(path):
    data = bytearray(path.read_bytes())
    data[len(data) // 3 : len(data) // 3 + 32] = bytes(range(32))
    path.write_bytes(bytes(data))


DAMAGE = [truncate, empty, overwrite_32_bytes]


@pytest.mark.parametrize("damage", DAMAGE, ids=lambda f: f.__name__)
def test_a_damaged_checkpoint_falls_back_to_the_previous_one(
    scene, tmp_path, monkeypatch, capsys, damage
):
    out = tmp_path / "r"
    failed_run(scene, out, monkeypatch, capsys)
    damage(out / "checkpoint.npz")
    assert cli.main(["--resume", str(out), "--quiet"]) == 0
    err = capsys.readouterr().err
    assert (
        "checkpoint.npz is damaged" in err and "resuming from checkpoint.prev.npz (frame 5)" in err
    )
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed" and manifest["resumed_at_frame"] == 5


@pytest.mark.parametrize("damage", DAMAGE, ids=lambda f: f.__name__)
def test_a_damaged_checkpoint_alone_is_one_line_and_exit_2(
    scene, tmp_path, monkeypatch, capsys, damage
):
    out = tmp_path / "r"
    failed_run(scene, out, monkeypatch, capsys)
    (out / "checkpoint.prev.npz").unlink()
    damage(out / "checkpoint.npz")
    assert cli.main(["--resume", str(out), "--quiet"]) == cli.EXIT_BAD_INPUT
    assert "checkpoint.npz is damaged" in one_line(capsys)


def test_an_out_folder_holding_another_run_is_refused_unless_overwrite(scene, tmp_path, capsys):
    out = tmp_path / "r"
    assert cli.main([str(scene), "--out", str(out), "--quiet", "--frames", "3"]) == 0
    (out / "mine.txt").write_text("kept?")
    before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
    assert cli.main([str(scene), "--out", str(out), "--quiet", "--frames", "2"]) == 2
    line = one_line(capsys)
    assert "holds a run (manifest.json)" in line and f"--resume {out}" in line
    assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before  # untouched
    assert cli.main([str(scene), "--out", str(out), "--quiet", "--frames", "2", "--overwrite"]) == 0
    assert not (out / "mine.txt").exists()  # cleared first
    assert json.loads((out / "manifest.json").read_text())["frames"] == 2
    sweep = tmp_path / "s"
    sweep.mkdir()
    (sweep / "members.json").write_text("{}")
    assert cli.main([str(scene), "--out", str(sweep), "--quiet"]) == 2
    assert "holds a sweep (members.json)" in one_line(capsys)


@pytest.mark.parametrize("key", ["bulk_modulus", "viscosity"])
def test_a_run_of_too_many_steps_is_refused_before_its_first(scene, tmp_path, capsys, key):
    out = tmp_path / "r"
    args = [str(scene), "--out", str(out), "--set", f"liquids.water.{key}=1e30"]
    assert cli.main(args) == cli.EXIT_BAD_INPUT
    line = one_line(capsys)
    assert "steps of dt =" in line and "pass --force" in line
    assert not (out / "config.json").exists()


def test_a_run_projected_beyond_the_wall_time_limit_fails_after_a_few_steps(
    scene, tmp_path, monkeypatch, capsys
):
    monkeypatch.setattr(limits, "MAX_HOURS", 1e-9)
    out = tmp_path / "r"
    assert cli.main([str(scene), "--out", str(out), "--quiet", "--frames", "5"]) == 2
    line = one_line(capsys)
    assert "would take about" in line and "pass --force" in line
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "failed" and manifest["steps"] == 1 + limits.TIMED_STEPS
    shutil.rmtree(out)
    assert cli.main([str(scene), "--out", str(out), "--quiet", "--frames", "5", "--force"]) == 0


def test_a_resolution_the_encoder_refuses_is_refused_before_the_run(scene, tmp_path, capsys):
    out = tmp_path / "r"
    assert cli.main([str(scene), "--out", str(out), "--resolution", "40000x16"]) == 2
    assert "the video encoder cannot write 40000x16 frames" in one_line(capsys)
    assert not out.exists()  # nothing was started


def test_a_run_too_large_for_the_memory_is_refused_with_the_estimate(scene, tmp_path, capsys):
    out = tmp_path / "r"
    args = [str(scene), "--out", str(out), "--resolution", "99998x99998"]
    assert cli.main(args) == 2
    line = one_line(capsys)
    assert "render.width: the run needs about" in line and "GiB is available" in line
    args = [str(scene), "--out", str(out), "--no-video"]
    args += [
        "--set",
        "simulation.particle_spacing=1e-5",
        "--set",
        "simulation.smoothing_length=2.1e-5",
    ]
    assert cli.main(args) == 2
    assert "simulation.particle_spacing: the run needs about" in one_line(capsys)
    assert not out.exists()


@pytest.mark.video
def test_a_resume_without_its_video_segments_says_so_before_stepping(
    scene, tmp_path, monkeypatch, capsys
):
    out = tmp_path / "r"
    failed_run(scene, out, monkeypatch, capsys)
    shutil.rmtree(out / ".video_segments")
    assert cli.main(["--resume", str(out), "--quiet"]) == 2
    assert "the video segments this checkpoint continues are missing" in one_line(capsys)
    assert json.loads((out / "manifest.json").read_text())["status"] == "failed"  # kept
    assert (out / "checkpoint.npz").exists()


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--seed", "-1"], "--seed must be a non-negative integer (got -1)"),
        (["--set", "simulation.duratio=1"], "--set: simulation.duratio: unknown key"),
        (["--colour-map", "nonsense"], "--set: render.colour_map: unknown colour map"),
    ],
)
def test_small_mistakes_are_one_line_naming_the_option(scene, tmp_path, capsys, args, message):
    out = tmp_path / "r"
    assert cli.main([str(scene), "--out", str(out), "--quiet", *args]) == 2
    assert message in one_line(capsys)  # --quiet still prints errors


def test_a_folder_given_as_a_scene_says_so(tmp_path, capsys):
    assert cli.main([str(tmp_path)]) == 2
    assert "is a folder, not a scene file" in one_line(capsys)


@pytest.mark.parametrize(
    ("shape", "key"),
    [
        ('kind = "disc"\ncentre = [0.5, 0.3]\nradius = 0.01', "liquids.1.shapes.0"),
        ('kind = "box"\nlower = [0.0, 0.0]\nupper = [0.3, 0.5]', "liquids.0.shapes.0"),
    ],
)
def test_a_shape_left_without_particles_is_named(scene, tmp_path, capsys, shape, key):
    """A disc smaller than the spacing, and a liquid displaced by a later one to nothing."""
    path = tmp_path / "two.toml"
    path.write_text(
        TINY_SCENE
        + f'[[liquids]]\nname = "oil"\nbulk_modulus = 400.0\n[[liquids.shapes]]\n{shape}\n'
    )
    assert cli.main([str(path), "--out", str(tmp_path / "r"), "--quiet"]) == 2
    line = one_line(capsys)
    assert f"{key}: holds no particle" in line


def test_simulation_refuses_zero_frames_like_the_command_line(scene):
    from taichi_sph import Simulation

    with pytest.raises(ValueError, match="frames must be a whole number of at least 1"):
        Simulation(scene, frames=0)


@pytest.mark.video
def test_a_forced_resume_keeps_the_runs_frames(scene, tmp_path, monkeypatch, capsys):
    out = tmp_path / "r"
    failed_run(scene, out, monkeypatch, capsys)  # --frames 10
    args = ["--resume", str(out), "--quiet", "--force", "--set", "render.quality=20"]
    assert cli.main(args) == 0
    assert json.loads((out / "manifest.json").read_text())["frames"] == 10


def test_kills_at_random_points_resume_to_the_uninterrupted_final_state(scene, tmp_path):
    """Six runs killed (SIGKILL) at random moments, each resumed from what it left (or run
    again where it died before its first checkpoint): every final state is the bits of the
    uninterrupted run's. The kills fall within the time that a whole run in its own process
    takes after its first checkpoint, so that they land mid-run on a fast machine as on a
    slow one."""
    import subprocess
    import sys
    import time

    args = ["--no-video", "--quiet", "--frames", "80", "--checkpoint-every", "3"]
    args += ["--snapshot-every", "79"]
    whole = tmp_path / "whole"
    assert cli.main([str(scene), "--out", str(whole), *args]) == 0
    reference = np.load(whole / "snapshots/state_00079.npz")
    rng = np.random.default_rng(17)

    def start(out):
        """A run in its own process, once its first checkpoint is written."""
        command = [sys.executable, "-m", "taichi_sph", str(scene), "--out", str(out), *args]
        run = subprocess.Popen(command)
        deadline = time.monotonic() + 120
        while not (out / "checkpoint.npz").exists() and run.poll() is None:
            assert time.monotonic() < deadline  # stepping: its first checkpoint is there
            time.sleep(0.005)
        return run

    timed = start(tmp_path / "timed")  # how long a process runs after its first checkpoint
    began = time.monotonic()
    assert timed.wait() == 0
    window = 0.8 * (time.monotonic() - began)
    outcomes = []
    for trial in range(6):
        out = tmp_path / f"k{trial}"
        victim = start(out)
        time.sleep(rng.uniform(0.0, window))
        victim.kill()
        victim.wait()
        status = (
            json.loads((out / "manifest.json").read_text())["status"]
            if (out / "manifest.json").exists()
            else None
        )
        if status == "completed":
            outcomes.append("finished first")
        elif (out / "checkpoint.npz").exists() or (out / "checkpoint.prev.npz").exists():
            assert cli.main(["--resume", str(out), "--quiet"]) == 0
            outcomes.append("resumed")
        else:
            assert cli.main([str(scene), "--out", str(out), "--overwrite", *args]) == 0
            outcomes.append("run again")
        final = np.load(out / "snapshots/state_00079.npz")
        for key in reference.files:
            assert np.array_equal(reference[key], final[key]), (trial, key)
    assert outcomes.count("resumed") >= 3, outcomes  # the kills fell mid-run


def test_particles_are_refused_unless_n_by_2_finite_and_inside(scene):
    from taichi_sph import LiquidGroup, ParticleSystem

    water = LiquidGroup(name="water", reference_density=1000.0, bulk_modulus=2000.0)
    system = ParticleSystem(groups=[water], domain=((0, 0), (1, 1)), smoothing_length=0.05)
    x = np.stack(np.meshgrid(np.arange(5) * 0.02 + 0.1, np.arange(4) * 0.02 + 0.1), -1)
    x = x.reshape(-1, 2)
    for bad, message in [
        (x.T, r"positions must have shape \(N, 2\), got \(2, 20\)"),
        (np.zeros((4, 3)), r"got \(4, 3\)"),
        (np.full((3, 2), np.nan), "must be finite"),
        (x + 1.0, "outside the domain"),
    ]:
        with pytest.raises(ValueError, match=message):
            system.add_particles("water", bad)
    with pytest.raises(ValueError, match=r"velocities must have shape \(20, 2\)"):
        system.add_particles("water", x, x.T)
    assert system.n_particles == 0  # nothing half-added


def test_readers_before_the_first_step_give_what_it_starts_from(scene):
    """Whatever the order of the first reads, the values are those the first step uses."""
    from taichi_sph import LiquidGroup, ParticleSystem

    def fresh():
        water = LiquidGroup(name="water", reference_density=1000.0, bulk_modulus=2000.0)
        system = ParticleSystem(groups=[water], domain=((0, 0), (1, 1)), smoothing_length=0.05)
        x = np.stack(np.meshgrid(np.arange(8) * 0.025 + 0.1, np.arange(8) * 0.025 + 0.1), -1)
        system.add_particles("water", x.reshape(-1, 2))
        return system

    a = fresh()
    masses_first, densities_after = a.masses(), a.densities()
    b = fresh()
    densities_first, masses_after = b.densities(), b.masses()
    np.testing.assert_array_equal(masses_first, masses_after)
    np.testing.assert_array_equal(densities_first, densities_after)
    assert np.all(masses_first > 0)
    c = fresh()
    c.compute_density()  # the method's phase 1 on the same particles
    np.testing.assert_allclose(densities_first, c.densities(), rtol=1e-6)
    assert 0.8 < np.median(densities_first) / 1000.0 < 1.25  # fitted masses, not unit ones


@pytest.mark.parametrize(
    ("scheme", "knob"),
    [("muller2003", "raise bulk_modulus"), ("delta_sph", "raise the liquids' sound_speed")],
)
def test_a_particle_past_the_sound_speed_names_the_schemes_own_knob(scene, scheme, knob):
    """The blow-up's reason says what to raise in the scheme that ran: ``bulk_modulus`` is
    Müller 2003's stiffness only; delta-SPH's is its sound speed."""
    from taichi_sph import LiquidGroup, ParticleSystem

    water = LiquidGroup(name="water", reference_density=1000.0, bulk_modulus=2000.0)
    system = ParticleSystem(
        groups=[water],
        domain=((0, 0), (1, 1)),
        smoothing_length=0.03,
        scheme=scheme,
        particle_spacing=0.02,
    )
    x = np.stack(np.meshgrid(np.arange(5) * 0.02 + 0.1, np.arange(4) * 0.02 + 0.1), -1)
    v = np.zeros((20, 2))
    v[7] = [1e4, 0.0]  # far above either scheme's limit
    system.add_particles("water", x.reshape(-1, 2), v)
    reason = system.instability(0.0)
    assert reason is not None and "above the sound speed" in reason
    assert knob in reason and (scheme == "muller2003") == ("bulk_modulus" in reason)
