"""A sweep on a Ray cluster of two nodes started on this machine (a head and a worker node):
every member runs on one of them, the metrics are the local pool's to the last digit, and a
worker node killed mid-sweep loses no finished member while its running member is recorded as
interrupted and finishes on a re-run; a node that cannot see the output folder returns its
member's files through the object store."""

import json
import subprocess
import sys
import time

import numpy as np
import pytest
from conftest import VARYING_COLUMNS, start, sweep_file, table
from ray.cluster_utils import Cluster

from taichi_sph.app.sweeps import command
from taichi_sph.app.sweeps.member import RESULT, read_started
from taichi_sph.app.sweeps.ray_engine import TOKEN, receive, run_on_node
from taichi_sph.app.sweeps.spec import load_sweep

KINETIC = "final_kinetic_energy = true\n"


@pytest.fixture
def cluster():
    nodes = Cluster(
        initialize_head=True, head_node_args={"num_cpus": 1, "include_dashboard": False}
    )
    worker = nodes.add_node(num_cpus=1)
    nodes.wait_for_nodes()
    yield nodes, nodes.head_node.node_id[:12], worker
    nodes.shutdown()


def test_a_sweep_across_two_nodes_survives_a_killed_node(tmp_path, cluster):
    nodes, head, worker = cluster
    path = sweep_file(tmp_path, [20.0, 25.0, 30.0, 40.0], KINETIC)
    local, out = tmp_path / "local", tmp_path / "cluster"
    assert command.main([str(path), "--out", str(local), "--workers", "2", "--quiet"]) == 0
    argv = ["sweep", str(path), "--out", str(out), "--workers", "2", "--quiet"]
    argv += ["--address", nodes.address]
    driver = subprocess.Popen([sys.executable, "-m", "taichi_sph", *argv])
    deadline, victim = time.monotonic() + 300, None
    while victim is None:  # kill the worker node while one of its members runs
        assert driver.poll() is None and time.monotonic() < deadline
        for k in range(4):
            started = read_started(out / f"member_{k:03d}")
            on_worker = started and started["node"].endswith(worker.node_id[:12])
            if on_worker and not (out / f"member_{k:03d}" / RESULT).exists():
                victim = k
                nodes.remove_node(worker)
                break
        time.sleep(0.02)
    assert driver.wait(timeout=300) == command.EXIT_FAILED_MEMBERS
    first = table(out)
    assert first[victim]["status"] == "interrupted" and first[victim]["reason"] == "its node died"
    assert first[victim]["node"].endswith(worker.node_id[:12])
    others = [r for r in first if r["member"] != str(victim)]
    assert all(r["status"] == "finished" for r in others)
    assert all(r["node"].split("/")[1] in (head, worker.node_id[:12]) for r in first)
    kept = {
        r["member"]: (out / f"member_{int(r['member']):03d}" / RESULT).read_text() for r in others
    }
    # the re-run runs only the interrupted member, on the node that is left
    assert command.main(argv[1:]) == command.EXIT_OK
    again = table(out)
    assert [r["status"] for r in again] == ["finished"] * 4
    assert again[victim]["node"].endswith(head)
    for member, text in kept.items():
        assert (out / f"member_{int(member):03d}" / RESULT).read_text() == text
    assert json.loads((out / "summary.json").read_text())["members_run_this_time"] == 1
    strip = [{k: v for k, v in r.items() if k not in VARYING_COLUMNS} for r in table(local)]
    assert strip == [{k: v for k, v in r.items() if k not in VARYING_COLUMNS} for r in again]


def test_a_node_that_cannot_see_the_folder_returns_the_member_files(tmp_path):
    path = sweep_file(tmp_path, [20.0], KINETIC)
    driver_side = tmp_path / "out"
    (driver_side / TOKEN).parent.mkdir()
    (driver_side / TOKEN).write_text("the driver's token")
    task = command.tasks_to_run(
        load_sweep(path), driver_side, arch="cpu", workers=1, retry=False, trajectories=True
    )[0]
    task["threads"] = None
    start()
    reply = run_on_node(task, "another token: this node sees another disk")
    folder = driver_side / "member_000"
    assert not folder.exists()  # nothing written where the driver reads
    assert {"result.json", "config.json", "manifest.json", "trajectory.npz"} <= set(reply["files"])
    result = receive(folder, reply)
    assert result["status"] == "finished"
    assert json.loads((folder / RESULT).read_text()) == json.loads(reply["files"]["result.json"])
    trajectory = np.load(folder / "trajectory.npz")
    assert trajectory["position"].shape == (10, 60, 2)
