"""The design's transfer functions, as LTI objects a control engineer can put into scipy.signal
(or python-control): the ideal skyhook target, the corrected geophone, and the closed loop on the
manifold of either law, for one DOF of a scenario.

Every function takes a scenario (a :class:`~skyreach.Scenario`, a bound ``SimulationConfig``, or
anything :func:`~skyreach.load_scenario` accepts: a built-in name, a path, a mapping) and a DOF
index, and returns a continuous ``scipy.signal.TransferFunction`` (``python_control=True``: a
``control.TransferFunction``, python-control being imported only then)::

    import numpy as np
    from scipy import signal
    from skyreach import lti

    T = lti.manifold_transmissibility("paper-10hz")            # x/x0 on sigma-hat = 0, eq. (16)
    w, mag_db, phase_deg = signal.bode(T, w=2 * np.pi * np.logspace(-2, 3, 500))

Units: s is in rad/s (``freqresp``/``bode`` take and return w in rad/s: w = 2 pi f); every
response is dimensionless, x/x0 (platform over base displacement; the same ratio for the
velocities) or v-hat/x' (the velocity estimate over the true absolute velocity). The corners are
the scenario's keys in Hz and converted here, omega = 2 pi f:

- skyhook target (eq. 2): ``controller.target_frequency_hz``, ``controller.target_damping``;
- the real geophone (eq. 15): ``sensors.geophone_frequency_hz``, ``sensors.geophone_damping``;
- its correction network (section III, with ``controller.geophone_correction``): the geophone it
  assumes, ``controller.geophone_frequency_hz``/``geophone_damping``, moved to
  ``controller.corrected_frequency_hz``/``corrected_damping``;
- the model-reference law's tracking corner Lambda = 2 pi ``controller.tracking_bandwidth_hz``.

The plant does not enter (on the manifold the loop's response is the design's, whatever the
plant), so a state-space plant, flexible modes or several DOF are fine. The models are the
continuous design: the anti-aliasing filters, the sampling, the converters and the computation
delay are left out (at paper-10hz each moves the 10 Hz response by < 0.1 %,
docs/results/paper-10hz.md). The sections are built by the C++ designs (``skyreach.design``,
``SkyhookTarget.displacement_filter``), as the controller builds its filters.
"""

from __future__ import annotations

import importlib
import math
from typing import TYPE_CHECKING, Any, Literal, overload

import numpy as np
from numpy.typing import NDArray

from . import _core
from .scenario import ScenarioError, describe
from .simulation import ScenarioLike, _as_scenario

if TYPE_CHECKING:
    from scipy import signal

    # What signal.TransferFunction(num, den) returns (scipy-stubs: a continuous, float64 system).
    TransferFunction = signal.TransferFunction[np.float64, None]

__all__ = ["corrected_geophone", "manifold_transmissibility", "model_reference_loop", "skyhook_target"]

# A polynomial in s, highest power first (numpy.polymul's and scipy.signal's order).
_Poly = NDArray[np.float64]


# --------------------------------------------------------------------------- the scenario's values


def _per_dof(values: Any, key: str, dof: int) -> float:
    """Entry ``dof`` of a per-DOF key's bound value (a scalar key holds the same for every DOF),
    checked finite and > 0: a corner or damping of 0 or less describes no filter."""
    a = np.asarray(values, dtype=float).reshape(-1)
    v = float(a[dof] if a.size > 1 else a[0])
    if not (math.isfinite(v) and v > 0.0):
        raise ScenarioError(key, f"must be a finite number > 0 for a transfer function (DOF {dof}: {v!r})")
    return v


def _dof_index(dof: Any, n: int, name: str) -> int:
    if isinstance(dof, bool) or not isinstance(dof, (int, np.integer)):
        raise TypeError(f"dof: expected an integer DOF index 0..{n - 1}, got {describe(dof)}")
    if not 0 <= int(dof) < n:
        raise ValueError(
            f"dof: {int(dof)} is not a DOF of scenario {name!r}, which has {n} (dof = 0..{n - 1})"
            if n > 1
            else f"dof: {int(dof)} is not a DOF of scenario {name!r}, which has one (dof = 0)"
        )
    return int(dof)


