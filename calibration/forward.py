"""Forward runs on Dask, each result cached on disk, so a killed calibration resumes.

A :class:`ForwardTask` names a model function by import path (``"module:function"``) and
carries small JSON-able keyword arguments: parameter values, condition, mesh level, never
arrays, because Dask ships them to workers that may sit on other nodes (design notes,
"Distribution"). The FE tensile model plugs in as ``"fem_tensile:run_tensile"`` with
``{"params": ..., "condition": ..., "options": ...}``; :func:`point_forward` is the cheap
material-point model with the same shape.

Cache: one JSON file per :func:`cache_key` in the cache folder, written atomically (temp file
and rename) by the client as each run completes, so an interrupted map leaves only whole
files and the next map computes only what is missing. The runner returns what it stored, read
back through the same decoder, so a result is identical whether it was computed in-process,
on a LocalCluster, on an external scheduler or read from the cache.

Results may be JSON values, numpy arrays and scalars, and dataclasses of those (rebuilt from
their import path, so their class must be importable where the cache is read).
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import importlib
import json
import os
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from material.fileio import InputError, atomic_write_text
from material.params import load, with_jc_values
from material.point import strain_path, uniaxial_curve
from material.progress import progress_bar
from material.units import KELVIN

CACHE_FORMAT = "ionoheal-forward-1"  # bump when the cache file layout or the encoding changes
POINT_MODEL_VERSION = "point-1"  # bump when material.point's output changes for equal inputs


class ForwardError(RuntimeError):
    """One or more forward runs raised; the others were stored in the cache."""


def canonical_json(obj: Any) -> str:
    """Sorted keys, no spaces, shortest round-trip floats; NaN and inf refused."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), allow_nan=False,
                      default=_plain)


def _plain(obj: Any) -> Any:
    if isinstance(obj, np.ndarray):
        raise TypeError("arrays are not task inputs: pass parameter values, not data")
    if isinstance(obj, np.generic):
        return obj.item()
    raise TypeError(f"not JSON-able: {type(obj).__name__}")


@dataclass(frozen=True)
class ForwardTask:
    """One forward run: ``function(**kwargs)``, where function is ``"module:function"``.

    kwargs are stored as their JSON round trip (tuples become lists, numpy scalars Python
    numbers), so equal tasks compare and hash equal. version names the model's version: a
    change of it (the model's MODEL_VERSION constant, say) gives new cache keys.
    """

    function: str
    kwargs: dict[str, Any]
    version: str = "1"

    def __post_init__(self) -> None:
        module, _, name = self.function.partition(":")
        if not module or not name.isidentifier():
            raise ValueError(f"function: expected 'module:function', got {self.function!r}")
        try:
            plain = json.loads(canonical_json(dict(self.kwargs)))
        except (TypeError, ValueError) as exc:
            raise ValueError(f"kwargs of {self.function}: expected finite JSON-able values "
                             f"({exc})") from None
        object.__setattr__(self, "kwargs", plain)

    def __hash__(self) -> int:  # the generated one would hash the dict and fail
        return hash(cache_key(self))

    def document(self) -> dict[str, Any]:
        return {"function": self.function, "kwargs": self.kwargs, "version": self.version}


def cache_key(task: ForwardTask) -> str:
    """sha256 hex of the canonical JSON of the task, its model version and the cache format."""
    text = canonical_json({**task.document(), "format": CACHE_FORMAT})
    return hashlib.sha256(text.encode()).hexdigest()


# ---------------------------------------------------------------- result encoding


