"""Frequency identification on synthetic signals whose frequencies are known."""
import numpy as np
import pytest

from linearize.identify import find_peaks, match_peaks, short_time_peaks, spectrum

DT, T = 0.005, 20.0
t = np.arange(0.0, T, DT)
BIN = 2 * np.pi / T


def tones(f, A, ph, zeta=None, noise=0.0, rng=None):
    env = 1.0 if zeta is None else np.exp(-np.outer(t, zeta * f))
    x = (A * env * np.sin(np.outer(t, f) + ph)).sum(axis=1)
    if noise:
        x = x + noise * rng.standard_normal(t.size)
    return x


def test_single_tone_far_below_bin_width():
    x = tones(np.array([37.123456]), np.array([1.0]), np.array([0.3]))
    (p,) = find_peaks(t, x)
    assert abs(p.frequency - 37.123456) < 1e-6 * BIN
    assert abs(p.amplitude - 1.0) < 1e-6
    assert abs(p.frequency - 37.123456) <= p.uncertainty


def test_stated_error_bound_holds_on_random_multitone_signals():
    """5 tones, amplitudes spanning 1e-3..1, separations >= 2.5 bins, light damping, noise."""
    rng = np.random.default_rng(7)
    ratios, errs, trials = [], [], 0
    while trials < 40:
        f = np.sort(rng.uniform(5, 300, 5))
        if np.min(np.diff(f)) < 2.5 * BIN:
            continue
        trials += 1
        A = 10 ** rng.uniform(-3, 0, 5)
        x = tones(f, A, rng.uniform(0, 2 * np.pi, 5), zeta=10 ** rng.uniform(-6, -4, 5),
                  noise=1e-5, rng=rng)
        pk = find_peaks(t, x, max_peaks=10)
        assert len(pk) == 5, (f, [p.frequency for p in pk])
        pf = np.array([p.frequency for p in pk])
        un = np.array([p.uncertainty for p in pk])
        err = np.abs(pf - f)
        ratios.append(np.max(err / un))
        errs.extend(err / BIN)
    assert max(ratios) <= 1.0          # the stated bound holds in every trial
    assert np.median(errs) < 1e-3      # and the typical error is far below the bin width


def test_noise_limited_estimate_within_bound():
    rng = np.random.default_rng(3)
    ok = 0
    for _ in range(30):
        f0 = rng.uniform(20, 200)
        x = tones(np.array([f0]), np.array([1.0]), np.array([rng.uniform(0, 6)]), noise=0.3, rng=rng)
        (p,) = find_peaks(t, x, max_peaks=1)
        ok += abs(p.frequency - f0) <= p.uncertainty
    assert ok >= 28  # a 3-sigma bound: at most a rare miss


def test_close_pair_resolved_and_weak_mode_beside_strong_one():
    f = np.array([100.0, 100.0 + 2.6 * BIN, 140.0])
    x = tones(f, np.array([1.0, 0.3, 1e-3]), np.array([0.1, 1.0, 2.0]))
    pk = find_peaks(t, x)
    assert len(pk) == 3
    for p, f0 in zip(pk, f):
        assert abs(p.frequency - f0) <= p.uncertainty < 0.5 * BIN


def test_multichannel_uses_the_strongest_channel():
    a = tones(np.array([30.0, 70.0]), np.array([1.0, 1e-6]), np.array([0.0, 0.0]))
    b = tones(np.array([30.0, 70.0]), np.array([1e-6, 1.0]), np.array([0.0, 0.0]))
    pk = find_peaks(t, np.column_stack([a, b]))
    assert [p.channel for p in pk] == [0, 1]
    assert all(abs(p.frequency - f) < 1e-4 * BIN for p, f in zip(pk, (30.0, 70.0)))


def test_match_rule_one_to_one_nearest_in_log_ratio():
    x = tones(np.array([10.0, 15.0, 40.0]), np.ones(3), np.zeros(3))
    m = match_peaks(find_peaks(t, x), [10.01, 15.2, 41.0, 60.0], rtol=0.03)
    assert m.peak[3] is None and np.isnan(m.relative_error[3])
    np.testing.assert_allclose(m.relative_error[:3], [10 / 10.01 - 1, 15 / 15.2 - 1, 40 / 41 - 1], atol=1e-6)
    m2 = match_peaks(find_peaks(t, x), [40.5], rtol=0.05)
    assert m2.peak[0].frequency == pytest.approx(40.0, abs=1e-6) and len(m2.unmatched_peaks) == 2


def test_spectrum_amplitude_and_short_time_peaks():
    x = np.where(t < 10, np.sin(20.0 * t), 0.5 * np.sin(30.0 * t))
    s = spectrum(t, x)
    assert s.bin_width == pytest.approx(BIN)
    st = short_time_peaks(t, x, window_length=5.0, hop=5.0)
    assert len(st.peaks) == 4 and st.t_mid[0] == pytest.approx(2.5)
    assert st.peaks[0][0].frequency == pytest.approx(20.0, abs=1e-5)
    assert st.peaks[3][0].frequency == pytest.approx(30.0, abs=1e-5)
    assert st.peaks[3][0].amplitude == pytest.approx(0.5, rel=1e-4)


@pytest.mark.parametrize("call,match", [
    (lambda: find_peaks(t[:10], np.zeros(10)), "t must"),
    (lambda: find_peaks(t, np.zeros(5)), "signals"),
    (lambda: find_peaks(t, np.full(t.size, np.nan)), "finite"),
    (lambda: find_peaks(np.r_[t[:100], t[101:]], np.zeros(t.size - 1)), "uniformly"),
    (lambda: find_peaks(t, np.sin(t), max_peaks=0), "max_peaks"),
    (lambda: spectrum(t, np.sin(t), window="boxcar"), "window"),
    (lambda: short_time_peaks(t, np.sin(t), window_length=100.0), "window_length"),
])
def test_bad_input(call, match):
    with pytest.raises(ValueError, match=match):
        call()
