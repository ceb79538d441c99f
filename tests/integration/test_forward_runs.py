"""Forward runs through the disk cache: in-process, LocalCluster and external scheduler give
the same results; a second run computes nothing; a resumed run computes only what is missing;
cache keys follow every input and nothing else."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from distributed import Client, LocalCluster

from calibration import forward
from calibration.forward import ForwardError, ForwardRunner, ForwardTask, cache_key, point_task
from material.params import load, with_jc_values
from material.point import PointCurve, strain_path, uniaxial_curve
from material.units import KELVIN

PARAMS = {"A_MPa": 16.5237, "B_MPa": 38.7629, "n": 2.9348, "m": 0.3913, "C": 0.1367}


def sweep(count: int = 6) -> list[ForwardTask]:
    """A small sweep of A and temperature at 500 mm/s, 200 strain steps (about 1 ms each)."""
    return [point_task({**PARAMS, "A_MPa": 15.0 + i}, 23.0 + 10 * (i % 3), 22.7, n_steps=200)
            for i in range(count)]


def log_lines(path: Path) -> list[dict]:
    return [json.loads(line) for line in path.read_text().splitlines()]


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> list:
    """The sweep computed in-process: what every other mode must reproduce exactly."""
    with ForwardRunner(tmp_path_factory.mktemp("ref"), n_workers=0, progress=False) as runner:
        results = runner.map(sweep())
    assert runner.computed == 6 and runner.cached == 0
    return results


def test_point_forward_is_the_material_point_model(reference):
    """Each task's result is the material-point curve of its values and condition, computed
    here with material.point directly (bit for bit: the same kernel on the same path)."""
    assert len(reference) == 6
    for task, got in zip(sweep(), reference, strict=True):
        material = with_jc_values(load("table3"), task.kwargs["params"])
        condition = task.kwargs["condition"]
        curve = uniaxial_curve(material, condition["temperature_C"] + KELVIN,
                               condition["strain_rate_per_s"],
                               strain_path(condition["max_strain"], 200))
        assert got == (curve.stress_Pa / 1e6).tolist()
    assert len({r[-1] for r in reference}) == 6  # A enters the curve: the sweep's differ


def test_local_cluster_gives_the_in_process_results(tmp_path, reference):
    with ForwardRunner(tmp_path / "cache", n_workers=2, progress=True) as runner:
        assert len(runner._client.scheduler_info()["workers"]) == 2
        results = runner.map(sweep())
    assert runner.computed == 6
    assert results == reference  # bit for bit: floats travel as shortest round-trip text


def test_external_scheduler_gives_the_same_results_and_stays_up(tmp_path, reference):
    with LocalCluster(n_workers=1, processes=True, threads_per_worker=1,
                      dashboard_address=None) as cluster:
        with ForwardRunner(tmp_path / "cache", scheduler=cluster.scheduler_address,
                           progress=False) as runner:
            results = runner.map(sweep())
            # a run that raises on a worker comes back as ForwardError, as in-process
            with pytest.raises(ForwardError, match="1 of 1 forward runs failed"):
                runner.map([point_task(PARAMS, 23.0, -1.0, n_steps=200)])
        assert results == reference
        # the runner closed its client only: the cluster it did not start still serves
        with Client(cluster.scheduler_address) as client:
            assert client.submit(sum, [1, 2]).result() == 3


def test_second_run_computes_nothing_and_resume_computes_only_missing(tmp_path, reference):
    cache, log = tmp_path / "cache", tmp_path / "runs.jsonl"
    tasks = sweep()
    with ForwardRunner(cache, n_workers=0, progress=False, log_path=log) as runner:
        assert runner.map(tasks) == reference
        assert [r["cached"] for r in log_lines(log)] == [False] * 6
        assert runner.map(tasks) == reference
        assert (runner.computed, runner.cached) == (0, 6)
        assert [r["cached"] for r in log_lines(log)[6:]] == [True] * 6
        # a killed calibration: two results never written, one left half-written by hand
        gone = [cache_key(tasks[1]), cache_key(tasks[4])]
        for key in gone:
            (cache / f"{key}.json").unlink()
        torn = cache_key(tasks[2])
        (cache / f"{torn}.json").write_text('{"format": "ionoheal-fo')
        assert runner.map(tasks) == reference
        assert (runner.computed, runner.cached) == (3, 3)
    fresh = [r["key"] for r in log_lines(log)[12:] if not r["cached"]]
    assert sorted(fresh) == sorted([*gone, torn])
    record = log_lines(log)[0]
    assert record["kwargs"] == tasks[0].kwargs and record["wall_s"] > 0
    assert sorted(p.stem for p in cache.glob("*.json")) == sorted(cache_key(t) for t in tasks)
    assert not list(cache.glob(".*.tmp"))  # atomic writes leave no temp files


def test_failed_runs_raise_after_the_others_are_stored(tmp_path, reference):
    bad = point_task(PARAMS, 23.0, -1.0, n_steps=200)  # a negative rate: the model refuses it
    tasks = [*sweep(3), bad]
    with ForwardRunner(tmp_path, n_workers=0, progress=False) as runner:
        with pytest.raises(ForwardError, match="1 of 4 forward runs failed.*strain_rate"):
            runner.map(tasks)
        assert runner.map(sweep(3)) == reference[:3]
        assert runner.computed == 0  # what finished before the failure was kept


def test_equal_tasks_run_once_and_results_keep_input_order(tmp_path, reference):
    tasks = sweep()
    with ForwardRunner(tmp_path, n_workers=0, progress=False) as runner:
        results = runner.map([tasks[3], tasks[0], tasks[3]])
    assert runner.computed == 2
    assert results == [reference[3], reference[0], reference[3]]


def test_cache_key_follows_every_input():
    base = point_task(PARAMS, 23.0, 22.7, max_strain=1.0, n_steps=200)
    changed = [
        point_task({**PARAMS, "C": 0.1368}, 23.0, 22.7, n_steps=200),  # a parameter
        point_task({**PARAMS, "theta_trans_K": 315.0}, 23.0, 22.7, n_steps=200),  # one more
        point_task(PARAMS, 23.5, 22.7, n_steps=200),  # the condition's temperature
        point_task(PARAMS, 23.0, 22.8, n_steps=200),  # its rate
        point_task(PARAMS, 23.0, 22.7, max_strain=1.2, n_steps=200),  # its end
        point_task(PARAMS, 23.0, 22.7, n_steps=400),  # the mesh level
        point_task(PARAMS, 23.0, 22.7, n_steps=200, base="table7"),  # the base set
        ForwardTask(base.function, base.kwargs, version="point-2"),  # the model version
        ForwardTask("calibration.forward:other", base.kwargs, base.version),  # the function
    ]
    keys = {cache_key(t) for t in [base, *changed]}
    assert len(keys) == 1 + len(changed)
    # ... and nothing else: key order and numpy scalar types do not matter
    same = point_task({k: np.float64(PARAMS[k]) for k in reversed(PARAMS)}, 23.0, 22.7,
                      n_steps=np.int64(200))
    assert cache_key(same) == cache_key(base) and same == base and hash(same) == hash(base)


def test_cache_key_is_the_same_in_another_process():
    task = point_task(PARAMS, 23.0, 22.7, n_steps=200)
    code = ("from calibration.forward import cache_key, point_task; "
            f"print(cache_key(point_task({PARAMS!r}, 23.0, 22.7, n_steps=200)))")
    env = {**os.environ, "PYTHONHASHSEED": "12345"}  # not this process's hash seed
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env=env, check=True).stdout.strip()
    assert out == cache_key(task)
    # Pinned: a change here silently invalidates every user's cache, so it must be deliberate
    # (bump CACHE_FORMAT or the model version, and update this value).
    assert out == "af2771e3e7cfec71c3e58892a10b2c35da4732917dc9c287c18a4efe5f36cfa5"


def test_tasks_take_small_json_inputs_only():
    with pytest.raises(ValueError, match="finite JSON-able"):
        point_task({**PARAMS, "A_MPa": float("nan")}, 23.0, 22.7)
    with pytest.raises(ValueError, match="arrays are not task inputs"):
        ForwardTask("calibration.forward:point_forward", {"strain": np.zeros(3)})
    with pytest.raises(ValueError, match="'module:function'"):
        ForwardTask("calibration.forward.point_forward", {})
    with pytest.raises(ValueError, match="in-process"):
        ForwardRunner("unused", scheduler="tcp://127.0.0.1:1", n_workers=0)


def test_dataclass_results_with_arrays_round_trip_through_the_cache():
    # the FE model will return a Result dataclass of arrays: PointCurve stands in for it
    curve = PointCurve(np.linspace(0, 1, 4), np.arange(4.0) * 1e6, np.zeros(4),
                       np.full(4, 296.15), np.arange(4, dtype=np.float32))
    back = forward.decode(json.loads(json.dumps(forward.encode(curve))))
    assert type(back) is PointCurve
    for name in ("strain", "stress_Pa", "plastic_strain", "temperature_K", "time_s"):
        a, b = getattr(curve, name), getattr(back, name)
        assert a.dtype == b.dtype and a.shape == b.shape and np.array_equal(a, b)
    nested = {"peak": np.float64(2.5), "grid": np.eye(2, dtype=np.int64), "tags": ("a", 1)}
    assert forward.decode(forward.encode(nested))["grid"].shape == (2, 2)
    assert forward.decode(forward.encode(nested))["tags"] == ["a", 1]


def _numba_threads(tag: int = 0) -> list:
    """Threads that ran a parallel loop in the worker, Numba's thread setting, and
    NUMBA_NUM_THREADS as the process started (/proc/self/environ: the environment at exec,
    before any import could read it)."""
    import numba  # noqa: PLC0415

    @numba.njit(parallel=True)
    def thread_ids(n):
        out = np.empty(n, np.int64)
        for i in numba.prange(n):
            acc = 0.0
            for k in range(20000):  # long enough that every thread of the pool gets work
                acc += np.sin(k * 1e-3 + i)
            out[i] = numba.get_thread_id() + 0 * int(acc)
        return out

    at_start = dict(item.split("=", 1) for item in
                    Path("/proc/self/environ").read_text().split("\0") if "=" in item)
    return [len(np.unique(thread_ids(4000))), numba.get_num_threads(),
            at_start.get("NUMBA_NUM_THREADS")]


@pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs Linux /proc")
@pytest.mark.skipif(forward._cores() < 2, reason="needs two cores")
def test_local_cluster_shares_the_cores_among_the_tasks_running_at_once(tmp_path, monkeypatch):
    # Busy workers share the cores (on 2 cores one Numba thread each; more would contend: a
    # coarse FE run takes 24 s on each of two workers running two threads, 15.6 s on one); a
    # lone task gets all the cores (the one-curve steps of stage 2). The pool must be sized
    # when the worker starts: set later (the nanny's env=), Numba ignores it.
    monkeypatch.delenv("NUMBA_NUM_THREADS", raising=False)
    cores = forward._cores()
    tasks = [ForwardTask(f"{__name__}:_numba_threads", {"tag": k}, "threads-3")
             for k in range(2)]
    with ForwardRunner(tmp_path / "cache", n_workers=2, progress=False) as runner:
        share = cores // 2  # two tasks on two workers (one each on the 2-core CI machine)
        assert runner.map(tasks) == [[share, share, str(cores)]] * 2
        assert runner.map([ForwardTask(f"{__name__}:_numba_threads", {"tag": 2},
                                       "threads-3")]) == [[cores, cores, str(cores)]]


def test_a_negative_worker_count_is_refused(tmp_path):
    with pytest.raises(ValueError, match="workers: expected an integer >= 0"):
        ForwardRunner(tmp_path, n_workers=-1)