def encode(obj: Any) -> Any:
    """A JSON-able form of a result (arrays and dataclasses tagged); see :func:`decode`."""
    if isinstance(obj, np.ndarray):
        return {"__ndarray__": obj.tolist(), "dtype": obj.dtype.str, "shape": list(obj.shape)}
    if isinstance(obj, np.generic):
        return obj.item()
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        cls = type(obj)
        return {"__dataclass__": f"{cls.__module__}:{cls.__qualname__}",
                "fields": {f.name: encode(getattr(obj, f.name))
                           for f in dataclasses.fields(obj) if f.init}}
    if isinstance(obj, dict):
        if not all(isinstance(k, str) for k in obj):
            raise TypeError("result dicts need string keys")
        return {k: encode(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [encode(v) for v in obj]
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    raise TypeError(f"cannot store a result of type {type(obj).__name__}")


def decode(obj: Any) -> Any:
    if isinstance(obj, dict):
        if "__ndarray__" in obj:
            return np.array(obj["__ndarray__"], dtype=obj["dtype"]).reshape(obj["shape"])
        if "__dataclass__" in obj:
            return _import(obj["__dataclass__"])(**{k: decode(v)
                                                    for k, v in obj["fields"].items()})
        return {k: decode(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode(v) for v in obj]
    return obj


def _import(path: str) -> Any:
    module, _, name = path.partition(":")
    target: Any = importlib.import_module(module)
    for part in name.split("."):
        target = getattr(target, part)
    return target


def evaluate(function: str, kwargs: dict[str, Any], threads: int | None = None
             ) -> tuple[Any, float]:
    """Run one task where it lands (worker or here): (encoded result, wall time [s]).

    threads: Numba threads for this task's parallel loops (at most the worker's pool); None
    leaves the process's setting alone.
    """
    if threads is not None:
        import numba  # noqa: PLC0415

        numba.set_num_threads(max(1, min(threads, numba.config.NUMBA_NUM_THREADS)))
    start = time.perf_counter()
    result = _import(function)(**kwargs)
    return encode(result), time.perf_counter() - start


# ---------------------------------------------------------------- runner


def _cores() -> int:
    with contextlib.suppress(AttributeError):
        return len(os.sched_getaffinity(0))  # the cores this process may use, not the host's
    return os.cpu_count() or 1


class ForwardRunner:
    """Evaluate ForwardTasks through the cache, on Dask or in this process.

    scheduler None and n_workers None or > 0: a ``distributed.LocalCluster`` of n_workers
    processes (default one per core) with one Dask thread each; the cores are shared out
    among the tasks of a map that run at once, cores // min(tasks, workers) Numba threads
    each: one per task when every worker of the default cluster is busy, all the cores for a
    lone FE run. NUMBA_NUM_THREADS, when set, replaces the core count. scheduler an
    address: a Client on that existing cluster (n_workers ignored). n_workers 0: no Dask,
    tasks run here one after another (debugging, tiny jobs). log_path: one JSON line per
    completed evaluation (key, task, wall time of the computation, cached or not). Use as a
    context manager.
    """

    def __init__(self, cache_dir: str | Path, scheduler: str | None = None,
                 n_workers: int | None = None, progress: bool = True,
                 log_path: str | Path | None = None) -> None:
        if n_workers is not None and n_workers < 0:
            raise InputError(f"workers: expected an integer >= 0 (0: in-process), got "
                             f"{n_workers}")
        if n_workers == 0 and scheduler is not None:
            raise InputError("n_workers=0 runs in-process: give no scheduler address")
        self.cache_dir = Path(cache_dir)
        self.scheduler, self.n_workers, self.progress = scheduler, n_workers, progress
        self.log_path = None if log_path is None else Path(log_path)
        self.computed = self.cached = 0  # counts of the last map()
        self._client = self._cluster = None
        self._pool_threads = 0  # Numba threads of each worker we started (0: not ours)

    def __enter__(self) -> ForwardRunner:
        self.cache_dir.mkdir(parents=True, exist_ok=True)
        if self.n_workers == 0:
            return self
        from distributed import Client, LocalCluster  # only the Dask modes need Dask

        if self.scheduler is None:
            import dask  # noqa: PLC0415

            # Each worker's Numba pool may use every core; _run gives each task its share
            # (numba.set_num_threads): one thread each when the workers are all busy, since
            # threads inside busy processes only contend; all of them for a lone task.
            # Set before the worker's interpreter starts (Dask's pre-spawn environment):
            # passed as the nanny's env= it comes too late for Numba.
            self._pool_threads = int(os.environ.get("NUMBA_NUM_THREADS", _cores()))
            key = "distributed.nanny.pre-spawn-environ"
            spawn_env = {**dask.config.get(key, {}),
                         "NUMBA_NUM_THREADS": str(self._pool_threads), "OMP_NUM_THREADS": "1"}
            with dask.config.set({key: spawn_env}):
                self._cluster = LocalCluster(
                    n_workers=self.n_workers or _cores(), processes=True,
                    # ":0", a free port: None still binds 8787 and warns when it is taken
                    # (dask/distributed#8136)
                    threads_per_worker=1, dashboard_address=":0")
            self._client = Client(self._cluster)
        else:
            self._client = Client(self.scheduler)
        return self

    def __exit__(self, *exc: object) -> None:
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None

    def path(self, key: str) -> Path:
        return self.cache_dir / f"{key}.json"

    def map(self, tasks: Sequence[ForwardTask]) -> list[Any]:
        """Results of ``tasks`` in input order: cached ones read, the rest computed and stored
        as each completes. Equal tasks run once. Raises ForwardError after the others are
        stored when any run raised."""
        if self.n_workers != 0 and self._client is None:
            raise RuntimeError("ForwardRunner: use it as a context manager (with ...)")
        keys = [cache_key(t) for t in tasks]
        results: dict[str, Any] = {}
        todo: dict[str, ForwardTask] = {}
        for task, key in zip(tasks, keys, strict=True):
            if key in results or key in todo:
                continue
            hit = self._load(key, task)
            if hit is None:
                todo[key] = task
            else:
                results[key] = decode(hit["result"])
                self._log(key, task, hit.get("wall_s"), cached=True)
        self.cached, self.computed = len(results), 0
        failures: list[tuple[ForwardTask, BaseException]] = []
        with progress_bar(len(results) + len(todo), "forward runs", "run", len(results),
                          disable=not self.progress) as bar:
            for key, outcome in self._run(todo):
                if isinstance(outcome, BaseException):
                    failures.append((todo[key], outcome))
                else:
                    results[key] = self._store(key, todo[key], *outcome)
                    self.computed += 1
                bar.update()
        if failures:
            task, exc = failures[0]
            raise ForwardError(
                f"{len(failures)} of {len(todo)} forward runs failed (the others are cached); "
                f"first: {task.function}({canonical_json(task.kwargs)}): {exc!r}") from exc
        return [results[k] for k in keys]

    def _run(self, todo: dict[str, ForwardTask]) -> Iterator[tuple[str, Any]]:
        """(key, (encoded result, wall time) or the exception), in order of completion."""
        if self._client is None:
            for key, task in todo.items():
                try:
                    yield key, evaluate(task.function, task.kwargs)
                except Exception as exc:  # reported with the others at the end
                    yield key, exc
            return
        from distributed import as_completed

        threads = None  # on a cluster we did not start, its workers' settings hold
        if self._cluster is not None:
            busy = max(1, min(len(todo), len(self._cluster.workers)))
            threads = max(1, self._pool_threads // busy)
        futures = {self._client.submit(evaluate, task.function, task.kwargs, threads,
                                       key=f"forward-{key}"): key for key, task in todo.items()}
        for future in as_completed(futures):
            key = futures.pop(future)
            yield key, (future.exception() if future.status == "error" else future.result())

    def _load(self, key: str, task: ForwardTask) -> dict | None:
        """The cache record of ``key``, or None when absent, unreadable or for another task."""
        try:
            record = json.loads(self.path(key).read_text())
        except (OSError, ValueError):
            return None
        if (not isinstance(record, dict) or record.get("format") != CACHE_FORMAT
                or record.get("task") != task.document() or "result" not in record):
            return None
        return record

    def _store(self, key: str, task: ForwardTask, encoded: Any, wall_s: float) -> Any:
        record = {"format": CACHE_FORMAT, "key": key, "task": task.document(),
                  "wall_s": wall_s, "result": encoded}
        text = json.dumps(record)  # NaN allowed in results: Python's JSON reads it back
        atomic_write_text(self.path(key), text)
        self._log(key, task, wall_s, cached=False)
        return decode(json.loads(text)["result"])  # what a later cached read returns

    def _log(self, key: str, task: ForwardTask, wall_s: float | None, cached: bool) -> None:
        if self.log_path is None:
            return
        line = json.dumps({"key": key, "function": task.function, "kwargs": task.kwargs,
                           "version": task.version, "wall_s": wall_s, "cached": cached,
                           "time": time.time()})
        with open(self.log_path, "a", encoding="utf-8") as fh:
            fh.write(line + "\n")


# ---------------------------------------------------------------- the material-point model


def point_forward(params: dict[str, float], condition: dict[str, float],
                  options: dict[str, Any] | None = None) -> list[float]:
    """Material-point Cauchy stress [MPa] along ``strain_path(max_strain, n_steps)``.

    params: Johnson–Cook values in edge units (A_MPa, B_MPa, n, m, C, theta_trans_K,
    theta_melt_K, eps0_per_s; any subset) over the base preset. condition: temperature_C,
    strain_rate_per_s, max_strain (default 1). options: n_steps (the "mesh level", default
    1000), base (preset or TOML path, default table3), thermal (default isothermal).
    """
    options = options or {}
    material = with_jc_values(load(options.get("base", "table3")), params)
    path = strain_path(condition.get("max_strain", 1.0), options.get("n_steps", 1000))
    curve = uniaxial_curve(material, condition["temperature_C"] + KELVIN,
                           condition["strain_rate_per_s"], path,
                           options.get("thermal", "isothermal"))
    return (curve.stress_Pa / 1e6).tolist()


def point_task(params: dict[str, float], temperature_C: float, strain_rate_per_s: float,
               max_strain: float = 1.0, n_steps: int = 1000, base: str = "table3") -> ForwardTask:
    """The ForwardTask of one :func:`point_forward` run."""
    return ForwardTask("calibration.forward:point_forward", {
        "params": params,
        "condition": {"temperature_C": temperature_C, "strain_rate_per_s": strain_rate_per_s,
                      "max_strain": max_strain},
        "options": {"n_steps": n_steps, "base": base},
    }, POINT_MODEL_VERSION)
