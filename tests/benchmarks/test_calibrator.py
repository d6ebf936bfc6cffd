"""The benchmarks' calibrator kernel (benchmarks/calibrator.py) and the figure lines it scales."""
from __future__ import annotations

import math
import re

import numpy as np
import pytest

from benchmarks.calibrator import REFERENCE_NS, calibrator_ns, initial_state, kinetic_steps
from benchmarks.report import figure


def test_the_kernel_conserves_mass_and_moves_the_bump_at_the_wave_speed():
    A, Q, beta, A0, dx, dt = initial_state(400)
    mass = A.sum()
    a, q = A.copy(), Q.copy()
    steps = 200
    kinetic_steps(a, q, beta, A0, dx, dt, steps)
    assert a.sum() == pytest.approx(mass, rel=1e-13)
    assert np.all(np.isfinite(a)) and np.all(a > 0)
    # the bump splits into two pulses travelling at about c0 = 5 m/s
    c0 = math.sqrt(beta * math.sqrt(A0) / (2 * 1060.0 * A0))
    assert c0 == pytest.approx(5.0, rel=1e-12)
    right = np.argmax(a[len(a) // 2:]) + len(a) // 2
    travelled = (right + 0.5) * dx - 200 * dx
    assert travelled == pytest.approx(c0 * steps * dt, rel=0.1)


def test_a_time_figure_is_printed_with_its_calibrator_and_scaled_value(capsys):
    scaled = figure("some_case", 2.0, "s")
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "some_case: 2.000 s"
    name, value, unit = re.fullmatch(r"(\S+): (\S+) (\S+)", lines[1]).groups()
    assert (name, unit) == ("some_case_calibrator", "ns/cell-step")
    assert lines[2] == f"some_case_scaled: {scaled:.3f} s"
    assert scaled == pytest.approx(2.0 * REFERENCE_NS / float(value), rel=0.01)


def test_a_ratio_is_printed_alone(capsys):
    assert figure("speedup", 1.234, "x", ".2f", scaled=False) is None
    assert capsys.readouterr().out == "speedup: 1.23 x\n"


def test_the_calibrator_is_a_positive_time():
    assert 0.1 < calibrator_ns(cells=200, steps=20, repeats=2) < 1e4
