"""Validation at reduced resolution (tolerances from what the coarse runs honestly reach), and
the measurements it relies on."""

import json

import numpy as np
import pytest

from taichi_sph.app.validation import hydrostatic, lobovsky, lock_exchange, martin_moyce, salt_front
from taichi_sph.app.validation.command import scheme_scene
from taichi_sph.app.validation.measure import (
    column_height,
    pressure_profile,
    surface_heights,
    surge_front,
)
from taichi_sph.app.validation.reference import (
    MARTIN_MOYCE_N2,
    lobovsky_s2,
    normalised_time,
    ritter_front,
    two_d_s2,
)
from taichi_sph.scene.loading import load_scene


def test_front_ignores_lone_droplets_and_counts_half_a_spacing():
    x = np.array([[0.00, 0.0], [0.01, 0.0], [0.02, 0.0], [0.50, 0.0], [0.03, 0.5]])
    counts = np.array([1, 2, 2, 0, 3])
    assert surge_front(x, counts, spacing=0.01, lower=(0.0, 0.0)) == pytest.approx(0.025)
    assert column_height(x, counts, spacing=0.01, lower=(0.0, 0.0)) == pytest.approx(0.005)


def test_surface_and_pressure_profile_of_a_lattice():
    dx = 0.01
    xs, ys = np.meshgrid(np.arange(40) * dx + dx / 2, np.arange(20) * dx + dx / 2)
    x = np.stack([xs.ravel(), ys.ravel()], axis=1)
    tops = surface_heights(x, dx, (0, 0), (0.4, 0.3))
    assert np.allclose(tops, 0.2)
    p = 1000 * 9.81 * (0.2 - x[:, 1])
    d, mean_p = pressure_profile(x, p, 0.2, (0, 0), (0.4, 0.3), dx, 0.021)
    np.testing.assert_allclose(mean_p, 1000 * 9.81 * d, rtol=1e-9)


def test_reference_data_and_ritter_bound():
    assert MARTIN_MOYCE_N2.shape == (15, 2)
    assert np.all(MARTIN_MOYCE_N2[:, 1] < ritter_front(MARTIN_MOYCE_N2[:, 0]))
    assert normalised_time(1.0, 0.05715, 2.0, 9.81) == pytest.approx(np.sqrt(2 * 9.81 / 0.05715))


COARSE = 20  # particles across the column width


def test_martin_moyce_coarse_front_stays_near_experiment(ti_f32, tmp_path):
    scene = load_scene("martin_moyce", scheme="muller2003")
    result = martin_moyce.run_case(scene, [COARSE], compare_walls=False)
    run = result["runs"][0]
    assert run["status"] == "completed"
    assert run["Z"][0] == pytest.approx(1.0) and run["H"][0] == pytest.approx(2.0)
    # tolerances of the coarse run (the full figures are for >= 40 across, see README)
    assert run["rms"] <= 0.09 and run["worst"] <= 0.14  # 0.058 and 0.100 seen
    assert run["ritter_excess"] < 0.0
    assert 0.85 <= run["slope"] / run["experiment_slope"] <= 1.15  # 0.98 seen
    assert run["H"][-1] < 0.9  # the column has drained from the back wall (0.74 seen)
    assert np.all(np.diff(run["Z"]) > -0.05)  # the front advances
    json.dumps(result)  # the report is plain JSON


def test_hydrostatic_coarse_tank_settles_on_its_floor(ti_f32):
    scene = load_scene("hydrostatic", ["simulation.duration=0.8"], scheme="muller2003")
    result = hydrostatic.run_case(scene, [COARSE], compare_walls=False)
    figures = {c["name"]: c["value"] for c in result["checks"]}
    assert figures["floor force vs weight, relative error"] <= 0.025  # 0.015 seen
    assert figures["largest speed at the end / sqrt(g D)"] <= 0.04  # 0.022 seen
    assert figures["surface height spread / spacing"] <= 2.0
    run = result["runs"][0]
    # the method's pressure force is half the gradient (see README): k (rho - rho0) settles
    # at about twice the hydrostatic pressure
    assert 1.7 <= run["pressure_slope_ratio"] <= 2.5  # 2.01 seen


