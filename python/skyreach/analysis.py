"""Offline analysis of recorded or simulated signals, on numpy and scipy.signal, with scipy's conventions.

Time runs along ``axis`` (default ``-1``, the last axis, as in :mod:`scipy.signal`); every other axis
is a channel. The records of :mod:`skyreach.simulation` are ``(N,)`` or ``(N, m)`` with samples along
axis 0: pass ``axis=0``. Sample ``k`` is at ``t = k / fs``, and a window ``[t_first, t_last)`` holds
the samples with ``t_first <= t < t_last`` (the times are rounded to samples with a tolerance of 1e-9
sample, as the simulator's). Results put their own axis (frequency bins, windows) where the time axis
was, as :func:`scipy.signal.welch` does; a per-channel result is a Python scalar for a 1-D record and
an array of the channels' shape otherwise. Bad input raises ``ValueError("<argument>: <what is
wrong>")``.

Spectra: call :func:`scipy.signal.welch`, :func:`scipy.signal.csd` and :func:`scipy.signal.coherence`
directly (their defaults, Hann window, 50 % overlap, ``detrend="constant"``, one-sided density, are
what :func:`transfer_function` uses). This module adds what scipy does not have:

- :func:`transfer_function`: the H1 estimate Pxy / Pxx with its coherence and spectra, and
  :func:`frequency_band` (the bins of a band);
- convergence: :func:`settling_time`, :func:`final_value`, :func:`windowed_rms`,
  :func:`rms_settling_time`;
- tones: :func:`phasor`, :func:`tone_amplitude` (least-squares fit of a known frequency);
- persistent excitation, eq. (14): :func:`excitation_gram` (C++, the regressor of the controller,
  ``Regressor::dense``; samples along axis 0).

>>> import numpy as np
>>> from skyreach import analysis
>>> fs = 1000.0
>>> x = np.sin(2 * np.pi * 10.0 * np.arange(20000) / fs)
>>> round(analysis.tone_amplitude(x, fs, 10.0, 1.0, 2.0), 12)
1.0
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._core import ExcitationGram, excitation_gram

__all__ = [
    "ExcitationGram",
    "RmsSettling",
    "Settling",
    "TransferFunction",
    "WindowedRms",
    "excitation_gram",
    "final_value",
    "frequency_band",
    "phasor",
    "rms_settling_time",
    "settling_time",
    "tone_amplitude",
    "transfer_function",
    "windowed_rms",
]

#: A per-channel value: a Python scalar for a 1-D record, an array of the channels' shape otherwise.
PerChannel = float | NDArray[np.float64]
PerChannelBool = bool | NDArray[np.bool_]
#: Per-segment trend removal, scipy.signal's ``detrend``.
Detrend = Literal["constant", "linear", False] | Callable[[NDArray[np.float64]], NDArray[np.float64]]

# Times within this fraction of a sample of a sample time count as that sample (as sim/phasor.hpp).
_SAMPLE_TOLERANCE = 1e-9


# --------------------------------------------------------------------------- argument checks
def _check_fs(fs: float) -> float:
    fs = float(fs)
    if not (math.isfinite(fs) and fs > 0.0):
        raise ValueError(f"fs: the sample rate must be a finite number > 0 Hz, got {fs:g}")
    return fs


def _record(x: ArrayLike, name: str, axis: int, finite: bool = True) -> NDArray[np.float64]:
    """x as float64 with its time axis last, non-empty, and finite unless ``finite`` is False (then
    the caller checks the samples it reads with :func:`_check_finite`)."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: expected an array of numbers ({e})") from None
    if a.ndim == 0:
        raise ValueError(f"{name}: expected an array of samples, got a scalar")
    if not -a.ndim <= axis < a.ndim:
        raise ValueError(f"axis: {axis} is out of range for {name}, which has {a.ndim} dimension(s)")
    a = np.moveaxis(a, axis, -1)
    if a.shape[-1] == 0:
        raise ValueError(f"{name}: the record is empty (0 samples along axis {axis})")
    if finite:
        _check_finite(a, name)
    return a


