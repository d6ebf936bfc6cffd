"""Doppler waveforms: the paper's phases, smoothing, VTI scaling; transit time of a shift."""
import numpy as np
import pytest

from cosim.clinical.estimator import foot_time, transit_time
from cosim.clinical.waveforms import doppler_waveform, paper_polygon


def test_polygon_has_the_papers_phases():
    T = 0.8
    t = np.array([0.0, 0.1, 0.15, 0.25, 0.42, 0.45, 0.7]) * T
    assert paper_polygon(t, T, 0.7, -0.1) == pytest.approx([0, 0, 0, 0.7, -0.1, 0, 0])


def test_smoothing_keeps_the_integral_and_the_shape():
    T, ps, ed = 0.8, 0.7, -0.1
    raw = doppler_waveform(ps, ed, T, None, smoothing=0.0)
    w = doppler_waveform(ps, ed, T, None)
    exact = T * (0.135 * ps + 0.1 * ed)          # area of the polygon
    assert raw.vti == pytest.approx(exact, rel=2e-3)
    assert w.vti == pytest.approx(exact, rel=2e-3)
    assert abs(w.t[np.argmax(w.u)] - 0.25 * T) < 0.02 * T
    assert 0.85 * ps < w.u.max() < ps and w.u.min() < 0.7 * ed
    assert np.all(np.abs(w.u[w.t < 0.08 * T]) < 1e-3 * ps)
    assert np.max(np.abs(np.diff(w.u, 2))) < 0.2 * np.max(np.abs(np.diff(raw.u, 2)))  # no kinks


def test_vti_scaling_is_exact():
    w = doppler_waveform(0.6, -0.05, 0.9, 0.09)
    assert w.vti == pytest.approx(0.09, rel=1e-9)
    assert w.vti_scale == pytest.approx(0.09 / doppler_waveform(0.6, -0.05, 0.9).vti)
    with pytest.raises(ValueError, match="no forward volume"):
        doppler_waveform(0.1, -0.3, 0.9, 0.05)


@pytest.mark.parametrize("shift", [0.0123, 0.0257, -0.004])
def test_transit_time_of_a_shifted_waveform(shift):
    w = doppler_waveform(0.7, -0.1, 0.8)
    t = np.linspace(0, 0.8, 801)
    u1 = w(t)
    u2 = 0.6 * w(t - shift) + 0.01           # scaled and offset: the foot moves with the shift
    assert transit_time(t, u1, u2) == pytest.approx(shift, abs=2e-4)
    assert foot_time(t, u1) == pytest.approx(0.15 * 0.8, abs=0.02)
