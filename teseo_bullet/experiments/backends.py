"""Where runs are computed: in this process, in a local process pool, or on Ray.

Every backend calls the same pure task function (:func:`execute`) and hands its result
back to the driver, which does all the writing; so the bytes of a dataset cannot depend on
the backend or on the number of workers. Ray is imported only when asked for.
"""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing as mp
import os
import queue as queue_mod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from teseo_bullet.errors import TeseoError

RAY_INSTALL = "pip install 'teseo-bullet[ray]'"
BACKENDS = ("local", "ray")



class TaskKind(StrEnum):
    """What a worker computes: the probe grid, or one whole run."""

    PROBE = "probe"
    RUN = "run"


@dataclass(frozen=True)
class Task:
    """One unit of work for a worker (``run`` only for :attr:`TaskKind.RUN`)."""

    kind: TaskKind
    run: int = -1


ResultCallback = Callable[[Task, Any], None]
ProgressCallback = Callable[[dict[str, Any]], None]


def execute(tree: Any, world_texts: dict, task: Task, progress: ProgressCallback | None) -> Any:
    """Compute one task: a whole run (RunResult) or the probe grid (ProbeResult)."""
    from teseo_bullet.experiments import probe, rollout

    if task.kind is TaskKind.RUN:
        return rollout.compute_run(tree, task.run, world_texts, progress)
    if task.kind is TaskKind.PROBE:
        return probe.compute_probe(tree, world_texts)
    raise ValueError(f"unknown task {task!r}")


def import_ray() -> Any:
    """Import Ray, or explain how to install it."""
    try:
        import ray
    except ImportError:
        raise TeseoError(f"--backend ray: Ray is not installed; install it with: {RAY_INSTALL}") from None
    return ray


def default_workers(n_tasks: int) -> int:
    return max(1, min(n_tasks, os.cpu_count() or 1))


# -- local ------------------------------------------------------------------------------

_worker_queue: Any = None


def _init_worker(q: Any) -> None:
    global _worker_queue
    _worker_queue = q
    # PyBullet's C code prints banners on stdout at every connect; a worker has nothing to
    # say there (results and errors come back through the pool), so keep the driver's
    # progress bar and summary readable. stderr is left alone for tracebacks.
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)
    os.close(devnull)


def _pool_execute(tree: Any, world_texts: dict, task: Task) -> Any:
    q = _worker_queue
    return execute(tree, world_texts, task, q.put if q is not None else None)


def _drain(q: Any, on_progress: ProgressCallback) -> None:
    while True:
        try:
            msg = q.get_nowait()
        except queue_mod.Empty:
            return
        on_progress(msg)


def run_local(tree: Any, world_texts: dict, tasks: Sequence[Task], workers: int,
              on_result: ResultCallback, on_progress: ProgressCallback) -> None:
    """Run ``tasks`` in this process (workers == 1) or a pool of ``workers`` processes."""
    if workers <= 1 or len(tasks) <= 1:
        for task in tasks:
            on_result(task, execute(tree, world_texts, task, on_progress))
        return
    # spawn, not fork: the driver may already hold a PyBullet client or threads.
    ctx = mp.get_context("spawn")
    q = ctx.Queue()
    pool = cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker, initargs=(q,))
    try:
        futures = {pool.submit(_pool_execute, tree, world_texts, task): (i, task) for i, task in enumerate(tasks)}
        pending = set(futures)
        while pending:
            done, pending = cf.wait(pending, timeout=0.2, return_when=cf.FIRST_COMPLETED)
            _drain(q, on_progress)
            # several may finish within one wait: hand them over in the order they were given
            for f in sorted(done, key=lambda f: futures[f][0]):
                on_result(futures[f][1], f.result())
        _drain(q, on_progress)
    except BaseException:
        # Ctrl-C or a failed run: stop the other workers now; completed runs are on disk.
        # (the process table is private and emptied by shutdown: read it first)
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            p.terminate()
        raise
    else:
        pool.shutdown(wait=True)
    finally:
        q.close()


# -- Ray --------------------------------------------------------------------------------


def run_ray(tree: Any, world_texts: dict, tasks: Sequence[Task], address: str | None,
            on_result: ResultCallback, on_progress: ProgressCallback, workers: int | None = None) -> None:
    """Run ``tasks`` as Ray tasks (one CPU each) on the cluster at ``address``.

    With no address and no Ray already initialised in this process, a local Ray is started
    with ``workers`` CPUs (default: all).
    """
    ray = import_ray()
    from ray.util.queue import Queue

    if not ray.is_initialized():
        local = {"num_cpus": workers} if address is None and workers is not None else {}
        ray.init(address=address, include_dashboard=False, log_to_driver=False, **local)
    q = Queue()
    remote = ray.remote(num_cpus=1)(_ray_execute)
    tree_ref = ray.put(tree)
    refs = {remote.remote(tree_ref, world_texts, task, q): (i, task) for i, task in enumerate(tasks)}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1, timeout=0.2)
            _drain_ray(q, on_progress)
            for ref in sorted(done, key=lambda r: refs[r][0]):
                on_result(refs[ref][1], ray.get(ref))
        _drain_ray(q, on_progress)
    except BaseException:
        for ref in pending:
            ray.cancel(ref, force=True)
        raise
    finally:
        ray.kill(q.actor)


def _ray_execute(tree: Any, world_texts: dict, task: Task, q: Any) -> Any:
    return execute(tree, world_texts, task, q.put)


def _drain_ray(q: Any, on_progress: ProgressCallback) -> None:
    n = q.qsize()
    if n:
        for msg in q.get_nowait_batch(n):
            on_progress(msg)