def _check_finite(a: NDArray[np.float64], name: str, first: int = 0) -> None:
    """Every sample of a (time last, starting at sample ``first`` of the record) is finite; the error
    names the first that is not."""
    bad = ~np.isfinite(a)
    if bad.any():
        idx = tuple(int(i) for i in np.argwhere(bad)[0])
        where = f" of channel {idx[:-1]}" if a.ndim > 1 else ""
        raise ValueError(f"{name}: sample {first + idx[-1]}{where} is {a[idx]}; every sample must be finite")


def _per_channel(v: ArrayLike, shape: tuple[int, ...], name: str) -> NDArray[np.float64]:
    """A number, or one per channel, as an array of the channels' shape."""
    a = np.asarray(v, dtype=np.float64)
    try:
        return np.broadcast_to(a, shape)
    except ValueError:
        raise ValueError(f"{name}: expected a number or one per channel (shape {shape}), got shape {a.shape}") from None


def _duration(v: float, name: str) -> float:
    v = float(v)
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"{name}: must be a finite number > 0 s, got {v:g}")
    return v


def _row(t: float, fs: float) -> int:
    """The first sample at or after time t: -1 for a time a whole sample or more before the record (or
    NaN), 2**53 (past any record) for +inf."""
    k = t * fs - _SAMPLE_TOLERANCE
    if not k > -1.0:
        return -1
    return 2**53 if k >= 2**53 else math.ceil(k)


def _rows(t_first: float, t_last: float, fs: float, n: int, name: str, min_rows: int = 1) -> tuple[int, int]:
    """Samples [first, last) of the window [t_first, t_last), which must lie in a record of n samples."""
    if not (math.isfinite(t_first) and math.isfinite(t_last)):
        raise ValueError(f"{name}: the window [{t_first:g}, {t_last:g}) s must have finite ends")
    first, last = _row(t_first, fs), _row(t_last, fs)
    if first < 0 or last > n:
        raise ValueError(
            f"{name}: the window [{t_first:g}, {t_last:g}) s is outside the record [0, {n / fs:g}) s "
            f"({n} samples at {fs:g} Hz)"
        )
    if last - first < min_rows:
        raise ValueError(
            f"{name}: the window [{t_first:g}, {t_last:g}) s holds {max(last - first, 0)} samples at "
            f"{fs:g} Hz; it needs at least {min_rows}"
        )
    return first, last


def _event_row(t: float, fs: float, n: int, name: str) -> int:
    k = _row(t, fs) if math.isfinite(t) else -1
    if not 0 <= k < n:
        raise ValueError(f"{name}: the event time must lie inside the record [0, {n / fs:g}) s, got {t:g}")
    return k


def _out(a: NDArray[Any]) -> Any:
    """A per-channel result: a Python scalar for a 1-D record (0-d here), else the array."""
    return a.item() if a.ndim == 0 else a


def _count(v: int | None, name: str) -> int | None:
    if v is None:
        return None
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)):
        raise ValueError(f"{name}: expected a whole number (or None), got {v!r}")
    return int(v)


# --------------------------------------------------------------------------- spectra
@dataclass(frozen=True)
class TransferFunction:
    """H1 estimate from input x to output y (Welch, Hann window): ``response`` = Pxy / Pxx,
    ``coherence`` = |Pxy|^2 / (Pxx Pyy). The frequency bins lie along ``axis`` of every array."""

    frequencies: NDArray[np.float64]  # Hz
    response: NDArray[np.complex128]  # unit of y per unit of x
    coherence: NDArray[np.float64]  # 0..1
    input_psd: NDArray[np.float64]  # Pxx, unit(x)^2 / Hz
    output_psd: NDArray[np.float64]  # Pyy, unit(y)^2 / Hz
    cross_psd: NDArray[np.complex128]  # Pxy = E[conj(X) Y], unit(x) unit(y) / Hz
    segments: int  # segments averaged
    axis: int  # the frequency axis, as given to transfer_function

    def band(self, f_lo: float, f_hi: float) -> TransferFunction:
        """The estimate at the bins with f_lo <= f <= f_hi (ValueError if the band holds none)."""
        sl = frequency_band(self.frequencies, f_lo, f_hi)

        def cut(a: NDArray[Any]) -> NDArray[Any]:
            return np.moveaxis(np.moveaxis(a, self.axis, -1)[..., sl], -1, self.axis)

        return replace(
            self,
            frequencies=self.frequencies[sl],
            response=cut(self.response),
            coherence=cut(self.coherence),
            input_psd=cut(self.input_psd),
            output_psd=cut(self.output_psd),
            cross_psd=cut(self.cross_psd),
        )