class _Design:
    """The values of one DOF's design, read from the bound configuration (scalars broadcast)."""

    def __init__(self, scenario: ScenarioLike, dof: Any) -> None:
        sc = _as_scenario(scenario, None)
        self.dof = _dof_index(dof, sc.n_dof, sc.name)
        self._config = sc.to_config()

    def value(self, key: str) -> float:
        """``section.key`` for this DOF (> 0, finite), from the bound configuration."""
        section, _, name = key.partition(".")
        if key == "controller.tracking_bandwidth_hz":  # bound on the simulation, beside the law's config
            return _per_dof(self._config.tracking_bandwidth_hz, key, self.dof)
        return _per_dof(getattr(getattr(self._config, section), name), key, self.dof)

    def target(self) -> _core.SkyhookTarget:
        """The skyhook target of eq. (2): omega_s = 2 pi target_frequency_hz, zeta_s."""
        return _core.SkyhookTarget.from_hz(
            self.value("controller.target_frequency_hz"), self.value("controller.target_damping")
        )

    def geophone(self) -> tuple[_Poly, _Poly]:
        """G = v-hat / x': the real geophone (eq. 15) times the correction network when
        ``controller.geophone_correction`` is on. When the network assumes the real geophone
        (controller.geophone_* == sensors.geophone_*) its zeros cancel the geophone's poles and G
        is second order, s^2/(s^2 + 2 zeta2 omega2 s + omega2^2), the loop geophone the C++
        checks (eq. 17) use; else the fourth-order product."""
        f_g, z_g = self.value("sensors.geophone_frequency_hz"), self.value("sensors.geophone_damping")
        raw = _section(_core.design.geophone(2.0 * math.pi * f_g, z_g))
        if not bool(self._config.controller.geophone_correction):
            return raw
        f1, z1 = self.value("controller.geophone_frequency_hz"), self.value("controller.geophone_damping")
        f2, z2 = self.value("controller.corrected_frequency_hz"), self.value("controller.corrected_damping")
        corr = _section(_core.design.geophone_correction(2.0 * math.pi * f1, z1, 2.0 * math.pi * f2, z2))
        if (f1, z1) == (f_g, z_g):
            return raw[0], corr[1]
        return _mul(raw[0], corr[0]), _mul(raw[1], corr[1])


def _mul(a: _Poly | list[float], b: _Poly | list[float]) -> _Poly:
    return np.asarray(np.polymul(a, b), dtype=np.float64)


def _add(a: _Poly | list[float], b: _Poly | list[float]) -> _Poly:
    return np.asarray(np.polyadd(a, b), dtype=np.float64)


def _section(d: _core.SectionDesign) -> tuple[_Poly, _Poly]:
    """A bound continuous section as (numerator, denominator) in s (filters.hpp's SectionDesign:
    (b2 s^2 + b1 s + b0)/(s^2 + 2 zeta omega s + omega^2), or (b1 s + b0)/(s + omega))."""
    if d.order == 1:
        return np.array([d.b1, d.b0]), np.array([1.0, d.omega])
    return np.array([d.b2, d.b1, d.b0]), np.array([1.0, 2.0 * d.zeta * d.omega, d.omega * d.omega])


def _system(num: _Poly, den: _Poly, python_control: bool) -> Any:
    """num/den as a scipy.signal (or python-control) continuous transfer function. Leading zeros
    of num are dropped here: scipy warns (BadCoefficients) when it has to drop them itself."""
    num = np.trim_zeros(np.asarray(num, dtype=float), "f")
    den = np.asarray(den, dtype=float)
    if python_control:
        try:
            control = importlib.import_module("control")
        except ImportError as e:
            raise ImportError(
                "python_control=True needs python-control: pip install control "
                "(or leave python_control False for a scipy.signal.TransferFunction)"
            ) from e
        return control.TransferFunction(num.tolist(), den.tolist())
    from scipy import signal  # here: importing scipy.signal takes ~0.8 s, and `import skyreach` imports this module

    return signal.TransferFunction(num, den)


# --------------------------------------------------------------------------- the transfer functions


@overload
def skyhook_target(
    scenario: ScenarioLike, dof: int = 0, *, python_control: Literal[False] = False
) -> TransferFunction: ...
@overload
def skyhook_target(scenario: ScenarioLike, dof: int = 0, *, python_control: bool) -> Any: ...
def skyhook_target(scenario: ScenarioLike, dof: int = 0, *, python_control: bool = False) -> Any:
    """x/x0 of the ideal skyhook target, eq. (2): x'' + C-bar x' + K-bar (x - x0) = 0, i.e.

        x/x0 = K-bar / (s^2 + C-bar s + K-bar),  K-bar = omega_s^2,  C-bar = 2 zeta_s omega_s,

    omega_s = 2 pi ``controller.target_frequency_hz`` (rad/s), zeta_s = ``controller.target_damping``
    of DOF ``dof`` (``SkyhookTarget.displacement_filter()``; the run's ``target_displacement``)."""
    d = _Design(scenario, dof)
    return _system(*_section(d.target().displacement_filter()), python_control)


