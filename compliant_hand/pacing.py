"""Pacing the episode loop to a clock: the live (teleoperation) loop is the episode loop with a pacer.

:class:`RateLimiter` paces ticks to a period of :class:`Clock` time and counts missed
deadlines. :func:`~compliant_hand.rollout.run_episode` calls its :meth:`~RateLimiter.wait`
once per logged sample (every ``log_every`` control steps, 10 ms by default) when given
``pacer=``; without a pacer the loop runs as fast as it can. The clock is injected
(:class:`WallClock`, or a :class:`FakeClock` in tests).
"""

from __future__ import annotations

import time
from typing import Protocol

from compliant_hand.exceptions import CompliantHandError


class Clock(Protocol):
    """Time source of the rate limiter."""

    def now(self) -> float:
        """Seconds, monotonic."""

    def sleep(self, seconds: float) -> None:
        """Wait ``seconds``."""


class WallClock:
    """``time.perf_counter`` and ``time.sleep``."""

    def now(self) -> float:  # noqa: D102
        return time.perf_counter()

    def sleep(self, seconds: float) -> None:  # noqa: D102
        if seconds > 0:
            time.sleep(seconds)


class FakeClock:
    """A clock that only moves when told: ``sleep`` advances it, ``advance`` simulates work."""

    def __init__(self, start: float = 0.0):
        self.t = float(start)
        self.slept = 0.0

    def now(self) -> float:  # noqa: D102
        return self.t

    def sleep(self, seconds: float) -> None:  # noqa: D102
        if seconds > 0:
            self.t += seconds
            self.slept += seconds

    def advance(self, seconds: float) -> None:
        """Time spent computing [s]."""
        self.t += seconds


class RateLimiter:
    """Paces ticks to ``period`` seconds of ``clock`` time and counts missed deadlines.

    Call :meth:`wait` at the end of each tick. A tick that ends after its deadline is a
    miss; the schedule then restarts from now (no burst of catch-up ticks).

    Args:
        period: seconds per tick (> 0).
        clock: the time source (default :class:`WallClock`).
    """

    def __init__(self, period: float, clock: Clock | None = None):
        if not period > 0:
            raise CompliantHandError(f"period must be > 0 s, got {period}")
        self.period = float(period)
        self.clock = clock if clock is not None else WallClock()
        self.restart()

    def restart(self) -> None:
        """Start a new schedule from now (the episode loop calls it when the episode starts)."""
        self.start = self.clock.now()
        self.deadline = self.start + self.period
        self.ticks = 0
        self.missed = 0
        self.max_late = 0.0

    def wait(self) -> bool:
        """Sleep until this tick's deadline; return False (and count it) if it was missed."""
        self.ticks += 1
        now = self.clock.now()
        late = now - self.deadline
        if late > 1e-9:
            self.missed += 1
            self.max_late = max(self.max_late, late)
            self.deadline = now + self.period
            return False
        self.clock.sleep(self.deadline - now)
        self.deadline += self.period
        return True

    def stats(self) -> dict[str, float]:
        """``ticks``, ``missed``, ``max_late_s``, ``elapsed_s``, ``period_s``."""
        return {
            "ticks": self.ticks,
            "missed": self.missed,
            "max_late_s": self.max_late,
            "elapsed_s": self.clock.now() - self.start,
            "period_s": self.period,
        }
