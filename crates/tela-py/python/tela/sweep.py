"""Parameter sweeps: every combination of a grid of scene values, run on
every core of this machine or on a Ray cluster.

A grid key is a dotted path into the scene's keys (those of a scene file,
crates/tela/src/scene.rs), with list indices as numbers:
``"collider.0.friction"``, ``"solver.dt_s"``, ``"cloth.nx"``,
``"sphere.radius_m"``. Each run is a row: the grid values, then each metric
at the last frame, then ``frames`` (frames completed) and ``error`` (None, or
the exception's message: a bad value, an unstable time step, a blow-up). A
failed run never stops the sweep.
"""

from __future__ import annotations

import copy
import itertools
import os
from typing import Any, Callable, Dict, Iterable, List, Mapping, Optional, Sequence, Union

Metric = Union[str, Callable[[Any], Any]]

__all__ = ["sweep"]


def sweep(
    base_scene: Any,
    grid: Mapping[str, Iterable[Any]],
    frames: Optional[int] = None,
    metrics: Optional[Sequence[Metric]] = None,
    *,
    engine: str = "local",
    backend: str = "cpu",
    precision: str = "f32",
    workers: Optional[int] = None,
    address: Optional[str] = None,
    force: bool = False,
    as_frame: Optional[bool] = None,
):
    """Runs ``base_scene`` once for every combination of ``grid``'s values.

    base_scene: a preset name, a path, TOML text or a dict (as ``Simulation``).
    grid: dotted scene key -> values, e.g. ``{"collider.0.friction": [0.1, 0.2],
        "solver.dt_s": [1e-4, 5e-5]}``; combinations in ``itertools.product``
        order (the last key varies fastest).
    frames: frames per run (default: the scene's ``solver.frames``).
    metrics: what each row reports, at the last frame: names of
        ``Simulation.metrics()`` (``tela.METRICS``, metrics.csv's columns), or
        picklable callables ``f(sim)`` whose row key is ``f.__name__`` (default:
        every name of ``tela.METRICS``).
    engine: ``"local"`` (one process per core, ``workers`` of them) or
        ``"ray"`` (one task per run, one CPU each, on the cluster of
        ``ray.init(address=address)``, or on a local one when ``address`` is
        None and Ray is not initialised yet; tela must be importable on every
        node).
    backend, precision, force: as ``Simulation`` (each CPU run uses one
        thread: the parallelism is across runs; thread counts never change the bits).
    as_frame: True for a pandas DataFrame, False for a list of dicts; None
        (default): a DataFrame when pandas is installed, else the list.
    """
    import tela

    base = tela.validate(base_scene, force=True)
    keys = list(grid)
    values = [list(grid[k]) for k in keys]
    if frames is None:
        frames = int(base["solver"]["frames"])
    metrics = list(tela.METRICS if metrics is None else metrics)
    tasks = [
        _Task(dict(zip(keys, combo)), base, frames, metrics, backend, precision, force)
        for combo in itertools.product(*values)
    ]
    if engine == "local":
        rows = _run_local(tasks, workers)
    elif engine == "ray":
        rows = _run_ray(tasks, address)
    else:
        raise ValueError(f"engine={engine!r}: use 'local' or 'ray'")
    return _table(rows, as_frame)


class _Task:
    """One run: the grid values and what to do with them (picklable)."""

    def __init__(self, params, base, frames, metrics, backend, precision, force):
        self.params = params
        self.base = base
        self.frames = frames
        self.metrics = metrics
        self.backend = backend
        self.precision = precision
        self.force = force

    def error_row(self, message: str) -> Dict[str, Any]:
        row: Dict[str, Any] = dict(self.params)
        row.update({_metric_name(m): None for m in self.metrics})
        row.update(frames=0, error=message)
        return row


def _metric_name(m: Metric) -> str:
    return m if isinstance(m, str) else getattr(m, "__name__", repr(m))


def _set_key(scene: Dict[str, Any], key: str, value: Any) -> None:
    """Sets a dotted key; numbers index lists. Raises SceneError naming the key."""
    import tela

    parts = key.split(".")
    node: Any = scene
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        where = ".".join(parts[: i + 1])
        if isinstance(node, list):
            if not part.lstrip("-").isdigit() or not -len(node) <= int(part) < len(node):
                raise tela.SceneError(
                    f"grid key `{key}`: `{where}` indexes a list of {len(node)}\n"
                    f"  fix: give an index from 0 to {len(node) - 1}"
                )
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                # A missing table is made: the scene's own validation names any unknown key.
                node = node.setdefault(part, {})
        else:
            raise tela.SceneError(f"grid key `{key}`: `{'.'.join(parts[:i])}` is a value, not a table or a list")


def _run_one(task: _Task) -> Dict[str, Any]:
    """Runs one task; every failure is the row's error."""
    import tela

    try:
        scene = copy.deepcopy(task.base)
        for k, v in task.params.items():
            _set_key(scene, k, v)
        threads = 1 if task.backend == "cpu" else None
        sim = tela.Simulation(scene, task.backend, task.precision, force=task.force, threads=threads)
        row: Dict[str, Any] = dict(task.params)
        try:
            sim.step(task.frames)
            error = None
        except tela.SolverError as e:
            error = f"SolverError: {e}"
        m = sim.metrics()
        for metric in task.metrics:
            row[_metric_name(metric)] = m[metric] if isinstance(metric, str) else metric(sim)
        row.update(frames=sim.frame, error=error)
        return row
    except KeyboardInterrupt:
        raise
    except BaseException as e:  # a bad value, a panic, a failing metric: the row says which
        return task.error_row(f"{type(e).__name__}: {e}")


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _run_local(tasks: List[_Task], workers: Optional[int]) -> List[Dict[str, Any]]:
    workers = min(workers or _cores(), max(len(tasks), 1))
    if workers <= 1:
        return [_run_one(t) for t in tasks]
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    # Spawned workers, not forked: a fork would copy this process's thread pools without their threads.
    ctx = multiprocessing.get_context("spawn")
    rows = []
    with ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as pool:
        futures = [pool.submit(_run_one, t) for t in tasks]
        for t, f in zip(tasks, futures):
            try:
                rows.append(f.result())
            except Exception as e:  # the worker process died (a crash, out of memory)
                rows.append(t.error_row(f"{type(e).__name__}: the worker process died: {e}"))
    return rows


def _run_ray(tasks: List[_Task], address: Optional[str]) -> List[Dict[str, Any]]:
    try:
        import ray
    except ImportError as e:
        raise ImportError("engine='ray' needs Ray: pip install ray") from e
    if not ray.is_initialized():
        ray.init(address=address)
    remote = ray.remote(num_cpus=1)(_run_one)
    refs = [remote.remote(t) for t in tasks]
    rows = []
    for t, ref in zip(tasks, refs):
        try:
            rows.append(ray.get(ref))
        except Exception as e:  # the task's worker died, or the cluster lost its node
            rows.append(t.error_row(f"{type(e).__name__}: {e}"))
    return rows


def _table(rows: List[Dict[str, Any]], as_frame: Optional[bool]):
    if as_frame is False:
        return rows
    try:
        import pandas
    except ImportError:
        if as_frame:
            raise
        return rows
    return pandas.DataFrame(rows)
