"""A stop asked for by a signal the command line took (`cli`), for long work to honour where
it runs.

The command line stops a run between frames. Some work comes before a run's first frame and can
take long: simulating every frame the default camera frames, or the frames before the first one
asked for. That work calls `check` as it goes, and stops there the same way.
"""

from __future__ import annotations

__all__ = ["StopRequested", "ask", "check", "clear"]

#: the signals that asked for a stop, first first
_ASKED: list[int] = []


class StopRequested(BaseException):
    """A signal asked the run to stop: it stops by the one way out (`cli.run`'s), with whole
    frames only. A BaseException, so that no handler of ordinary errors takes it."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def ask(signum: int) -> None:
    """Ask for a stop (from a signal handler: it only notes the signal)."""
    _ASKED.append(signum)


def clear() -> None:
    """Forget the stops asked for (a run is over)."""
    _ASKED.clear()


def check() -> None:
    """Stop here if a stop was asked for."""
    if _ASKED:
        raise StopRequested(_ASKED[0])