# delta-SPH at reduced resolution; the enforced figures are for the finest resolution (README)


def test_hydrostatic_coarse_tank_with_delta_sph_is_hydrostatic(ti_f32):
    scene = scheme_scene("hydrostatic", "delta_sph", ["simulation.duration=0.8"])
    result = hydrostatic.run_case(scene, [COARSE], compare_walls=False)
    figures = {c["name"]: c["value"] for c in result["checks"]}
    assert figures["floor force vs weight, relative error"] <= 0.005  # 0.0003 seen
    assert figures["pressure vs rho0 g depth below 3 spacings, worst relative error"] <= 0.02
    assert figures["largest speed at the end / sqrt(g D)"] <= 0.02  # 0.009 seen after 0.8 s
    assert figures["surface height spread / spacing"] <= 0.2  # 0.025 seen
    assert result["runs"][0]["pressure_slope_ratio"] == pytest.approx(1.0, abs=0.02)  # 1.009


def test_martin_moyce_coarse_front_with_delta_sph(ti_f32):
    scene = scheme_scene("martin_moyce", "delta_sph", [])
    run = martin_moyce.run_case(scene, [COARSE], compare_walls=False)["runs"][0]
    assert run["status"] == "completed" and run["wall_model"] == "free_slip"
    assert run["rms"] <= 0.12  # 0.102 seen; 0.127 at 40 across (README)
    assert abs(run["slope"] / run["experiment_slope"] - 1) <= 0.06  # 0.009 seen
    assert run["ritter_excess"] < 0.0
    assert np.all(np.diff(run["Z"]) > -0.05)


def test_lobovsky_coarse_impact_peak_and_energy(ti_f32):
    run = lobovsky.run_case(load_scene("lobovsky_2014"), [COARSE], compare_walls=False)["runs"][0]
    assert run["status"] == "completed"
    assert abs(run["sim_impact"] - run["exp_impact"]) <= 0.08  # 0.017 seen
    assert abs(run["sim_second_peak_time"] - run["exp_second_peak_time"]) <= 0.25  # 0.12 seen
    assert run["energy_rise"] <= 0.005  # 0.00055 seen
    assert run["energy_rise_with_elastic"] <= run["energy_rise"]  # 0.00044 seen
    # the plateau lies about 50 % above the experiment's at every resolution and setting
    # tried, where converged 2D computations put it (README, Validation); this pins where it
    # is, so that a change to it is seen. At 20 across it moves with the order of the pair
    # sums alone: 0.862, 0.901, 0.940 and 0.925 seen on successive walks (1.012 on one tried
    # and dropped, and on the scalar walk of that code); 0.845 with the free-slip walls in
    # the viscous terms
    assert 0.75 <= run["sim_plateau"] <= 1.0  # 0.845 seen
    assert abs(run["sim_plateau"] / run["two_d_plateau"] - 1) <= 0.15  # 0.036 seen


def test_energy_returned_from_compression_is_no_rise_of_the_total():
    """A run whose kinetic plus potential energy falls by 0.1 into compression and gets 0.06
    of it back rises by 0.06 of the initial energy; with the energy of compression counted it
    never rises; a scheme without one (None) has no such check."""
    ref = lobovsky_s2()
    run = {"T": ref[:, 0].tolist(), "P": {"S2": ref[:, 2].tolist()}, "status": "completed"}
    run |= {"energy": [1.0, 0.9, 0.96, 0.95], "elastic_energy": [0.0, 0.1, 0.04, 0.05]}
    figures = lobovsky.evaluate(run)
    assert figures["energy_rise"] == pytest.approx(0.06)
    assert figures["energy_rise_with_elastic"] == pytest.approx(0.0, abs=1e-12)
    names = [c["name"] for c in figures["checks"]]
    assert "energy rise with the energy of compression / initial PE" in names
    run["elastic_energy"] = None
    figures = lobovsky.evaluate(run)
    assert figures["energy_rise_with_elastic"] is None
    assert not any("compression" in c["name"] for c in figures["checks"])


