"""SIGINT (Ctrl-C) and SIGTERM: stop a run cleanly and keep what it computed.

While :class:`Interrupts` is installed, a signal is only noted while a run is stepping (the run
loop asks :meth:`Interrupts.pending` between chunks, well within a second, and returns its
samples so far); at any other moment (reading the scenario, the first compile, building the
solver) it raises :class:`Interrupted` at once -- except inside an import: an exception raised
in the middle of a module's import leaves it half-initialised (numpy, yaml: "cannot load module
more than once per process" at the next import, a traceback instead of the summary), so there
the signal is noted and delivered again every :data:`RETRY_S` seconds until the import is done.
Exit status ``128 + signal number``: 130 for SIGINT, 143 for SIGTERM.
"""

from __future__ import annotations

import _thread
import contextlib
import signal
import threading

from cosim.core.errors import CosimError

SIGNALS = (signal.SIGINT, signal.SIGTERM)

RETRY_S = 0.02
"""Seconds between two deliveries of a signal that arrived during an import."""

_IMPORTLIB = "<frozen importlib._bootstrap"


def _importing(frame) -> bool:
    """A module is being imported in the main thread at ``frame`` (an importlib frame below)."""
    while frame is not None:
        if frame.f_code.co_filename.startswith(_IMPORTLIB):
            return True
        frame = frame.f_back
    return False


def signal_name(signum: int) -> str:
    """"SIGINT", "SIGTERM"."""
    return signal.Signals(signum).name


class Interrupted(CosimError):
    """A run was stopped by a signal before its first step."""

    def __init__(self, signum: int):
        self.signum = signum
        super().__init__(f"interrupted by {signal.Signals(signum).name}")

    @property
    def exit_code(self) -> int:
        return 128 + self.signum


class Interrupts:
    """Signal handler for SIGINT and SIGTERM (see the module doc)."""

    def __init__(self):
        self.signum: int | None = None
        self._deferred = False
        self._awaiting = False      # a signal that came during an import is still to be raised
        self._redelivery = False    # the next call of the handler is its redelivery

    def _handle(self, signum, frame):
        redelivery, self._redelivery = self._redelivery, False
        if redelivery and not self._awaiting:
            return      # seen meanwhile (a deferred block took it): never raised twice
        self.signum = signum
        if self._deferred:
            self._awaiting = False
            return
        if _importing(frame):       # not now: again once the import is done (module doc)
            self._awaiting = True
            timer = threading.Timer(RETRY_S, self._redeliver, (signum,))
            timer.daemon = True
            timer.start()
            return
        self._awaiting = False
        raise Interrupted(signum)

    def _redeliver(self, signum):
        if self._awaiting and signal.getsignal(signum) == self._handle:   # (still installed)
            self._redelivery = True
            _thread.interrupt_main(signum)

    def pending(self) -> str | None:
        """The name of the signal received, if any ("SIGINT", "SIGTERM")."""
        return None if self.signum is None else signal.Signals(self.signum).name

    @property
    def exit_code(self) -> int:
        return 128 + (self.signum or signal.SIGINT)

    @contextlib.contextmanager
    def installed(self):
        old = {s: signal.signal(s, self._handle) for s in SIGNALS}
        try:
            yield self
        finally:
            for s, h in old.items():
                signal.signal(s, h)

    @contextlib.contextmanager
    def deferred(self, *, raise_pending: bool = True):
        """Within this block a signal is only noted (the run loop looks between chunks; the
        results of a stopped run are written in such a block too). ``raise_pending``: a signal
        received before the block raises at its start."""
        self._deferred = True
        self._awaiting = False      # a signal noted so far is this block's to see
        try:
            if raise_pending and self.signum is not None:   # arrived just before: stop now
                raise Interrupted(self.signum)
            yield self
        finally:
            self._deferred = False
