"""A signal that lands while a module is imported waits for the import to finish.

An exception raised in the middle of an import leaves a half-initialised module behind (numpy
then refuses to load again, yaml has no ``error``): seen as a traceback instead of the
summary when SIGTERM reached `cosim run` while numba was imported. :class:`Interrupts` notes
such a signal and raises it just after the import."""

import importlib
import signal
import sys
import time

import pytest

from cosim.app.interrupts import Interrupted, Interrupts

MODULE = '''
import os, signal, time
os.kill(os.getpid(), signal.{sig})
t0 = time.monotonic()
while time.monotonic() - t0 < 0.2:      # the rest of the import: the signal is pending
    pass
DONE = True
'''


@pytest.mark.parametrize("sig", ["SIGINT", "SIGTERM"])
def test_a_signal_during_an_import_is_raised_after_it(tmp_path, monkeypatch, sig):
    name = f"cosim_test_slow_import_{sig.lower()}"
    (tmp_path / f"{name}.py").write_text(MODULE.format(sig=sig))
    monkeypatch.syspath_prepend(str(tmp_path))
    interrupts = Interrupts()
    t0 = time.monotonic()
    with interrupts.installed():
        with pytest.raises(Interrupted) as err:
            importlib.import_module(name)
            while time.monotonic() - t0 < 5.0:     # raised at the next delivery, ~20 ms later
                pass
    assert err.value.signum == getattr(signal, sig)
    assert time.monotonic() - t0 < 2.0
    assert sys.modules[name].DONE                  # the module was imported whole
    del sys.modules[name]


def test_a_signal_outside_an_import_raises_at_once():
    interrupts = Interrupts()
    with interrupts.installed():
        with pytest.raises(Interrupted):
            signal.raise_signal(signal.SIGTERM)
            time.sleep(5.0)
    assert interrupts.pending() == "SIGTERM"


def test_a_signal_in_a_deferred_block_is_only_noted():
    interrupts = Interrupts()
    with interrupts.installed():
        with interrupts.deferred():
            signal.raise_signal(signal.SIGINT)
            time.sleep(0.1)
        assert interrupts.pending() == "SIGINT"
        with pytest.raises(Interrupted):
            with interrupts.deferred():      # a pending signal raises at the block's start
                pass


def test_a_signal_from_an_import_seen_by_a_deferred_block_is_not_raised_again(tmp_path,
                                                                               monkeypatch):
    """The signal landed in an import; the code then entered a deferred block, which saw it
    (and raised it there): the redelivery must not raise it a second time, e.g. while the
    interrupted run writes its summary."""
    name = "cosim_test_quick_import_seen"
    (tmp_path / f"{name}.py").write_text("import os, signal\nos.kill(os.getpid(), signal.SIGINT)\n"
                                         "DONE = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    interrupts = Interrupts()
    with interrupts.installed():
        importlib.import_module(name)       # the signal arrives; the import ends at once
        assert interrupts.pending() == "SIGINT"
        with pytest.raises(Interrupted):
            with interrupts.deferred():     # (raises the pending signal at its start)
                pass
        t0 = time.monotonic()
        while time.monotonic() - t0 < 0.3:  # well past the redelivery: nothing is raised
            pass
    assert interrupts.pending() == "SIGINT"
    del sys.modules[name]