def transfer_function(
    x: ArrayLike,
    y: ArrayLike,
    fs: float = 1.0,
    *,
    nperseg: int | None = None,
    noverlap: int | None = None,
    nfft: int | None = None,
    detrend: Detrend = "constant",
    axis: int = -1,
) -> TransferFunction:
    """H1 transfer-function estimate from input ``x`` to output ``y`` (unbiased by noise on y), with the
    coherence and the three spectra it is made of, computed with :func:`scipy.signal.welch` and
    :func:`scipy.signal.csd` and their defaults (Hann window; ``nperseg`` None: 256; ``noverlap``
    None: ``nperseg // 2``; ``nfft`` None: ``nperseg``). ``x`` and ``y`` have the same number of
    samples along ``axis``; their other axes broadcast (one input for many outputs). A bin where Pxx
    or Pyy is 0 gives a non-finite response or coherence."""
    # scipy.signal takes seconds to import: imported here so that `import skyreach` stays light.
    from scipy import signal

    fs = _check_fs(fs)
    xa, ya = _record(x, "x", axis), _record(y, "y", axis)
    n = xa.shape[-1]
    if ya.shape[-1] != n:
        raise ValueError(
            f"y: has {ya.shape[-1]} samples along axis {axis} but x has {n}; both records must be "
            "sampled over the same time"
        )
    try:
        np.broadcast_shapes(xa.shape[:-1], ya.shape[:-1])
    except ValueError:
        raise ValueError(f"x: its channels {xa.shape[:-1]} do not broadcast with y's {ya.shape[:-1]}") from None
    seg = 256 if nperseg is None else _count(nperseg, "nperseg")
    assert seg is not None
    if seg < 2:
        raise ValueError(f"nperseg: a segment needs at least 2 samples (a 1-sample Hann window is 0), got {seg}")
    if seg > n:
        raise ValueError(
            f"nperseg: {seg} samples per segment but the record has only {n}; shorten the segment "
            "(frequency resolution fs / nperseg) or lengthen the record"
        )
    over = seg // 2 if noverlap is None else _count(noverlap, "noverlap")
    assert over is not None
    if not 0 <= over < seg:
        raise ValueError(
            f"noverlap: the overlap must be in [0, nperseg) = [0, {seg}) samples (or None for nperseg // 2), got {over}"
        )
    dft = seg if nfft is None else _count(nfft, "nfft")
    assert dft is not None
    if dft < seg:
        raise ValueError(f"nfft: the DFT length must be >= nperseg = {seg} (or None for nperseg), got {dft}")
    if isinstance(detrend, str) and detrend not in ("constant", "linear"):
        raise ValueError(f"detrend: must be 'constant', 'linear', False or a function, got {detrend!r}")
    opts: dict[str, Any] = {"fs": fs, "nperseg": seg, "noverlap": over, "nfft": dft, "detrend": detrend}
    f, pxx = signal.welch(xa, **opts)
    _, pyy = signal.welch(ya, **opts)
    _, pxy = signal.csd(xa, ya, **opts)
    with np.errstate(divide="ignore", invalid="ignore"):
        response = pxy / pxx
        coherence = np.abs(pxy) ** 2 / (pxx * pyy)

    def back(a: NDArray[Any]) -> NDArray[Any]:
        return np.moveaxis(a, -1, axis)

    return TransferFunction(
        frequencies=f,
        response=back(response),
        coherence=back(coherence),
        input_psd=back(pxx),
        output_psd=back(pyy),
        cross_psd=back(pxy),
        segments=(n - over) // (seg - over),
        axis=axis,
    )


