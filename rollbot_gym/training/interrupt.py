"""Stopping a run cleanly on ``SIGINT`` (Ctrl-C) or ``SIGTERM``: at the next step, then save.

:func:`stop_on_signals` installs handlers for the length of a ``with`` block and puts the previous
ones back after it, whatever happens (a library call leaves no handler behind). The first signal
only sets its :class:`StopFlag`; :class:`StopOnFlag`, an SB3 callback, ends ``learn`` at the next
env step where the flag is set, and the run saves what it has. A second signal raises
:class:`SecondSignal` (a ``KeyboardInterrupt``) wherever the program is: it stops at once, without
saving more; files being written then are left as they were (:mod:`rollbot_gym.training.atomic`).

Handlers can be installed only from the main thread; elsewhere the block runs without them (the flag
is never set).
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager

from stable_baselines3.common.callbacks import BaseCallback

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class SecondSignal(KeyboardInterrupt):
    """A second stop signal arrived: the run stops at once. ``signum`` is that signal."""

    def __init__(self, signum: int):
        super().__init__(f"stopped at once by a second {signal.Signals(signum).name}")
        self.signum = signum


class StopFlag:
    """Set by the first stop signal; ``signum`` says which (None while unset)."""

    def __init__(self) -> None:
        self.signum: int | None = None

    def __bool__(self) -> bool:
        return self.signum is not None

    @property
    def name(self) -> str | None:
        """``"SIGINT"``, ``"SIGTERM"``, or None."""
        return signal.Signals(self.signum).name if self.signum is not None else None

    def set(self, signum: int) -> None:
        self.signum = signum


@contextmanager
def stop_on_signals(signals: Sequence[int] = STOP_SIGNALS) -> Iterator[StopFlag]:
    """A :class:`StopFlag` that the first of ``signals`` sets during the block; a second one raises
    :class:`SecondSignal`. The previous handlers are back once the block ends."""
    flag = StopFlag()
    if not signals or threading.current_thread() is not threading.main_thread():
        yield flag
        return

    def handler(signum: int, frame: object) -> None:
        if flag:
            raise SecondSignal(signum)
        flag.set(signum)

    previous = {}
    try:
        for signum in signals:
            previous[signum] = signal.signal(signum, handler)
        yield flag
    finally:
        for signum, old in previous.items():
            # None: a handler not installed from Python, which cannot be put back; the default then
            signal.signal(signum, old if old is not None else signal.SIG_DFL)


class StopOnFlag(BaseCallback):
    """Ends ``learn`` at the first env step where ``flag`` is set (returns False from ``on_step``)."""

    def __init__(self, flag: StopFlag, verbose: int = 0):
        super().__init__(verbose)
        self.flag = flag
        self.stopped_at: int | None = None

    def _on_step(self) -> bool:
        if not self.flag:
            return True
        self.stopped_at = self.num_timesteps
        if self.verbose:
            print(f"{self.flag.name} at {self.num_timesteps} steps: stopping")
        return False
