"""Ctrl-C that keeps finished work.

The command line calls :func:`install`: from then on the first SIGINT sets a flag.  Inside a
:func:`deferred` region (the simulator's loop over chunks) nothing else happens: the loop sees
:func:`requested` after its current chunk and stops there.  Outside such a region, the first
SIGINT raises :class:`KeyboardInterrupt` as usual.  A second SIGINT always raises at once.

The command that was interrupted writes what is finished (marked partial) and raises
:class:`Interrupted` with a one-line message; the command line prints it and exits with 130.
"""
from __future__ import annotations

import contextlib
import signal
import threading

__all__ = ["Interrupted", "install", "deferred", "requested", "clear", "EXIT_STATUS"]

#: exit status after Ctrl-C (128 + SIGINT)
EXIT_STATUS = 130

_state = {"requested": False, "depth": 0, "count": 0}


class Interrupted(KeyboardInterrupt):
    """Raised after an interrupted command has written its finished part; ``args[0]`` is a one-line message."""

    def __init__(self, message: str, result=None):
        super().__init__(message)
        self.message, self.result = message, result


def requested() -> bool:
    """True once SIGINT was received (until :func:`clear`)."""
    return _state["requested"]


def clear():
    _state.update(requested=False, count=0)


def _handler(signum, frame):
    _state["requested"] = True
    _state["count"] += 1
    if _state["depth"] > 0 and _state["count"] == 1:
        return
    raise KeyboardInterrupt


def install():
    """Install the SIGINT handler (main thread only); returns the previous handler, or None."""
    if threading.current_thread() is not threading.main_thread():
        return None
    clear()
    return signal.signal(signal.SIGINT, _handler)


@contextlib.contextmanager
def deferred():
    """A region where the first SIGINT only sets the flag (the code checks :func:`requested`)."""
    _state["depth"] += 1
    try:
        yield
    finally:
        _state["depth"] -= 1