def frequency_band(frequencies: ArrayLike, f_lo: float, f_hi: float) -> slice:
    """The slice of the bins with f_lo <= f <= f_hi in an ascending array of frequencies (ValueError,
    quoting the bin spacing, if the band holds no bin)."""
    f = np.asarray(frequencies, dtype=np.float64)
    if f.ndim != 1 or f.size == 0 or np.any(np.diff(f) <= 0.0):
        raise ValueError("frequencies: expected a non-empty 1-D array in ascending order")
    if not (math.isfinite(f_lo) and math.isfinite(f_hi)):
        raise ValueError(f"f_lo: the band [{f_lo:g}, {f_hi:g}] Hz must have finite ends")
    if f_lo > f_hi:
        raise ValueError(f"f_hi: the band [{f_lo:g}, {f_hi:g}] Hz is inverted (f_hi < f_lo)")
    first = int(np.searchsorted(f, f_lo, side="left"))
    last = int(np.searchsorted(f, f_hi, side="right"))
    if last <= first:
        spacing = f[1] - f[0] if f.size > 1 else 0.0
        raise ValueError(
            f"f_lo: no frequency bin lies in [{f_lo:g}, {f_hi:g}] Hz (bins every {spacing:g} Hz from "
            f"{f[0]:g} to {f[-1]:g} Hz); widen the band or use longer segments"
        )
    return slice(first, last)


# --------------------------------------------------------------------------- convergence
@dataclass(frozen=True)
class Settling:
    """Settling of a signal after an event into ``reference`` +/- ``band``: ``settled_at`` is the first
    sample time at or after the event from which every later sample lies in the band."""

    reference: PerChannel  # y_ref
    band: PerChannel  # half-width, atol + rtol |reference|
    settled: PerChannelBool  # False if the last sample is outside the band
    settled_at: PerChannel  # s, absolute; NaN if not settled
    time: PerChannel  # settled_at - event_time, s; NaN if not settled
    peak_deviation: PerChannel  # max |y - reference| from the event on


def final_value(y: ArrayLike, fs: float, final_window: float, axis: int = -1) -> PerChannel:
    """Mean of ``y`` over its last ``final_window`` seconds, ``[N/fs - final_window, N/fs)``: the final
    value of a settling signal, per channel."""
    fs = _check_fs(fs)
    a = _record(y, "y", axis)
    value: PerChannel = _out(_final_value(a, fs, final_window))
    return value


def _final_value(a: NDArray[np.float64], fs: float, final_window: float) -> NDArray[np.float64]:
    final_window = _duration(final_window, "final_window")
    n = a.shape[-1]
    end = n / fs
    first, last = _rows(end - final_window, end, fs, n, "final_window")
    return np.asarray(np.mean(a[..., first:last], axis=-1))


def settling_time(
    y: ArrayLike,
    fs: float,
    event_time: float,
    *,
    reference: ArrayLike | None = None,
    final_window: float | None = None,
    atol: float = 0.0,
    rtol: float = 0.0,
    axis: int = -1,
) -> Settling:
    """Settling of every channel of ``y`` after ``event_time`` into reference +/- (atol + rtol
    |reference|), the band of :func:`numpy.isclose`. The reference is given (a number or one per
    channel, e.g. the true value) or is :func:`final_value` over the last ``final_window`` seconds.
    A channel whose last sample is outside the band has not settled (``time`` NaN)."""
    fs = _check_fs(fs)
    a = _record(y, "y", axis)
    if (reference is None) == (final_window is None):
        raise ValueError(
            "reference: give reference= (e.g. the true value) or final_window= (seconds at the end "
            "of the record whose mean is the reference)"
            if reference is None
            else "final_window: give either reference= or final_window=, not both"
        )
    n, channels = a.shape[-1], a.shape[:-1]
    k_e = _event_row(event_time, fs, n, "event_time")
    if reference is not None:
        ref = _per_channel(reference, channels, "reference")
        if not np.all(np.isfinite(ref)):
            raise ValueError("reference: every value must be finite")
    else:
        assert final_window is not None
        ref = _final_value(a, fs, final_window)
    for name, v in (("atol", atol), ("rtol", rtol)):
        if not (math.isfinite(v) and v >= 0.0):
            raise ValueError(f"{name}: must be a finite number >= 0, got {v:g}")
    band = atol + rtol * np.abs(ref)
    if np.any(band <= 0.0):
        raise ValueError(
            "atol: the band atol + rtol |reference| is 0 (reference "
            f"{np.asarray(ref)[band <= 0.0].flat[0]:g}); give atol > 0 or rtol > 0 with a non-zero "
            "reference"
        )
    dev = np.abs(a[..., k_e:] - ref[..., None])
    outside = dev > band[..., None]
    after = dev.shape[-1]
    # Index (from k_e) of the last sample outside the band, -1 if none.
    last_out = np.where(outside.any(axis=-1), after - 1 - np.argmax(outside[..., ::-1], axis=-1), -1)
    settled = last_out < after - 1
    settled_at = np.where(settled, (k_e + last_out + 1) / fs, np.nan)
    return Settling(
        reference=_out(np.asarray(ref)),
        band=_out(np.asarray(band)),
        settled=_out(settled),
        settled_at=_out(settled_at),
        time=_out(settled_at - event_time),
        peak_deviation=_out(dev.max(axis=-1)),
    )


