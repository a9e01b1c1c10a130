"""milligym.backends: the local/ray switch. Ray paths run on a local cluster started here.

Every long job (gait map, calibration, validation sweeps, evaluate.py) must give on Ray
exactly what it gives locally for the same seeds, and a chunk whose worker dies must be
recomputed.
"""

import importlib
import os
import sys
from pathlib import Path

import numpy as np
import pytest

from milligym import backends
from milligym.backends import LocalBackend, make_backend

ROOT = Path(__file__).resolve().parents[1]


# ------------------------------------------------------------------ no Ray needed
def test_local_map_keeps_order_and_reports_weights():
    seen = []
    out = LocalBackend().map(lambda x: x * x, [3, 1, 2], weights=[5, 6, 7], progress=seen.append)
    assert out == [9, 1, 4]
    assert seen == [5, 6, 7]


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"name": "dask"}, "unknown backend 'dask'; choose one of local, ray"),
        ({"name": "local", "address": "auto"}, "need --backend ray"),
        ({"name": "local", "num_cpus": 2}, "need --backend ray"),
    ],
)
def test_bad_backend_choices_are_refused(kwargs, message):
    with pytest.raises(ValueError, match=message):
        make_backend(**kwargs)


def test_a_backend_class_is_not_a_backend():
    with pytest.raises(TypeError, match="not the class LocalBackend"):
        make_backend(LocalBackend)


def test_weights_must_match_payloads():
    with pytest.raises(ValueError, match="2 weights for 3 payloads"):
        LocalBackend().map(str, [1, 2, 3], weights=[1, 1])


def test_missing_ray_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)
    with pytest.raises(ImportError, match=r"pip install 'milligym\[scale\]'"):
        make_backend("ray")


def test_cli_refuses_ray_options_without_ray_backend(capsys):
    gait_map = importlib.import_module("milligym.analysis.gait_map")
    with pytest.raises(SystemExit):
        gait_map.main(["--ray-address", "auto", "--frequencies", "2", "--voltages", "2"])
    assert "need --backend ray" in capsys.readouterr().err


# ------------------------------------------------------------------ on a Ray cluster
ray = pytest.importorskip("ray", reason="Ray is not installed: pip install 'milligym[scale]'")


@pytest.fixture(scope="module")
def cluster():
    """A local 2-CPU Ray cluster for this module (workers share the numba cache)."""
    backend = backends.RayBackend(num_cpus=2)
    yield backend
    backend.close()
    assert not ray.is_initialized()


def test_ray_backend_bad_options():
    with pytest.raises(ValueError, match="num_cpus must be a positive integer"):
        backends.RayBackend(num_cpus=0)
    with pytest.raises(ValueError, match="max_retries must be a non-negative integer"):
        backends.RayBackend(max_retries=-1)
    with pytest.raises(ValueError, match="cannot be combined with address"):
        backends.RayBackend(address="auto", num_cpus=2)


def test_options_for_an_already_running_ray_are_refused(cluster):
    with pytest.raises(ValueError, match="Ray is already running in this process"):
        backends.RayBackend(num_cpus=1)


def test_ray_map_order_progress_and_cluster(cluster):
    assert cluster.cpus == 2
    seen = []
    out = cluster.map(abs, [-3, 1, -2, 5], weights=[1, 2, 3, 4], progress=seen.append)
    assert out == [3, 1, 2, 5]
    assert sorted(seen) == [1, 2, 3, 4]


def test_chunk_exception_is_reraised_not_retried(cluster, tmp_path):
    def fails(payload):
        marker = Path(payload) / "attempts"
        marker.write_text(marker.read_text() + "x" if marker.exists() else "x")
        raise ValueError("chunk refused its payload")

    with pytest.raises(ValueError, match="chunk refused its payload"):
        cluster.map(fails, [str(tmp_path)])
    assert (tmp_path / "attempts").read_text() == "x"


def test_simulation_error_crosses_the_ray_boundary_intact(cluster):
    from milligym.physics.batch import SimulationError

    def paradox(payload):
        raise SimulationError(f"lane {payload} (test): contact paradox", {"lane": payload})

    with pytest.raises(SimulationError, match="contact paradox") as caught:
        cluster.map(paradox, [3])
    assert caught.value.state == {"lane": 3}


def test_gait_map_on_ray_equals_local(cluster):
    from milligym.analysis.gait_map import gait_map

    grid = (np.geomspace(2.0, 300.0, 9), np.linspace(30.0, 190.0, 5))
    local = gait_map("biped", *grid, seeds=3, window_s=0.5, progress=False, chunk=32)
    remote = gait_map(
        "biped", *grid, seeds=3, window_s=0.5, progress=False, chunk=32, backend=cluster
    )
    for name in ("speed_mps", "speed_sd_mps", "jump_m", "clearance_p95_m", "eta", "gait"):
        np.testing.assert_array_equal(getattr(remote, name), getattr(local, name), err_msg=name)
    assert remote.summary()["optimal_running"] == local.summary()["optimal_running"]


