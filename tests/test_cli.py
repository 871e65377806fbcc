"""The command line: a whole run's files, listing, and one-line errors for bad input."""

import json
import os
import signal
import subprocess
import sys
import textwrap

import imageio.v2 as imageio
import pytest
from conftest import TINY_SCENE, start

from taichi_sph import ParticleSystem
from taichi_sph.app import cli
from taichi_sph.app.validation import hydrostatic
from taichi_sph.core import runtime

TINY = TINY_SCENE


def frames_in(path):
    return [f for f in imageio.get_reader(str(path))]


@pytest.fixture
def tiny(tmp_path):
    start("f32")
    path = tmp_path / "tiny.toml"
    path.write_text(TINY)
    return path


def run_cli(*args):
    return cli.main([str(a) for a in args] + ["--arch", runtime.default_arch()])


@pytest.mark.video
def test_run_writes_video_config_and_manifest(tiny, tmp_path):
    out = tmp_path / "out"
    assert run_cli(tiny, "--out", out, "--frames", "3", "--quiet") == 0
    frames = frames_in(out / "tiny.mp4")
    assert len(frames) == 3 and frames[0].shape == (96, 160, 3)
    config = json.loads((out / "config.json").read_text())
    assert config["simulation"]["particle_spacing"] == 0.05
    assert config["derived"]["particles"] == 60
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "completed" and manifest["frames"] == 3
    assert manifest["particles"] == 60 and manifest["steps"] > 0
    assert manifest["particle_steps_per_second"] > 0
    assert manifest["simulated_time"] == pytest.approx(2 / 30)
    for key in ("taichi_sph", "taichi", "numpy", "python"):
        assert manifest["versions"][key]


@pytest.mark.video
def test_duration_and_set_overrides(tiny, tmp_path):
    out = tmp_path / "o"
    assert (
        run_cli(tiny, "--out", out, "--duration", "0.1", "--set", "render.fps=20", "--quiet") == 0
    )
    assert len(frames_in(out / "tiny.mp4")) == 3  # t = 0, 0.05, 0.1


@pytest.mark.video
def test_unstable_run_stops_and_keeps_its_video(tiny, tmp_path, capsys):
    out = tmp_path / "u"
    code = run_cli(
        tiny,
        "--out",
        out,
        "--frames",
        "20",
        "--quiet",
        "--set",
        "liquids.water.bulk_modulus=0.0001",
    )
    assert code == cli.EXIT_UNSTABLE
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "unstable" and "sound speed" in manifest["reason"]
    assert len(frames_in(out / "tiny.mp4")) == manifest["frames"] >= 1
    assert "stopped:" in capsys.readouterr().err


@pytest.mark.video
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_run_leaves_playable_video_and_a_checkpoint(
    tiny, tmp_path, monkeypatch, signum
):
    calls = {"n": 0}
    real_step = ParticleSystem.step

    def step(self, dt):
        calls["n"] += 1
        if calls["n"] == 30:
            os.kill(os.getpid(), signum)  # Ctrl-C or SIGTERM in the middle of a frame
        real_step(self, dt)

    monkeypatch.setattr(ParticleSystem, "step", step)
    out = tmp_path / "i"
    assert run_cli(tiny, "--out", out, "--frames", "50", "--quiet") == cli.EXIT_INTERRUPTED
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["status"] == "interrupted"
    assert manifest["reason"] == (
        "interrupted by Ctrl-C" if signum == signal.SIGINT else "terminated by SIGTERM"
    )
    assert len(frames_in(out / "tiny.mp4")) == manifest["frames"] >= 1
    assert manifest["steps"] == 30  # it stopped between two steps, inside a frame
    assert (out / "checkpoint.npz").exists()


def test_list_shows_builtin_scenes(capsys):
    assert cli.main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    names = {line.split()[0] for line in lines}
    assert {"dam_break", "drop"} <= names
    assert all(len(line.split(None, 1)) == 2 for line in lines)  # each has a description