@dataclass(frozen=True)
class WindowedRms:
    """Rms over the windows ``[t_first[i], t_last[i])``; ``rms`` has the windows where the record had
    its time axis."""

    t_first: NDArray[np.float64]  # s
    t_last: NDArray[np.float64]  # s
    rms: NDArray[np.float64]


def windowed_rms(
    x: ArrayLike,
    fs: float,
    window: float,
    *,
    reference: ArrayLike | None = None,
    start: float = 0.0,
    step: float | None = None,
    count: int | None = None,
    axis: int = -1,
) -> WindowedRms:
    """Rms of ``x - reference`` (``reference`` None: of x; else of x's shape) over the windows
    ``[start + i step, start + i step + window)``, ``i < count`` (``step`` None: ``window``, back to
    back; ``count`` None: every window that fits in the record)."""
    fs = _check_fs(fs)
    a = _error_record(x, reference, axis)
    t_first, t_last, rms = _windowed_rms(a, fs, window, start, step, count)
    return WindowedRms(t_first=t_first, t_last=t_last, rms=np.moveaxis(rms, -1, axis))


def _error_record(x: ArrayLike, reference: ArrayLike | None, axis: int) -> NDArray[np.float64]:
    a = _record(x, "x", axis)
    if reference is None:
        return a
    if np.shape(reference) != np.shape(x):
        raise ValueError(f"reference: must have the shape of x {np.shape(x)}, got {np.shape(reference)}")
    return a - _record(reference, "reference", axis)


