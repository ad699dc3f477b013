"""skyreach.analysis: H1 of filtered noise against freqz and coherence against theory, settling, final
value and windowed rms against their definitions and analytic cases, the tone fit against least
squares and its noise, the axis convention, and the argument errors."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from scipy import signal

from skyreach import analysis

RNG = np.random.default_rng(20240607)


# --------------------------------------------------------------------------- transfer function
def test_h1_of_filtered_noise_recovers_freqz() -> None:
    # White noise through a 4th-order Butterworth low-pass at 50 Hz (fs 1 kHz), no output noise. Two
    # effects separate H1 from freqz, both from the impulse response h (group delay up to ~13 samples)
    # reaching across segment edges:
    # - a bias: for white x, E[conj(X) Y] / E[|X|^2] is exactly the response of h[d] r(d), with r the
    #   Hann window's normalised autocorrelation (r(d) = sum_n w_n w_n+d / sum_n w_n^2);
    # - a random error: the edges decorrelate x and y a little, and H1 scatters with relative standard
    #   error sqrt((1 - C) / (C n_d)) per bin (Bendat & Piersol), n_d = S / 1.056 independent averages
    #   for 50%-overlapped Hann segments.
    # So the error, scaled by its standard error, must have an rms near 1 (a wrong scale, sign,
    # conjugation or segment count gives tens to thousands).
    fs, nperseg = 1000.0, 1024
    b, a = signal.butter(4, 50.0, fs=fs)
    x = np.random.default_rng(1).standard_normal(400000)
    y = signal.lfilter(b, a, x)
    est = analysis.transfer_function(x, y, fs, nperseg=nperseg)
    assert est.segments == (x.size - nperseg // 2) // (nperseg // 2)
    _, h_true = signal.freqz(b, a, worN=est.frequencies, fs=fs)
    w = signal.get_window("hann", nperseg)
    r = np.correlate(w, w, "full")[nperseg - 1 :] / np.sum(w * w)
    h = signal.lfilter(b, a, np.eye(1, nperseg)[0])  # impulse response, nperseg samples
    _, h_expected = signal.freqz(h * r, [1.0], worN=est.frequencies, fs=fs)
    keep = np.abs(h_true) >= 0.1  # passband and transition band
    c = est.coherence[keep]
    standard_error = np.sqrt((1.0 - c) / (c * est.segments / 1.056))
    z = np.abs(est.response[keep] - h_expected[keep]) / np.abs(h_expected[keep]) / standard_error
    rms_z = float(np.sqrt(np.mean(z**2)))
    print(f"H1 vs freqz ({keep.sum()} bins, {est.segments} segments): rms of err / standard error {rms_z:.2f}")
    assert 0.7 < rms_z < 1.4


def test_coherence_of_noisy_output_matches_theory() -> None:
    # y = B x + n with unit white x and white n: coherence |B|^2 / (|B|^2 + s^2), and the mean absolute
    # deviation of the estimate about it is sqrt(2/pi) sqrt(2 g) (1 - g) / sqrt(n_d) (Bendat & Piersol;
    # 50%-overlapped Hann segments: n_d = S / 1.056). Averaged over ~500 bins, within 15%.
    fs, n, nperseg, s = 1000.0, 500000, 1000, 0.5
    b = np.array([0.4, 0.3, 0.2])
    rng = np.random.default_rng(2)
    x = rng.standard_normal(n)
    y = signal.lfilter(b, [1.0], x) + s * rng.standard_normal(n)
    est = analysis.transfer_function(x, y, fs, nperseg=nperseg)
    _, h = signal.freqz(b, [1.0], worN=est.frequencies, fs=fs)
    g = np.abs(h) ** 2 / (np.abs(h) ** 2 + s**2)
    inner = slice(1, -1)
    n_d = est.segments / 1.056
    predicted = np.mean(np.sqrt(2 / np.pi) * np.sqrt(2 * g[inner]) * (1 - g[inner]) / math.sqrt(n_d))
    measured = np.mean(np.abs(est.coherence[inner] - g[inner]))
    assert abs(measured / predicted - 1.0) < 0.15
    # H1 is unbiased by the output noise: the response is B's within its standard error.
    err = np.abs(est.response[inner] - h[inner]) / np.abs(h[inner])
    standard_error = np.sqrt((1.0 - est.coherence[inner]) / (est.coherence[inner] * n_d))
    assert 0.7 < float(np.sqrt(np.mean((err / standard_error) ** 2))) < 1.4


def test_transfer_function_axes_and_broadcasting() -> None:
    # One input, two outputs: samples along axis 0 of (N, 2), or along the last axis of (2, N).
    fs, n = 500.0, 20000
    x = RNG.standard_normal(n)
    y = np.column_stack([signal.lfilter([0.5, 0.2], [1.0, -0.4], x), 3.0 * x + 0.1 * RNG.standard_normal(n)])
    along0 = analysis.transfer_function(x, y, fs, nperseg=500, axis=0)
    last = analysis.transfer_function(x, y.T, fs, nperseg=500)
    assert along0.response.shape == (251, 2) and last.response.shape == (2, 251)
    assert along0.input_psd.shape == last.input_psd.shape == (251,)
    np.testing.assert_allclose(along0.response, last.response.T, rtol=1e-12)
    np.testing.assert_allclose(along0.coherence, last.coherence.T, rtol=1e-12)
    one = analysis.transfer_function(x, y[:, 1], fs, nperseg=500)
    np.testing.assert_allclose(last.response[1], one.response, rtol=1e-12)
    # A gain is a gain at every bin, with coherence 1 (the DC bin is removed by the detrend).
    gain = analysis.transfer_function(x, -2.0 * x, fs, nperseg=500)
    np.testing.assert_allclose(gain.response[1:], -2.0, rtol=1e-12)
    np.testing.assert_allclose(gain.coherence[1:], 1.0, rtol=1e-12)
    # band() keeps the frequency axis where it is.
    b0, b1 = along0.band(10.0, 20.0), last.band(10.0, 20.0)
    np.testing.assert_array_equal(b0.frequencies, np.arange(10.0, 21.0))
    assert b0.response.shape == (11, 2) and b1.response.shape == (2, 11) and b1.cross_psd.shape == (2, 11)
    np.testing.assert_array_equal(b0.response, along0.response[10:21])
    np.testing.assert_array_equal(b1.input_psd, last.input_psd[10:21])


def test_frequency_band() -> None:
    f = np.arange(0.0, 50.5, 0.5)
    sl = analysis.frequency_band(f, 8.0, 12.0)
    np.testing.assert_array_equal(f[sl], np.arange(8.0, 12.5, 0.5))
    np.testing.assert_array_equal(f[analysis.frequency_band(f, 7.9, 8.1)], [8.0])
    with pytest.raises(ValueError, match=r"^f_lo: no frequency bin lies in \[8.1, 8.2\] Hz \(bins every 0.5 Hz"):
        analysis.frequency_band(f, 8.1, 8.2)
    with pytest.raises(ValueError, match=r"^f_hi: .*inverted"):
        analysis.frequency_band(f, 12.0, 8.0)
    with pytest.raises(ValueError, match=r"^f_lo: .*finite ends"):
        analysis.frequency_band(f, math.nan, 8.0)
    with pytest.raises(ValueError, match=r"^frequencies: .*ascending"):
        analysis.frequency_band(f[::-1], 8.0, 12.0)


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (
            lambda x: analysis.transfer_function(x, x, 100.0, nperseg=2000),
            r"^nperseg: 2000 samples per segment but the record has only 1000",
        ),
        (
            lambda x: analysis.transfer_function(x[:100], x[:100], 100.0),
            r"^nperseg: 256 samples per segment but the record has only 100",
        ),
        (lambda x: analysis.transfer_function(x, x, 100.0, nperseg=1), r"^nperseg: a segment needs at least 2"),
        (lambda x: analysis.transfer_function(x, x, 100.0, nperseg=100.0), r"^nperseg: expected a whole number"),
        (
            lambda x: analysis.transfer_function(x, x, 100.0, nperseg=100, noverlap=100),
            r"^noverlap: the overlap must be in \[0, nperseg\)",
        ),
        (lambda x: analysis.transfer_function(x, x, 100.0, nperseg=100, nfft=50), r"^nfft: the DFT length must be"),
        (lambda x: analysis.transfer_function(x, x, -1.0), r"^fs: the sample rate must be"),
        (lambda x: analysis.transfer_function(x, x, 100.0, detrend="mean"), r"^detrend: must be 'constant'"),
        (lambda x: analysis.transfer_function(x, x[:-1], 100.0), r"^y: has 999 samples along axis -1 but x has 1000"),
        (
            lambda x: analysis.transfer_function(np.ones((2, 1000)), np.ones((3, 1000)), 100.0),
            r"^x: its channels \(2,\) do not broadcast with y's \(3,\)",
        ),
        (lambda x: analysis.transfer_function(x, x, 100.0, axis=1), r"^axis: 1 is out of range for x"),
        (lambda x: analysis.transfer_function(x, [], 100.0), r"^y: the record is empty"),
        (lambda x: analysis.transfer_function(x, "abc", 100.0), r"^y: expected an array of numbers"),
    ],
)
def test_spectral_errors_name_the_argument(call: Callable[[np.ndarray], Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call(RNG.standard_normal(1000))


def test_non_finite_sample_is_named() -> None:
    x = RNG.standard_normal((2, 1000))
    x[1, 123] = np.nan
    with pytest.raises(ValueError, match=r"^y: sample 123 of channel \(1,\) is nan"):
        analysis.transfer_function(x[0], x, 100.0)
    with pytest.raises(ValueError, match=r"^x: sample 123 is inf"):
        analysis.windowed_rms(np.where(np.arange(1000) == 123, np.inf, 0.0), 100.0, 1.0)


# --------------------------------------------------------------------------- settling
def test_first_order_step_response_settles_in_ln50_time_constants() -> None:
    # y = 1 - exp(-(t - te)/tau) after a step at te: inside 2% of its final value 1 from
    # t - te = tau ln 50 on, quantised up to the next sample.
    fs, te, tau = 1000.0, 0.5, 0.0737
    t = np.arange(3000) / fs
    y = np.where(t < te, 0.0, 1.0 - np.exp(-(t - te) / tau))
    s = analysis.settling_time(y, fs, te, reference=1.0, rtol=0.02)
    assert s.settled is True and s.reference == 1.0 and s.band == pytest.approx(0.02)
    assert s.time == pytest.approx(math.ceil(tau * math.log(50.0) * fs) / fs, abs=1e-12)
    assert abs(s.time - tau * math.log(50.0)) < 1.0 / fs
    assert s.settled_at == pytest.approx(te + s.time, abs=1e-12)
    assert s.peak_deviation == 1.0  # the sample at te
    # The same band given as atol, and the final value (mean of the last 1 s, e^-33 from 1) as reference.
    assert analysis.settling_time(y, fs, te, reference=1.0, atol=0.02).time == s.time
    assert analysis.settling_time(y, fs, te, final_window=1.0, rtol=0.02).time == s.time
    # A record that ends before then has not settled.
    late = analysis.settling_time(y[: int((te + 0.9 * tau * math.log(50.0)) * fs)], fs, te, reference=1.0, rtol=0.02)
    assert late.settled is False and math.isnan(late.time) and math.isnan(late.settled_at)


def test_settling_time_against_its_definition_and_axes() -> None:
    fs, te = 500.0, 1.0
    t = np.arange(3000) / fs
    y = np.where(t < te, 0.0, 2.0 + 0.8 * np.exp(-(t - te) / 0.25) * np.cos(9.0 * t))
    s = analysis.settling_time(y, fs, te, reference=2.0, atol=0.02)
    outside = np.nonzero((np.abs(y - 2.0) > 0.02) & (t >= te))[0]
    assert s.settled and s.settled_at == pytest.approx(t[outside[-1] + 1], abs=1e-12)
    assert s.peak_deviation == pytest.approx(np.max(np.abs(y[t >= te] - 2.0)), abs=1e-15)
    # One result per channel, samples along axis 0 of (N, 2) or along the last axis of (2, N).
    both = np.column_stack([y, -y])
    along0 = analysis.settling_time(both, fs, te, final_window=1.0, rtol=0.01, axis=0)
    last = analysis.settling_time(both.T, fs, te, final_window=1.0, rtol=0.01)
    for name in ("reference", "band", "settled", "settled_at", "time", "peak_deviation"):
        np.testing.assert_array_equal(getattr(along0, name), getattr(last, name), err_msg=name)
    assert along0.reference.shape == (2,)
    np.testing.assert_allclose(along0.reference, [np.mean(y[-500:]), -np.mean(y[-500:])], rtol=1e-15)
    np.testing.assert_allclose(along0.band, 0.01 * np.abs(along0.reference), rtol=1e-15)
    per = analysis.settling_time(both, fs, te, reference=[2.0, -2.0], atol=0.02, axis=0)
    np.testing.assert_array_equal(per.time, [s.time, s.time])
    assert analysis.final_value(y, fs, 1.0) == pytest.approx(np.mean(y[-500:]), rel=1e-15)
    np.testing.assert_allclose(analysis.final_value(both.T, fs, 0.2), np.mean(both[-100:], axis=0), rtol=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({}, r"^reference: give reference="),
        ({"reference": 2.0, "final_window": 1.0}, r"^final_window: give either"),
        (
            {"event_time": 7.0, "reference": 2.0, "atol": 0.1},
            r"^event_time: the event time must lie inside the record \[0, 6\) s",
        ),
        ({"reference": 2.0}, r"^atol: the band atol \+ rtol \|reference\| is 0"),
        ({"reference": 2.0, "rtol": -0.1}, r"^rtol: must be a finite number >= 0"),
        ({"reference": [1.0, 2.0], "atol": 0.1}, r"^reference: expected a number or one per channel"),
        ({"final_window": 7.0, "atol": 0.1}, r"^final_window: the window \[-1, 6\) s is outside the record"),
        ({"final_window": 0.0, "atol": 0.1}, r"^final_window: must be a finite number > 0 s"),
    ],
)
def test_settling_errors_name_the_argument(kwargs: dict[str, Any], match: str) -> None:
    y = np.ones(3000)
    event = kwargs.pop("event_time", 1.0)
    with pytest.raises(ValueError, match=match):
        analysis.settling_time(y, 500.0, event, **kwargs)


# --------------------------------------------------------------------------- windowed rms
def test_windowed_rms_against_its_definition_and_axes() -> None:
    fs = 1000.0
    t = np.arange(10000) / fs
    v_target = np.sin(2 * np.pi * 3.0 * t)
    v = v_target + np.where(t < 4.0, 0.5, 0.02) * RNG.standard_normal(t.size)
    w = analysis.windowed_rms(v, fs, 0.5, reference=v_target)
    assert w.rms.shape == (20,)
    np.testing.assert_allclose(w.rms, np.sqrt(np.mean((v - v_target).reshape(20, 500) ** 2, axis=1)), rtol=1e-13)
    np.testing.assert_allclose(w.t_first, np.arange(20) * 0.5, atol=1e-12)
    np.testing.assert_allclose(w.t_last, w.t_first + 0.5, atol=1e-12)
    # Overlapping windows [2 + 0.25 i, 3 + 0.25 i) of both layouts; the windows replace the time axis.
    both = np.column_stack([v, 2.0 * v])
    w0 = analysis.windowed_rms(both, fs, 1.0, start=2.0, step=0.25, count=3, axis=0)
    w1 = analysis.windowed_rms(both.T, fs, 1.0, start=2.0, step=0.25, count=3)
    assert w0.rms.shape == (3, 2) and w1.rms.shape == (2, 3)
    np.testing.assert_array_equal(w0.rms, w1.rms.T)
    np.testing.assert_allclose(w0.t_first, [2.0, 2.25, 2.5])
    np.testing.assert_allclose(w0.rms[1], np.sqrt(np.mean(both[2250:3250] ** 2, axis=0)), rtol=1e-13)
    # A sine's rms over whole periods is its amplitude / sqrt(2).
    assert analysis.windowed_rms(v_target, fs, 1.0, count=1).rms[0] == pytest.approx(1 / math.sqrt(2), rel=1e-12)


def test_rms_settling() -> None:
    fs = 1000.0
    t = np.arange(10000) / fs
    v_target = np.sin(2 * np.pi * 3.0 * t)
    v = v_target + np.where(t < 4.0, 0.5, 0.02) * RNG.standard_normal(t.size)
    # The error rms falls from ~0.5 to ~0.02 at t = 4 s: with 0.5-s windows every 0.1 s from 1 s the
    # first window that stays below 0.1 starts at 4.0 s and ends at 4.5 s.
    r = analysis.rms_settling_time(v, fs, 1.0, 0.5, 0.1, reference=v_target, step=0.1)
    assert r.settled is True and r.settled_at == pytest.approx(4.5, abs=1e-9) and r.time == pytest.approx(3.5, abs=1e-9)
    assert r.final_rms == pytest.approx(0.02, rel=0.2)
    # Per channel: the second channel never falls below its level, the first is below from the start.
    both = np.vstack([0.01 * (v - v_target), 10.0 * (v - v_target)])
    rr = analysis.rms_settling_time(both, fs, 1.0, 0.5, [0.1, 0.1], step=0.1)
    np.testing.assert_array_equal(rr.settled, [True, False])
    assert rr.settled_at[0] == pytest.approx(1.5, abs=1e-9) and math.isnan(rr.time[1])


@pytest.mark.parametrize(
    ("call", "match"),
    [
        (lambda v: analysis.rms_settling_time(v, 1000.0, 1.0, 0.5, -1.0), r"^level: must be a finite number > 0"),
        (lambda v: analysis.windowed_rms(v, 1000.0, 0.5, reference=v[:-1]), r"^reference: must have the shape of x"),
        (lambda v: analysis.windowed_rms(v, 1000.0, 0.5, count=0), r"^count: must be >= 1"),
        (lambda v: analysis.windowed_rms(v, 1000.0, 0.5, count=30), r"^count: the window \[14.5, 15\) s is outside"),
        (lambda v: analysis.windowed_rms(v, 1000.0, 20.0), r"^window: a 20 s window from 0 s does not fit"),
        (lambda v: analysis.windowed_rms(v, 1000.0, 0.5, step=1e-5), r"^step: a step of 1e-05 s at 1000 Hz is below"),
        (lambda v: analysis.windowed_rms(v, 1000.0, 0.5, start=11.0), r"^start: the event time must lie inside"),
        (lambda v: analysis.windowed_rms(v, 1000.0, -0.5), r"^window: must be a finite number > 0 s"),
    ],
)
def test_rms_errors_name_the_argument(call: Callable[[np.ndarray], Any], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        call(RNG.standard_normal(10000))


# --------------------------------------------------------------------------- tones
def test_tone_amplitude_of_a_noisy_sine() -> None:
    # A 0.7 amplitude 10 Hz tone in white noise of standard deviation 0.2 over a window that is not a
    # whole number of periods: the least-squares amplitude has a standard error 0.2 sqrt(2 / n).
    fs, n_window = 10000.0, 18500
    t = np.arange(40000) / fs
    x = 0.7 * np.cos(2 * np.pi * 10.0 * t + 0.3) + 0.2 * RNG.standard_normal(t.size) + 0.05
    amplitude = analysis.tone_amplitude(x, fs, 10.0, 1.25, 3.1)
    assert abs(amplitude - 0.7) < 4.0 * 0.2 * math.sqrt(2.0 / n_window)
    # The fit is the least-squares one, phase referred to t = 0.
    rows = (t >= 1.25) & (t < 3.1)
    assert np.count_nonzero(rows) == n_window
    A = np.column_stack([np.cos(2 * np.pi * 10.0 * t[rows]), np.sin(2 * np.pi * 10.0 * t[rows])])
    (a, b), *_ = np.linalg.lstsq(A, x[rows], rcond=None)
    X = analysis.phasor(x, fs, 10.0, 1.25, 3.1)
    assert isinstance(X, complex) and X == pytest.approx(complex(a, -b), rel=1e-10)
    assert abs(np.angle(X) - 0.3) < 0.02
    assert amplitude == pytest.approx(abs(X), rel=1e-14)
    # Per channel, both layouts.
    both = np.column_stack([x, 3.0 * x])
    np.testing.assert_allclose(
        analysis.tone_amplitude(both, fs, 10.0, 1.25, 3.1, axis=0), [amplitude, 3 * amplitude], rtol=1e-12
    )
    np.testing.assert_allclose(analysis.phasor(both.T, fs, 10.0, 1.25, 3.1), [X, 3 * X], rtol=1e-12)


@pytest.mark.parametrize(
    ("args", "match"),
    [
        ((10.0, 1.0, 5.0), r"^t_last: the window \[1, 5\) s is outside the record \[0, 4\) s"),
        ((10.0, 1.0, 1.0002), r"^t_last: the window \[1, 1.0002\) s holds 2 samples at 10000 Hz; it needs at least 3"),
        ((5000.0, 1.0, 2.0), r"^f_hz: must lie strictly between 0 and the Nyquist frequency 5000 Hz"),
        ((0.0, 1.0, 2.0), r"^f_hz: must lie strictly between 0"),
    ],
)
def test_tone_errors_name_the_argument(args: tuple[float, float, float], match: str) -> None:
    with pytest.raises(ValueError, match=match):
        analysis.tone_amplitude(np.ones(40000), 10000.0, *args)