def test_the_experiments_figures_are_the_issues():
    """The experiment's median gives the impact time and second-peak time that the case's
    tolerances were set against (2.46 and 6.12), its plateau the band's centre (0.59)."""
    ref = lobovsky_s2()
    exp = lobovsky.figures(ref[:, 0], ref[:, 2], smoothing=None)
    assert exp["impact"] == pytest.approx(2.46, abs=0.01)
    assert exp["second_peak_time"] == pytest.approx(6.12, abs=0.01)
    assert exp["plateau"] == pytest.approx(0.59, abs=0.005)
    # smoothed as a simulation's curve is, the median's second peak would move to 6.25
    assert lobovsky.figures(ref[:, 0], ref[:, 2])["second_peak_time"] == pytest.approx(
        6.25, abs=0.01
    )


def test_the_2d_computation_of_sensor_2_is_read_with_its_plateau():
    two_d, experiment = two_d_s2(), lobovsky_s2()
    assert two_d.shape[1] == 2 and two_d[0, 0] >= 2.3 and two_d[-1, 0] <= 7.1
    window = (two_d[:, 0] >= 3.5) & (two_d[:, 0] <= 5.5)
    assert two_d[window, 1].mean() == pytest.approx(0.876, abs=0.001)  # the README's figure
    band = (experiment[:, 0] >= 3.5) & (experiment[:, 0] <= 5.5)
    assert two_d[window, 1].min() > experiment[band, 3].mean()  # above the experiment's band
    # its second peak, the largest sample over T in [5.5, 7], comes 0.31 after the experiment's
    late = two_d[(two_d[:, 0] >= 5.5) & (two_d[:, 0] <= 7.0)]
    assert late[np.argmax(late[:, 1]), 0] == pytest.approx(6.43, abs=0.01)


def test_lock_exchange_coarse_fronts_run_at_one_speed(ti_f32):
    """10 particles over the depth: the heavy current on the floor and the light one under the
    lid run at the same speed (the rigid-lid release is symmetric), close to the theory's
    half; without the hydrostatic subtraction the heavy one ran at half the light one's."""
    scene = load_scene("lock_exchange", ["simulation.duration=5.0"])
    result = lock_exchange.run_case(scene, [10], compare_walls=False)
    run = result["runs"][0]
    assert run["status"] == "completed" and run["particles"] == 800
    heavy, light = run["froude"]["heavy"], run["froude"]["light"]
    assert 0.33 <= heavy <= 0.52 and 0.33 <= light <= 0.52  # 0.388 and 0.395 seen
    # 0.378 / 0.410 with diffusion = "hydrostatic" (the default before); 0.469 / 0.485 at 40
    assert abs(heavy - light) <= 0.05
    assert np.all(np.diff(run["heavy_front"]) > -0.01)  # the fronts only advance


def test_salt_pillar_brine_fronts_run_out_on_both_sides_alike(ti_f32):
    """``salt_dissolve`` with delta-SPH at 11 particles over the depth for 2.2 s: the brine runs
    out along the floor on both sides of the pillar at one speed (the scene is symmetric), a
    few tenths of Benjamin's 1/2 in ``U / sqrt(g' H)`` (the current is far thinner than the
    depth), and its fronts only advance (the full figures: README, validation)."""
    fast = ["delta_sph.sound_speed_factor=10"]  # c0 = 10 sqrt(g H), half the scene's
    scene = load_scene(
        "salt_dissolve", ["simulation.duration=2.2", 'simulation.precision="f32"', *fast]
    )
    result = salt_front.run_case(scene, [11], compare_walls=False)
    run = result["runs"][0]
    assert run["status"] == "completed"
    left, right = run["froude"]["left"], run["froude"]["right"]
    assert 0.1 <= left <= 0.5 and 0.1 <= right <= 0.5
    assert abs(left - right) <= 0.15 * max(left, right)
    fronts = np.asarray(run["fronts"], dtype=float)
    assert np.all(np.diff(fronts[np.isfinite(fronts).all(axis=1)], axis=0) > -0.02)
    json.dumps(result)