def _windowed_rms(
    a: NDArray[np.float64], fs: float, window: float, start: float, step: float | None, count: int | None
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    window = _duration(window, "window")
    step = window if step is None else _duration(step, "step")
    count = _count(count, "count")
    if count is not None and count < 1:
        raise ValueError(f"count: must be >= 1 (or None for every window that fits), got {count}")
    n = a.shape[-1]
    _event_row(start, fs, n, "start")
    if count is None:
        span = n / fs - window
        capacity = 0 if span < 0.0 else math.floor(span / step) + 1
        if capacity > n:
            raise ValueError(
                f"step: a step of {step:g} s at {fs:g} Hz is below one sample: it would make more "
                f"windows than the record has samples ({n}); use step >= 1/fs = {1.0 / fs:g} s"
            )
        count = 0
        while _row(start + count * step + window, fs) <= n:
            count += 1
        if count == 0:
            raise ValueError(
                f"window: a {window:g} s window from {start:g} s does not fit in the record [0, {n / fs:g}) s"
            )
    last_start = start + (count - 1) * step
    _rows(last_start, last_start + window, fs, n, "count")  # before anything is sized by count
    t_first = np.asarray(start + np.arange(count) * step, dtype=np.float64)
    rms: NDArray[np.float64] = np.empty(a.shape[:-1] + (count,), dtype=np.float64)
    for i in range(count):
        k0, k1 = _rows(float(t_first[i]), float(t_first[i]) + window, fs, n, "count")
        rms[..., i] = np.sqrt(np.mean(np.square(a[..., k0:k1]), axis=-1))
    return t_first, np.asarray(t_first + window, dtype=np.float64), rms


@dataclass(frozen=True)
class RmsSettling:
    """When the windowed rms falls to the level for good: ``settled_at`` is the end of the first window
    from which every window's rms is <= ``level``."""

    level: PerChannel
    settled: PerChannelBool  # False if the last window's rms is above the level
    settled_at: PerChannel  # s, absolute (a window's end); NaN if not settled
    time: PerChannel  # settled_at - event_time, s (>= window); NaN if not settled
    final_rms: PerChannel  # rms of the last window


def rms_settling_time(
    x: ArrayLike,
    fs: float,
    event_time: float,
    window: float,
    level: ArrayLike,
    *,
    reference: ArrayLike | None = None,
    step: float | None = None,
    axis: int = -1,
) -> RmsSettling:
    """When the rms of ``x - reference`` over the windows ``[event_time + i step, ... + window)``
    (``step`` None: ``window``) falls to <= ``level`` (a number or one per channel) and stays there."""
    fs = _check_fs(fs)
    a = _error_record(x, reference, axis)
    lv = _per_channel(level, a.shape[:-1], "level")
    if not np.all(np.isfinite(lv) & (lv > 0.0)):
        raise ValueError(f"level: must be a finite number > 0 for every channel, got {np.asarray(level)}")
    _event_row(event_time, fs, a.shape[-1], "event_time")
    _, t_last, rms = _windowed_rms(a, fs, window, event_time, step, None)
    below = rms <= lv[..., None]
    w = rms.shape[-1]
    # First window of the final run at or below the level (w: none).
    run = np.argmin(below[..., ::-1], axis=-1)
    first = np.where(below.all(axis=-1), 0, w - run)
    settled = first < w
    settled_at = np.where(settled, t_last[np.minimum(first, w - 1)], np.nan)
    return RmsSettling(
        level=_out(np.asarray(lv)),
        settled=_out(settled),
        settled_at=_out(settled_at),
        time=_out(settled_at - event_time),
        final_rms=_out(rms[..., -1]),
    )


# --------------------------------------------------------------------------- tones
def phasor(x: ArrayLike, fs: float, f_hz: float, t_first: float, t_last: float, axis: int = -1) -> Any:
    """Least-squares complex amplitude X of the ``f_hz`` tone over ``[t_first, t_last)``: x_k ~ Re(X
    e^{j 2 pi f k / fs}), the phase referred to t = 0, fitted as a cos + b sin with the 2 x 2 normal
    equations (exact for any window, not only whole periods; the simulator's sim/phasor.hpp). A
    complex for a 1-D record, else an array of the channels' shape."""
    fs = _check_fs(fs)
    a = _record(x, "x", axis, finite=False)  # only the window's samples are read
    f_hz = float(f_hz)
    if not (math.isfinite(f_hz) and 0.0 < f_hz < 0.5 * fs):
        raise ValueError(f"f_hz: must lie strictly between 0 and the Nyquist frequency {0.5 * fs:g} Hz, got {f_hz:g}")
    k0, k1 = _rows(t_first, t_last, fs, a.shape[-1], "t_last", min_rows=3)
    th = (2.0 * math.pi * f_hz / fs) * np.arange(k0, k1, dtype=np.float64)
    c, s = np.cos(th), np.sin(th)
    seg = a[..., k0:k1]
    _check_finite(seg, "x", k0)

    def dot(u: NDArray[np.float64], v: NDArray[np.float64]) -> Any:
        # einsum's own loop: a BLAS dot costs threads and is many times slower on a loaded machine.
        return np.einsum("...n,n->...", u, v)

    sxc, sxs = dot(seg, c), dot(seg, s)
    scc, sss, scs = dot(c, c), dot(s, s), dot(c, s)
    det = scc * sss - scs * scs  # > 0: three samples of a tone strictly inside (0, fs/2) span cos and sin
    cos_coef = (sxc * sss - sxs * scs) / det
    sin_coef = (sxs * scc - sxc * scs) / det
    return _out(np.asarray(cos_coef - 1j * sin_coef))  # a cos + b sin = Re((a - j b) e^{j th})


def tone_amplitude(x: ArrayLike, fs: float, f_hz: float, t_first: float, t_last: float, axis: int = -1) -> Any:
    """|:func:`phasor`|: the amplitude of the ``f_hz`` tone over ``[t_first, t_last)``."""
    return _out(np.abs(np.asarray(phasor(x, fs, f_hz, t_first, t_last, axis))))