@overload
def corrected_geophone(
    scenario: ScenarioLike, dof: int = 0, *, python_control: Literal[False] = False
) -> TransferFunction: ...
@overload
def corrected_geophone(scenario: ScenarioLike, dof: int = 0, *, python_control: bool) -> Any: ...
def corrected_geophone(scenario: ScenarioLike, dof: int = 0, *, python_control: bool = False) -> Any:
    """G = v-hat / x': the controller's velocity estimate (the run's ``corrected_velocity``) over the
    true absolute velocity (``platform_velocity``), dimensionless. It is the real geophone of
    eq. (15), s^2/(s^2 + 2 zeta_g omega_g s + omega_g^2) with omega_g = 2 pi
    ``sensors.geophone_frequency_hz`` and zeta_g = ``sensors.geophone_damping``, times, with
    ``controller.geophone_correction``, the correction network of section III
    (``skyreach.design.geophone_correction``):

        (s^2 + 2 zeta1 omega1 s + omega1^2) / (s^2 + 2 zeta2 omega2 s + omega2^2),

    omega1 = 2 pi ``controller.geophone_frequency_hz``, zeta1 = ``controller.geophone_damping`` (the
    geophone the network assumes), omega2 = 2 pi ``controller.corrected_frequency_hz``, zeta2 =
    ``controller.corrected_damping``. When the assumed geophone is the real one the network's zeros
    cancel its poles and G = s^2/(s^2 + 2 zeta2 omega2 s + omega2^2) (second order, as returned);
    a mismatch keeps the fourth-order product. The gains (V per m/s) cancel: v-hat is in m/s."""
    d = _Design(scenario, dof)
    return _system(*d.geophone(), python_control)


@overload
def manifold_transmissibility(
    scenario: ScenarioLike, dof: int = 0, *, python_control: Literal[False] = False
) -> TransferFunction: ...
@overload
def manifold_transmissibility(scenario: ScenarioLike, dof: int = 0, *, python_control: bool) -> Any: ...
def manifold_transmissibility(scenario: ScenarioLike, dof: int = 0, *, python_control: bool = False) -> Any:
    """x/x0 of the model-reaching loop on its manifold sigma-hat = 0, eq. (16) with the geophone:
    sigma-hat = v-hat + z with v-hat = G s x (:func:`corrected_geophone`) and
    z = K-bar/(s + C-bar) (x - x0), so sigma-hat = 0 gives

        x/x0 = K-bar / (G s (s + C-bar) + K-bar)

    (K-bar, C-bar of :func:`skyhook_target`). With G = s^2/D_g, D_g = s^2 + 2 zeta_g omega_g s +
    omega_g^2 (the corrected geophone's corner), this is the C++
    ``skyreach.manifold_transmissibility(target, omega_g, zeta_g, f)``,
    K-bar D_g / (s^3 (s + C-bar) + K-bar D_g); its poles are ``skyreach.manifold_poles`` (stable iff
    eq. 17 holds; an unstable design, e.g. the raw geophone, is returned as it is). With an ideal
    velocity sensor (G = 1) it is the skyhook target itself."""
    d = _Design(scenario, dof)
    t = d.target()
    num_g, den_g = d.geophone()
    kbar = t.kbar
    # G s (s + C-bar) + K-bar, over D_g: N_g s (s + C-bar) + K-bar D_g.
    den = _add(_mul(num_g, [1.0, t.cbar, 0.0]), kbar * den_g)
    return _system(kbar * den_g, den, python_control)


@overload
def model_reference_loop(
    scenario: ScenarioLike, dof: int = 0, *, python_control: Literal[False] = False
) -> TransferFunction: ...
@overload
def model_reference_loop(scenario: ScenarioLike, dof: int = 0, *, python_control: bool) -> Any: ...
def model_reference_loop(scenario: ScenarioLike, dof: int = 0, *, python_control: bool = False) -> Any:
    """x/x0 of the model-reference baseline (``controller.law = "model_reference"``,
    docs/guides/model-reference.md) on its surface s = e' + Lambda e = 0:

        x/x0 = H (s + Lambda) / (G s + Lambda),

    H the ideal skyhook (:func:`skyhook_target`, the reference model driven by the true base
    velocity), G the corrected geophone (:func:`corrected_geophone`), Lambda = 2 pi
    ``controller.tracking_bandwidth_hz`` (rad/s). From model_reference.hpp: e = d - d_m = x - x_m and
    e' = v-hat - v_m = G s x - s x_m, so e' + Lambda e = 0 gives x (G s + Lambda) = x_m (s + Lambda)
    with x_m = H x0. Its poles are the skyhook's and those of s^3 + Lambda D_g (the tracking
    condition, ``skyreach.tracking_stability``). At the defaults (10 Hz) |x/x0| is within 0.635 dB
    of |H| at every frequency (the largest at 1.46 Hz), 0.315 dB at 10 Hz."""
    d = _Design(scenario, dof)
    lam = 2.0 * math.pi * d.value("controller.tracking_bandwidth_hz")
    num_h, den_h = _section(d.target().displacement_filter())
    num_g, den_g = d.geophone()
    num = _mul(_mul(num_h, [1.0, lam]), den_g)
    den = _mul(den_h, _add(_mul(num_g, [1.0, 0.0]), lam * den_g))
    return _system(num, den, python_control)
