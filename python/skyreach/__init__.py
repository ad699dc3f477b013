"""skyreach: the model-reaching adaptive vibration-isolation controller of Zuo, Slotine & Nayfeh.

The numbers are computed in C++ (the compiled module ``skyreach._core``: controller, filters,
design checks, simulator); this package adds scenarios, a one-call ``simulate`` and the
``skyreach`` command line.

>>> import skyreach
>>> run = skyreach.simulate("paper-10hz", {"simulation.duration": 8.0})   # doctest: +SKIP
>>> run["platform_velocity"].shape                                       # doctest: +SKIP
(80000, 1)
"""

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
    __version__,
    classical_transmissibility,
    design,
    geophone_stability,
    is_fault,
    manifold_characteristic_polynomial,
    manifold_poles,
    manifold_transmissibility,
    routh_hurwitz_stable,
    tracking_stability,
)
from . import analysis
from .scenario import Scenario, ScenarioError, builtin_scenarios, load_scenario
from .simulation import Run, RunInterrupted, simulate

__all__ = [
    # Python layer
    "Run",
    "RunInterrupted",
    "analysis",
    "Scenario",
    "ScenarioError",
    "builtin_scenarios",
    "load_scenario",
    "simulate",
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
    "__version__",
    "classical_transmissibility",
    "design",
    "geophone_stability",
    "is_fault",
    "manifold_characteristic_polynomial",
    "manifold_poles",
    "manifold_transmissibility",
    "routh_hurwitz_stable",
    "tracking_stability",
]
