"""Every bound class is safe against construction done by halves (issue 8, class 4).

``Cls.__new__(Cls)`` without ``__init__`` used to give an object whose C++ part was never built
(garbage ``dofs``, a hanging ``param_names``), and a second ``obj.__init__(...)`` was silently
ignored. The test walks every class of ``skyreach._core`` (and its submodules), so a class added
later is covered without editing this file; it fails if a constructible class has no example here.
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Iterator
from types import ModuleType
from typing import Any

import pytest

from skyreach import _core


def _classes(module: ModuleType) -> Iterator[type]:
    for _, value in inspect.getmembers(module):
        if inspect.ismodule(value) and value.__name__.startswith(module.__name__):
            yield from _classes(value)
        elif inspect.isclass(value) and value.__module__.startswith("skyreach._core"):
            yield value


CLASSES = sorted(set(_classes(_core)), key=lambda c: c.__qualname__)


def _paper_design() -> _core.SectionDesign:
    return _core.design.lowpass2(2 * 3.141592653589793 * 10.0, 0.7)


# Arguments of a valid construction, per class with a Python constructor.
EXAMPLES: dict[str, Callable[[], tuple[Any, ...]]] = {
    "StepStatus": lambda: (0,),
    "SkyhookTarget": lambda: (7.54, 0.7),
    "SectionDesign": lambda: (2, 0.0, 0.0, 1.0, 10.0, 0.7),
    "Filter": lambda: (_paper_design(), 10000.0),
    "FilterF32": lambda: (_paper_design(), 10000.0),
    "ControllerConfig": lambda: (),
    "Controller": lambda: (_core.ControllerConfig(),),
    "ModelReferenceConfig": lambda: (),
    "ModelReferenceController": lambda: (_core.ModelReferenceConfig(),),
    "PlantConfig": lambda: (),
    "SensorConfig": lambda: (),
    "ExcitationConfig": lambda: (),
    "SimulationConfig": lambda: (),
    "FaultConfig": lambda: ("spike", "gap", 0, 1.0, 1e-4, 5e-5),
    "Telemetry": lambda: (_core.Controller(_core.ControllerConfig()),),
}


def test_the_walk_finds_the_classes() -> None:
    names = {c.__qualname__ for c in CLASSES}
    assert {"Controller", "ModelReferenceController", "SimulationConfig", "ExcitationGram"} <= names
    assert set(EXAMPLES) <= names, f"examples for classes that no longer exist: {set(EXAMPLES) - names}"


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__qualname__)
def test_new_alone_is_refused(cls: type) -> None:
    with pytest.raises(TypeError, match=rf"{cls.__qualname__}\.__new__\(\) alone"):
        cls.__new__(cls)  # type: ignore[call-overload]


@pytest.mark.parametrize("cls", CLASSES, ids=lambda c: c.__qualname__)
def test_second_init_is_refused_and_changes_nothing(cls: type) -> None:
    if cls.__qualname__ not in EXAMPLES:
        # Result types are made by C++ only: Python cannot construct them at all.
        with pytest.raises(TypeError, match="No constructor defined"):
            cls()
        return
    args = EXAMPLES[cls.__qualname__]()
    obj = cls(*args)
    with pytest.raises(TypeError, match=rf"{cls.__qualname__}\.__init__\(\) on an object that is already built"):
        obj.__init__(*args)  # type: ignore[misc]


def test_a_second_init_does_not_reconfigure_a_controller() -> None:
    ctl = _core.Controller(_core.ControllerConfig())
    with pytest.raises(TypeError, match="already built"):
        ctl.__init__(_core.ControllerConfig.paper(2))  # type: ignore[misc]
    assert ctl.dofs == 1
    assert ctl.param_names == ["k", "c", "m", "f"]


def test_normal_construction_copies_and_results_still_work() -> None:
    cfg = _core.ControllerConfig()
    copied = cfg.copy()
    copied.sample_rate_hz = 5000.0
    assert cfg.sample_rate_hz == 10000.0
    ctl = _core.Controller(cfg)
    assert ctl.step(0.0, 0.0) == _core.StepStatus.DISENGAGED
    # A failed construction raises and leaves nothing half-built behind.
    bad = _core.ControllerConfig()
    bad.sample_rate_hz = -1.0
    with pytest.raises(ValueError, match="sample_rate_hz"):
        _core.Controller(bad)
    with pytest.raises(TypeError, match="incompatible constructor arguments"):
        _core.Controller(3)  # type: ignore[arg-type]
