"""skyreach: the model-reaching adaptive vibration-isolation controller of Zuo, Slotine & Nayfeh.

The numbers are computed in C++ (the compiled module ``skyreach._core``: controller, filters,
design checks, simulator); this package adds scenarios, a one-call ``simulate`` and the
``skyreach`` command line.

>>> import skyreach
>>> run = skyreach.simulate("paper-10hz", {"simulation.duration": 8.0})   # doctest: +SKIP
>>> run["platform_velocity"].shape                                       # doctest: +SKIP
(80000, 1)
"""

from . import analysis, lti
from ._core import (
    Controller,
    ControllerConfig,
    ExcitationConfig,
    Filter,
    FilterF32,
    GeophoneStability,
    ModelReferenceConfig,
    ModelReferenceController,
    PlantConfig,
    SectionDesign,
    SensorConfig,
    SimulationConfig,
    SkyhookTarget,
    StepStatus,
    Telemetry,
    __version__,
    classical_transmissibility,
    config_field_names,
    config_fingerprint,
    design,
    geophone_stability,
    is_fault,
    manifold_characteristic_polynomial,
    manifold_poles,
    manifold_transmissibility,
    routh_hurwitz_stable,
    tracking_stability,
)
from .scenario import Scenario, ScenarioError, builtin_scenarios, load_scenario
from .simulation import Run, RunInterrupted, simulate
from .state_files import ConfigMismatchError, load_estimates, load_state, save_estimates, save_state
from .studies import sweep  # noqa: E402  (dask, xarray and zarr are imported when a study runs)

__all__ = [
    # Python layer
    "Run",
    "RunInterrupted",
    "analysis",
    "lti",
    "Scenario",
    "ScenarioError",
    "builtin_scenarios",
    "load_scenario",
    "simulate",
    "sweep",
    "ConfigMismatchError",
    "load_estimates",
    "load_state",
    "save_estimates",
    "save_state",
    # compiled core (skyreach._core)
    "Controller",
    "ControllerConfig",
    "ExcitationConfig",
    "Filter",
    "FilterF32",
    "GeophoneStability",
    "ModelReferenceConfig",
    "ModelReferenceController",
    "PlantConfig",
    "SectionDesign",
    "SensorConfig",
    "SimulationConfig",
    "SkyhookTarget",
    "StepStatus",
    "Telemetry",
    "__version__",
    "classical_transmissibility",
    "config_field_names",
    "config_fingerprint",
    "design",
    "geophone_stability",
    "is_fault",
    "manifold_characteristic_polynomial",
    "manifold_poles",
    "manifold_transmissibility",
    "routh_hurwitz_stable",
    "tracking_stability",
]
