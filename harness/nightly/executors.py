"""Executors run ``TrialJob`` s and yield ``(job, record)`` as each finishes, in any order.

``local``: a process pool on this machine, one trial (one PyBullet DIRECT client) per worker
at a time. A worker that dies (segfault, OOM kill) breaks a ``ProcessPoolExecutor`` and every
trial in flight with it, and the pool cannot say which one killed it; so the pool is rebuilt and
the trials that were in flight are rerun one by one in a pool of their own, where a second death
names the culprit. That trial is recorded as 'error' and the run goes on.

``ray``: the same work function as Ray tasks, on an existing cluster (``address='auto'`` or
``'ray://host:10001'``) or on a local Ray started for the run with ``workers`` CPUs. Ray is an
optional extra (``pip install -e ".[ray]"``); a task whose worker dies fails with a Ray error and
is recorded as 'error' (no retries: a crash should be seen, not hidden).

The worker processes are forked before any progress thread exists (the bar is redrawn by the
parent's own loop), so forking is safe.
"""

from __future__ import annotations

import multiprocessing
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Callable, Iterator

from harness.errors import ConfigError, HarnessError
from harness.nightly.jobs import TrialJob, failed_record, run_job
from harness.trial import TrialRecord

Work = Callable[[TrialJob], TrialRecord]
Done = Iterator[tuple[TrialJob, TrialRecord]]
EXECUTORS = ("local", "ray")


def execute(jobs: list[TrialJob], executor: str = "local", workers: int = 1, address: str | None = None,
            work: Work = run_job) -> Done:
    """Run every job with the named executor; yields each job with its record as it finishes."""
    if workers < 1:
        raise ConfigError("--workers must be at least 1")
    if executor == "local":
        if address:
            raise ConfigError("--address is for --executor ray")
        return run_local(jobs, workers, work)
    if executor == "ray":
        return run_ray(jobs, workers, address, work)
    raise ConfigError(f"unknown executor {executor!r}; use one of {', '.join(EXECUTORS)}")


def run_local(jobs: list[TrialJob], workers: int, work: Work = run_job) -> Done:
    suspects: list[TrialJob] = []
    queue = list(jobs)
    while queue:
        queue, crashed = yield from _pool_pass(queue, workers, work)
        suspects += crashed
    for job in suspects:
        yield from _isolated(job, work)


def _pool_pass(queue: list[TrialJob], workers: int, work: Work):
    """Run the queue in one pool until it finishes or breaks. Returns (not yet started, in flight
    when the pool broke)."""
    context = multiprocessing.get_context("fork")
    pending = list(reversed(queue))
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        running: dict[Future, TrialJob] = {}
        while pending or running:
            while pending and len(running) < workers:
                job = pending.pop()
                running[pool.submit(work, job)] = job
            finished, _ = wait(running, return_when=FIRST_COMPLETED)
            broken = False
            for future in finished:
                job = running.pop(future)
                try:
                    record = future.result()
                except BrokenProcessPool:
                    broken = True
                    running[future] = job
                    continue
                except Exception as exc:  # the work raised: the hand could not even be opened
                    record = failed_record(job, f"worker raised {type(exc).__name__}: {exc}")
                yield job, record
            if broken:
                return list(reversed(pending)), list(running.values())
    return [], []


def _isolated(job: TrialJob, work: Work) -> Done:
    """A trial that was in flight when a worker died, run alone: if it kills this pool too, it
    was the one."""
    with ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("fork")) as pool:
        try:
            record = pool.submit(work, job).result()
        except BrokenProcessPool:
            record = failed_record(job, "the worker process died during the trial (crash or killed)")
        except Exception as exc:
            record = failed_record(job, f"worker raised {type(exc).__name__}: {exc}")
    yield job, record


def run_ray(jobs: list[TrialJob], workers: int, address: str | None, work: Work = run_job) -> Done:
    try:
        import ray
    except ImportError:
        raise HarnessError('the ray executor needs Ray: pip install -e ".[ray]"') from None
    started_here = not ray.is_initialized()
    if started_here:
        _ray_init(ray, workers, address)
    try:
        task = ray.remote(num_cpus=1, max_retries=0)(work)
        running = {task.remote(job): job for job in jobs}
        while running:
            finished, _ = ray.wait(list(running), num_returns=1)
            for ref in finished:
                job = running.pop(ref)
                try:
                    record = ray.get(ref)
                except ray.exceptions.RayError as exc:
                    record = failed_record(job, f"ray task failed: {type(exc).__name__}: {_first_line(exc)}")
                yield job, record
    finally:
        if started_here:
            ray.shutdown()


def _ray_init(ray, workers: int, address: str | None) -> None:
    try:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:
            ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    except (ConnectionError, RuntimeError, ValueError) as exc:
        raise HarnessError(f"cannot start or reach Ray{f' at {address}' if address else ''}: "
                           f"{_first_line(exc)}") from None


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else type(exc).__name__
