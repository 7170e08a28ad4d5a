"""Ctrl-C inside compiled code, given back as the ``KeyboardInterrupt`` it is.

Python raises ``KeyboardInterrupt`` at the next bytecode after SIGINT. When that bytecode runs inside
a call from numba's dispatcher (the control step's jitted kernels, :mod:`rollbot_gym.sim.kernels`), the
dispatcher reports a ``SystemError`` ("returned a result with an exception set") caused by it, and a
command's ``except KeyboardInterrupt`` would miss it. :func:`plain_interrupts` turns such an error
back into the interrupt, so a long command still stops with its one line and status 130.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager


def caused_by_interrupt(exc: BaseException) -> bool:
    """Whether ``exc`` is, or was caused by, a ``KeyboardInterrupt`` (its ``__cause__`` and
    ``__context__`` chain)."""
    seen: set[int] = set()
    current: BaseException | None = exc
    while current is not None and id(current) not in seen:
        if isinstance(current, KeyboardInterrupt):
            return True
        seen.add(id(current))
        current = current.__cause__ or current.__context__
    return False


@contextmanager
def plain_interrupts() -> Iterator[None]:
    """Within the block, a ``SystemError`` caused by a ``KeyboardInterrupt`` is raised as a
    ``KeyboardInterrupt`` (from it); any other error is left as it is."""
    try:
        yield
    except SystemError as exc:
        if caused_by_interrupt(exc):
            raise KeyboardInterrupt from exc
        raise