BAD = {
    "missing file": (None, "scene file not found"),
    "syntax": ("[simulation\n", "TOML syntax error"),
    "unknown key": (
        TINY.replace("particle_spacing", "particle_spacng"),
        "simulation.particle_spacng: unknown key",
    ),
    "wrong type": (
        TINY.replace("bulk_modulus = 400.0", 'bulk_modulus = "hard"'),
        "liquids.0.bulk_modulus: must be a finite number",
    ),
    "negative h": (
        TINY.replace("smoothing_length = 0.105", "smoothing_length = -0.1"),
        "simulation.smoothing_length: must be > 0",
    ),
    "outside": (
        TINY.replace("upper = [0.3, 0.5]", "upper = [0.3, 0.9]"),
        "fluid outside the domain",
    ),
    "unstable dt": (
        TINY.replace("smoothing_length = 0.105", "smoothing_length = 0.105\ndt = 0.01"),
        "simulation.dt: exceeds the stable limit",
    ),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_config_is_one_line_and_exit_2(case, tmp_path, capsys):
    text, message = BAD[case]
    path = tmp_path / "scene.toml"
    if text is not None:
        path.write_text(text)
    assert cli.main([str(path), "--out", str(tmp_path / "o")]) == cli.EXIT_BAD_INPUT
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ")
    assert message in err and str(path) in err
    assert not (tmp_path / "o").exists()


def test_misspelt_key_gets_a_suggestion(tmp_path, capsys):
    path = tmp_path / "scene.toml"
    path.write_text(TINY.replace("viscosity", "viscosty"))
    assert cli.main([str(path)]) == 2
    assert "did you mean 'liquids.0.viscosity'?" in capsys.readouterr().err


def test_unknown_scene_name_suggests_builtin(capsys):
    assert cli.main(["dam_brek"]) == 2
    assert "did you mean 'dam_break'?" in capsys.readouterr().err


def test_bad_override_is_reported(capsys):
    assert cli.main(["dam_break", "--set", "simulation.dtt=0.1"]) == 2
    assert "did you mean 'simulation.dt'?" in capsys.readouterr().err


def test_bad_input_from_the_shell_has_no_traceback(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(TINY.replace('kind = "box"', 'kind = "blob"'))
    proc = subprocess.run(
        [sys.executable, "-m", "taichi_sph", str(path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        timeout=120,
    )
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert "liquids.0.shapes.0.kind: must be one of 'box', 'disc'" in proc.stderr


@pytest.mark.skipif(runtime.default_arch() != "cpu", reason="checks the fallback without a GPU")
def test_gpu_falls_back_to_cpu_with_one_line(tmp_path):
    code = textwrap.dedent("""
        from taichi_sph.core import runtime
        rt = runtime.init("gpu")
        print(rt.arch)
    """)
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0
    if proc.stdout.strip() == "cpu":
        assert "no GPU backend is available, running on the CPU" in proc.stderr


def test_validate_writes_report_plot_and_fails_on_missed_tolerance(tmp_path, capsys, monkeypatch):
    start("f32")
    monkeypatch.setattr(hydrostatic, "FORCE_LIMIT", 1e-9)  # a tolerance no run can meet
    out = tmp_path / "v"
    code = cli.main(
        [
            "validate",
            "hydrostatic",
            "--resolution",
            "10",
            "--out",
            str(out),
            "--set",
            "simulation.duration=0.2",
            "--arch",
            runtime.default_arch(),
        ]
    )
    assert code == cli.EXIT_UNSTABLE
    report = json.loads((out / "report.json").read_text())
    delta, muller = report["cases"]
    assert (delta["case"], delta["scheme"]) == ("hydrostatic", "delta_sph")
    assert [m["wall_model"] for m in delta["wall_models"]] == ["no_slip", "wall_function"]
    assert any(c["enforced"] and not c["passed"] for c in delta["checks"])
    assert muller["scheme"] == "muller2003" and not any(c["enforced"] for c in muller["checks"])
    assert all(c["name"].endswith("[muller2003]") for c in muller["checks"])
    for scheme in ("delta_sph", "muller2003"):
        assert (out / f"hydrostatic_{scheme}.png").stat().st_size > 1000
    table = capsys.readouterr().out
    assert "floor force vs weight" in table and "FAIL" in table and "info" in table


def test_validate_without_the_wall_study_runs_the_scenes_wall_model_alone(tmp_path, capsys):
    start("f32")
    out = tmp_path / "v"
    args = ["validate", "hydrostatic", "--resolution", "6", "--out", str(out), "--no-wall-study"]
    args += ["--schemes", "delta_sph", "--set", "simulation.duration=0.05"]
    code = cli.main([*args, "--arch", runtime.default_arch()])
    (delta,) = json.loads((out / "report.json").read_text())["cases"]
    missed = any(c["enforced"] and not c["passed"] for c in delta["checks"])
    assert code == (cli.EXIT_UNSTABLE if missed else cli.EXIT_OK)
    assert delta["scheme"] == "delta_sph" and delta["wall_models"] == []
    assert not any(c["name"].endswith(("[no_slip]", "[wall_function]")) for c in delta["checks"])
    assert any(c["enforced"] for c in delta["checks"])


def test_validate_interrupted_keeps_the_runs_it_finished(tmp_path, capsys, monkeypatch):
    """Ctrl-C during the second case run: exit 130, the first run's figures in report.json and
    in the table, and one line naming where it stopped."""
    start("f32")
    real = hydrostatic.run_case
    calls = []

    def run_case(scene, levels, compare_walls=True):
        calls.append(scene.simulation.scheme)
        if len(calls) == 2:
            signal.raise_signal(signal.SIGINT)  # as Ctrl-C arrives between two kernels
        return real(scene, levels, compare_walls)

    monkeypatch.setattr(hydrostatic, "run_case", run_case)
    before = signal.getsignal(signal.SIGINT)
    out = tmp_path / "v"
    args = ["validate", "hydrostatic", "--resolution", "6", "--out", str(out)]
    code = cli.main([*args, "--set", "simulation.duration=0.05", "--arch", runtime.default_arch()])
    assert code == cli.EXIT_INTERRUPTED and calls == ["delta_sph", "muller2003"]
    report = json.loads((out / "report.json").read_text())
    assert [(c["case"], c["scheme"]) for c in report["cases"]] == [("hydrostatic", "delta_sph")]
    captured = capsys.readouterr()
    assert "floor force vs weight" in captured.out
    assert "interrupted by Ctrl-C during hydrostatic with muller2003" in captured.err
    assert "holds the 1 of 2 case runs finished" in captured.err
    assert signal.getsignal(signal.SIGINT) is before  # the handlers restored


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["validate", "nope"], "unknown validation case 'nope'"),
        (["validate", "hydrostatic", "--resolution", "1"], "--resolution takes integers >= 2"),
        (["validate", "--set", "column.widht=1"], "did you mean 'column.width'?"),
        (["validate", "--schemes", "sph2000"], "--schemes takes a list of delta_sph, muller2003"),
    ],
)
def test_validate_bad_input(args, message, capsys):
    assert cli.main(args) == cli.EXIT_BAD_INPUT
    assert message in capsys.readouterr().err


def test_bench_prints_a_table_and_writes_json(tmp_path, capsys):
    start("f32")
    out = tmp_path / "bench.json"
    code = cli.main(
        [
            "bench",
            "--sizes",
            "300",
            "--steps",
            "2",
            "--repeats",
            "2",
            "--json",
            str(out),
            "--arch",
            runtime.default_arch(),
        ]
    )
    assert code == 0
    rows = json.loads(out.read_text())["rows"]
    assert len(rows) == 1 and 250 <= rows[0]["particles"] <= 350
    assert rows[0]["particle_steps_per_second"] > 0 and 5 <= rows[0]["neighbours"] <= 20
    assert set(rows[0]["phase_time"]) == {"hash", "density", "acceleration", "integration", "walls"}
    assert "Mpart-steps/s" in capsys.readouterr().out


def test_bench_of_another_scheme_measures_the_reference_too(tmp_path):
    """``--scheme delta_sph``: a row for it (its particles without the wall particles, its
    default h / spacing, no phase split) and one for Mueller 2003 from the same run."""
    start("f32")
    out = tmp_path / "bench.json"
    args = ["bench", "--sizes", "300", "--steps", "2", "--repeats", "1", "--scheme", "delta_sph"]
    assert cli.main([*args, "--json", str(out), "--arch", runtime.default_arch()]) == 0
    rows = {r["scheme"]: r for r in json.loads(out.read_text())["rows"]}
    assert set(rows) == {"muller2003", "delta_sph"}
    delta = rows["delta_sph"]
    assert delta["particles"] == rows["muller2003"]["particles"]
    assert delta["phase_time"] == {} and delta["particle_steps_per_second"] > 0
    assert 15 <= delta["neighbours"] <= 35  # h = 1.5 spacings, support 2h


def test_bench_refuses_an_unknown_scheme(capsys):
    assert cli.main(["bench", "--scheme", "sph2000"]) != 0
    err = capsys.readouterr().err
    assert "unknown scheme 'sph2000'" in err and len(err.strip().splitlines()) == 1


def test_progress_bar_on_a_terminal_and_in_a_log():
    """On a terminal the bar redraws (tqdm, with the rate and time left); in a log it writes a
    plain line per tenth and nothing else."""
    import io

    from taichi_sph.app.progress import ProgressBar

    log = io.StringIO()
    bar = ProgressBar(50, "tiny", stream=log)
    for k in range(1, 51):
        bar.update(k, f"t={k}")
    bar.finish()
    lines = log.getvalue().splitlines()
    assert len(lines) == 11 and "\r" not in log.getvalue()  # the start, then each tenth
    assert lines[-1].startswith("tiny: 50/50 t=50") and "left" in lines[-1]

    class Terminal(io.StringIO):
        def isatty(self):
            return True

    term = Terminal()
    bar = ProgressBar(4, "tiny", stream=term)
    for k in range(1, 5):
        bar.update(k)
    bar.finish()
    assert "\r" in term.getvalue() and "4/4" in term.getvalue()
    quiet = io.StringIO()
    silent = ProgressBar(4, "tiny", enabled=False, stream=quiet)
    silent.update(4)
    silent.finish()
    assert quiet.getvalue() == ""
