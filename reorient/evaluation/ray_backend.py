"""The Ray backend of an evaluation: one Ray task per scene, the rows returned to the driver.

Loaded by :func:`reorient.evaluation.runner.evaluate` only for ``backend="ray"`` (Ray is the
optional extra ``pip install -e ".[ray]"``). The driver (the process that called ``evaluate``)
alone appends rows to ``trials.jsonl``, so resuming, the ``run.json`` check and the rows are those
of the local backend: a scene's rows depend on ``(seed, scene)`` alone, never on where it ran.

Without an address a local Ray instance with ``workers`` CPUs is started and shut down at the
end. With one (``"auto"``, or the ``HEAD_IP:6379`` that ``ray start --head`` printed) the driver
joins that cluster and each scene takes one CPU wherever Ray places it; every node must have the
same ``reorient`` installed (its models ship in the package). A Ray already initialised in this
process (a notebook, or :func:`session` around several evaluations) is used as it is and left
running.
"""

from __future__ import annotations

import contextlib
import logging
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import ray


@contextlib.contextmanager
def session(workers: int, address: str | None) -> Iterator[None]:
    """Ray initialised for the block: joined at ``address``, or a local instance with
    ``workers`` CPUs; shut down at the end if it was started here."""
    started = not ray.is_initialized()
    if started:
        ray.init(
            address=address,
            num_cpus=workers if address is None else None,
            include_dashboard=False,
            logging_level=logging.WARNING,
            log_to_driver=False,  # the workers' warnings stay in Ray's session logs
        )
    try:
        yield
    finally:
        if started:
            ray.shutdown()


@contextlib.contextmanager
def scene_results(
    func: Callable[[tuple], Any], jobs: Sequence[tuple], workers: int, address: str | None
) -> Iterator[Iterator[Any]]:
    """``func(job)`` for every job as Ray tasks (one CPU each), yielded as they finish; on
    leaving, the tasks still running are cancelled."""
    with session(workers, address):
        task = ray.remote(num_cpus=1, max_retries=0)(func)
        pending = [task.remote(job) for job in jobs]

        def finished() -> Iterator[Any]:
            while pending:
                done, rest = ray.wait(pending, num_returns=1)
                pending[:] = rest
                yield ray.get(done[0])

        try:
            yield finished()
        finally:
            for ref in pending:
                ray.cancel(ref, force=True)