def test_killed_worker_chunk_is_recomputed(cluster, tmp_path):
    """The worker running chunk 1 dies (os._exit) the first time; Ray reruns the chunk on
    a fresh worker and the sweep still equals the local one."""
    from milligym.physics import metrics, sweep

    base = __import__("milligym").physics.get_robot("biped")
    robots = [base.with_spread(k) for k in range(12)]
    f = np.geomspace(5.0, 250.0, 12)
    transient, window = metrics.window_schedule(f, 0.3)
    marker = str(tmp_path / "killed-once")

    def dies_once(chunk):
        if chunk.frequency_hz[0] == f[4] and not os.path.exists(marker):
            Path(marker).touch()
            os._exit(1)  # the worker process dies mid-task
        return sweep.simulate_chunk(chunk)

    def run(backend):
        payloads = [
            sweep.LaneChunk(
                tuple(robots[k : k + 4]),
                f[k : k + 4],
                np.full(4, 120.0),
                transient[k : k + 4],
                window[k : k + 4],
                parallel=False,
            )
            for k in (0, 4, 8)
        ]
        return np.concatenate([r.window_stats for r in backend.map(dies_once, payloads)])

    remote = run(cluster)
    assert os.path.exists(marker), "the chunk's worker was not killed"
    np.testing.assert_array_equal(remote, run(LocalBackend()))


def test_calibration_points_on_ray_equal_local(cluster):
    from milligym.calibrate import evaluate_points
    from milligym.physics import get_robot

    robots = [get_robot("biped"), get_robot("table2")]
    points = [(2.0, 160.0), (200.0, 100.0), (21.0, 160.0)]
    local = evaluate_points(robots, points, seeds=range(3), window_s=0.5)
    remote = evaluate_points(robots, points, seeds=range(3), window_s=0.5, backend=cluster)
    assert set(remote) == set(local)
    for name in local:
        np.testing.assert_array_equal(remote[name], local[name], err_msg=name)


def test_validation_sweep_on_ray_equals_local(cluster):
    from milligym import validate
    from milligym.physics import get_robot

    robot = get_robot("table2")
    lanes = [robot.with_spread(k) for k in range(6)]
    f = np.array([2.0, 8.0, 30.0, 120.0, 400.0, 900.0])
    v = np.full(6, 120.0)
    settings = validate.Settings.fast()
    local_health, remote_health = validate.Integrity(), validate.Integrity()
    local = validate.run_lanes(lanes, f, v, settings, "t", False, local_health)
    remote = validate.run_lanes(lanes, f, v, settings, "t", False, remote_health, cluster)
    np.testing.assert_array_equal(remote[0], local[0])
    np.testing.assert_array_equal(remote[1], local[1])
    assert remote_health == local_health


def test_evaluate_on_ray_equals_local(cluster):
    from milligym.evaluation import evaluate

    kwargs = {"episodes": 5, "progress": False}
    local = evaluate(["naive", "hop"], **kwargs)
    remote = evaluate(["naive", "hop"], backend=cluster, **kwargs)
    assert list(remote) == list(local)
    for name in local:
        assert set(remote[name].episodes) == set(local[name].episodes)
        for metric, values in local[name].episodes.items():
            np.testing.assert_array_equal(remote[name].episodes[metric], values, err_msg=metric)
        assert remote[name].trajectory == local[name].trajectory


def test_policy_objects_over_several_chunks_on_ray_equal_local(cluster):
    """A Policy object (not a name) is pickled to the workers; 5 episodes in 3 chunks,
    the recorded trajectory in the second chunk."""
    from milligym.agents.registry import make_policy
    from milligym.envs.milli_gait import MilliGaitEnv
    from milligym.evaluation import run_policy

    policy = make_policy("naive", MilliGaitEnv())
    args = (policy, {}, 5, 1_000_000, 56)
    local = run_policy(*args, chunk=2, trajectory_seed_index=3)
    remote = run_policy(*args, chunk=2, trajectory_seed_index=3, backend=cluster)
    for metric, values in local.episodes.items():
        np.testing.assert_array_equal(remote.episodes[metric], values, err_msg=metric)
    assert remote.trajectory == local.trajectory and len(local.trajectory["t_s"]) > 1


def test_clis_take_the_ray_backend(cluster, tmp_path, capsys):
    """The CLIs join the running cluster (ray.init was already called) and do not stop it."""
    gait_map = importlib.import_module("milligym.analysis.gait_map")
    out = tmp_path / "map"
    argv = ["--frequencies", "4", "--voltages", "3", "--seeds", "2", "--window-s", "0.3"]
    assert gait_map.main([*argv, "--out", str(out), "--backend", "ray"]) == 0
    assert "on the ray backend" in capsys.readouterr().out
    assert (out / "gait_map_biped.csv").is_file()
    assert ray.is_initialized()
    sys.path.insert(0, str(ROOT))
    try:
        import evaluate as evaluate_script
    finally:
        sys.path.remove(str(ROOT))
    code = evaluate_script.main(
        [
            "--policies",
            "hop",
            "--episodes",
            "2",
            "--out",
            str(tmp_path / "ev"),
            "--backend",
            "ray",
            "--no-progress",
        ]
    )
    assert code == 0
    assert (tmp_path / "ev" / "results.json").is_file()
    assert ray.is_initialized()
