"""A progress bar with an estimated time to go for one rollout (slow with a video).

How long a scene takes is not known before its objects are planned, so the estimate counts
simulated time: each object still to handle is expected to take as long as the ones handled so
far did (``OBJECT_SIM_S`` before the first is done), and wall time per simulated second is what
it has been so far.
"""

from __future__ import annotations

import sys
import time
from typing import Any, TextIO

#: Simulated time expected per object before one has been handled [s] (a slip pivot of a
#: standard object takes about 11 s: approach, grasp, pivot, release, retreat, holds).
OBJECT_SIM_S = 11.0
#: Width of the bar [characters].
BAR_WIDTH = 24
#: Seconds of wall time between updates: on a terminal (redrawn in place), and elsewhere (a log
#: file or CI, one line each).
TTY_PERIOD_S, LOG_PERIOD_S = 0.25, 10.0


class ProgressBar:
    """A per-step callback that draws ``label [#####-----] 42% 2/3 objects, 12 s, ETA 15 s``.

    The rollout calls :meth:`start` once it knows how many objects it will handle,
    :meth:`add_objects` for retries, :meth:`object_done` after each attempt, and :meth:`close`
    at the end.

    Args:
        label: The bar's name (e.g. the grasp model).
        stream: Where it is drawn (standard error by default).
    """

    def __init__(self, label: str, stream: TextIO | None = None) -> None:
        self.label = label
        self.stream = stream if stream is not None else sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.period = TTY_PERIOD_S if self.tty else LOG_PERIOD_S
        self.wall0 = self.wall_start = time.perf_counter()
        self.last_draw = -float("inf")
        self.n_objects = 0
        self.done = 0
        self.sim0 = 0.0  # simulated time when handling began
        self.sim_done = 0.0  # simulated time when the last object was done
        self.sim_now = 0.0

    def start(self, n_objects: int, sim_time: float) -> None:
        """Handling of ``n_objects`` begins at simulated time ``sim_time`` [s]."""
        self.n_objects, self.sim0, self.sim_done, self.sim_now = n_objects, sim_time, sim_time, 0.0
        self.wall_start = time.perf_counter()

    def add_objects(self, n: int) -> None:
        """``n`` more attempts are planned (retries)."""
        self.n_objects += n

    def object_done(self) -> None:
        """An attempt at an object is done."""
        self.done += 1
        self.sim_done = self.sim_now

    def fraction(self) -> float:
        """The estimated fraction of the rollout done (0 to 1)."""
        if self.n_objects == 0:
            return 0.0
        per_object = (self.sim_done - self.sim0) / self.done if self.done else OBJECT_SIM_S
        spent, current = self.sim_now - self.sim0, self.sim_now - self.sim_done
        if self.done >= self.n_objects:  # the way home
            return 1.0
        # The object in hand takes at least as long as it has so far.
        this = max(per_object, current / 0.95)
        total = (self.sim_done - self.sim0) + this + per_object * (self.n_objects - self.done - 1)
        return min(max(spent / total, 0.0), 1.0)

    def __call__(self, data: Any) -> None:
        self.sim_now = float(data.time)
        now = time.perf_counter()
        if now - self.last_draw >= self.period:
            self.last_draw = now
            self._draw(now)

    def _draw(self, now: float, final: bool = False) -> None:
        f = 1.0 if final else self.fraction()
        elapsed = now - self.wall0
        rate = (now - self.wall_start) / f if f > 0.02 else 0.0  # wall s per rollout, so far
        eta = f"ETA {rate * (1 - f):.0f} s" if rate and f < 1 else "ETA -"
        filled = round(BAR_WIDTH * f)
        objects = f"{self.done}/{self.n_objects} objects" if self.n_objects else "settling"
        line = (
            f"{self.label} [{'#' * filled}{'-' * (BAR_WIDTH - filled)}] {100 * f:3.0f}% "
            f"{objects}, {elapsed:.0f} s" + ("" if final else f", {eta}")
        )
        if self.tty:
            self.stream.write("\r" + line.ljust(79) + ("\n" if final else ""))
        else:
            self.stream.write(line + "\n")
        self.stream.flush()

    def close(self) -> None:
        """Draw the finished bar."""
        self._draw(time.perf_counter(), final=True)
