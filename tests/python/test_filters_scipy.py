"""Discrete filters of the core verified against scipy.signal (as iir1 verifies its filters).

Each section the loop uses is compared with its continuous design (scipy.signal.freqs) in magnitude
over 0.1-100 Hz, with scipy's own bilinear discretisation in the time domain, and by pole placement.
"""

import numpy as np
import pytest
from scipy import signal

from skyreach import _core

FS = 10_000.0
TWO_PI = 2.0 * np.pi


def sections():
    """(name, design, continuous numerator, continuous denominator) of every filter in the loop."""
    w1, w2, z = TWO_PI * 5.0, TWO_PI * 0.5, 0.7
    ws = TWO_PI * 1.2
    tau = 1.0 / (TWO_PI * 1500.0)
    cbar = 2 * 0.7 * ws
    waa = TWO_PI * 3000.0
    return [
        (
            "geophone correction 5 Hz -> 0.5 Hz",
            _core.design.geophone_correction(w1, z, w2, z),
            [1.0, 2 * z * w1, w1**2],
            [1.0, 2 * z * w2, w2**2],
            FS,
        ),
        ("geophone, eq. (15)", _core.design.geophone(w1, z), [1.0, 0.0, 0.0], [1.0, 2 * z * w1, w1**2], FS),
        ("skyhook target 1.2 Hz", _core.design.lowpass2(ws, 0.7), [ws**2], [1.0, 2 * 0.7 * ws, ws**2], FS),
        ("relative velocity s/(1 + tau s)", _core.design.derivative(tau), [1.0, 0.0], [tau, 1.0], FS),
        ("manifold pole K/(s + C)", _core.design.lowpass1(cbar), [cbar], [1.0, cbar], FS),
        # The 3 kHz anti-aliasing filter is above fs/4 at 10 kHz: it is designed at the simulator's
        # 100 kHz integration rate.
        (
            "anti-aliasing 3 kHz at 100 kHz",
            _core.design.lowpass2(waa, 0.7071),
            [waa**2],
            [1.0, 2 * 0.7071 * waa, waa**2],
            10 * FS,
        ),
    ]


@pytest.mark.parametrize("name,design,num,den,fs", sections(), ids=[s[0] for s in sections()])
def test_magnitude_matches_continuous_design(name, design, num, den, fs):
    f = np.logspace(-1, 2, 400)
    _, h_cont = signal.freqs(num, den, worN=TWO_PI * f)
    filt = _core.Filter(design, fs)
    h_disc = filt.frequency_response(f)
    rel = np.abs(np.abs(h_disc) - np.abs(h_cont)) / np.abs(h_cont)
    assert rel.max() < 1e-3, f"{name}: worst magnitude error {rel.max():.2e} at {f[rel.argmax()]:.3g} Hz"
    # The design object's own continuous response is scipy's too.
    np.testing.assert_allclose(design.response(f), h_cont, rtol=1e-12)


@pytest.mark.parametrize("name,design,num,den,fs", sections(), ids=[s[0] for s in sections()])
def test_time_domain_equals_scipy_bilinear(name, design, num, den, fs):
    """The delta-form realisation is the Tustin transform: same output as scipy's bilinear + lfilter."""
    bz, az = signal.bilinear(num, den, fs=fs)
    rng = np.random.default_rng(5)
    u = rng.standard_normal(20_000)
    y_ref = signal.lfilter(bz, az, u)
    y = _core.Filter(design, fs).filter(u)
    scale = np.max(np.abs(y_ref))
    assert np.max(np.abs(y - y_ref)) < 1e-9 * scale, name


@pytest.mark.parametrize("f_hz,zeta", [(0.5, 0.7), (1.2, 0.7), (5.0, 0.7)])
def test_slow_poles_placed_to_1e_6(f_hz, zeta):
    w = TWO_PI * f_hz
    filt = _core.Filter(_core.design.lowpass2(w, zeta), FS)
    expected = np.roots([1.0, 2 * zeta * w, w * w])
    got = np.array(filt.equivalent_poles())
    for p in got:
        err = np.min(np.abs(expected - p)) / abs(p)
        assert err < 1e-6, f"pole {p} off by {err:.2e} relative"


def test_float_realisation_keeps_the_slow_pole():
    """The notes' float pitfall: a direct-form float biquad moves a 0.5 Hz pole by ~22%.

    scipy's bilinear coefficients rounded to float32 show it; the core's float section does not.
    """
    w, zeta = TWO_PI * 0.5, 0.7
    expected = np.roots([1.0, 2 * zeta * w, w * w])[0]
    _, az = signal.bilinear([w * w], [1.0, 2 * zeta * w, w * w], fs=FS)
    z32 = np.roots(az.astype(np.float32).astype(np.float64))
    s32 = np.log(z32.astype(complex)) * FS
    direct_form_err = np.min(np.abs(s32 - expected)) / abs(expected)
    ours = np.array(_core.FilterF32(_core.design.lowpass2(w, zeta), FS).equivalent_poles())
    ours_err = np.min(np.abs(ours - expected)) / abs(expected)
    assert direct_form_err > 0.05  # the pitfall is real at this rate
    assert ours_err < 1e-5, f"float delta-form pole error {ours_err:.2e}"
    # And its DC gain: a unit step settles at 1 in float.
    y = _core.FilterF32(_core.design.lowpass2(w, zeta), FS).filter(np.ones(200_000))
    assert abs(y[-1] - 1.0) < 1e-4


def test_sample_rate_too_low_is_refused():
    with pytest.raises(ValueError, match=r"design: corner at 3000 Hz is above fs/4"):
        _core.Filter(_core.design.lowpass2(TWO_PI * 3000.0, 0.7071), FS)
