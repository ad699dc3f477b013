"""A study as data: the base scenario, the swept keys and what is measured, read from a TOML file or
given from Python, and checked in full before anything runs.

A study file::

    [study]
    name = "mass-and-delay"
    scenario = "paper-10hz"        # a built-in scenario or a scenario file (relative to this file)
    seed = 1                       # each run's simulation.seed is derived from it and the run index

    [set]                          # overrides of the base scenario, as --set
    simulation.duration = 15.0

    [grid]                         # a full factorial: one dimension per key, in this order
    plant.mass = [0.5, 1.0, 2.0]
    sensors.delay_samples = [0, 1, 2, 3]

    [random]                       # Monte Carlo: `samples` draws (the same draws at every grid point)
    samples = 20
    seed = 7                       # of the draws (default: the study seed)
    plant.friction = { distribution = "uniform", low = 0.0, high = 0.05 }
    sensors.gap_noise_density = { distribution = "log-uniform", low = 1e-11, high = 1e-9 }
    plant.damping_ratio = { distribution = "normal", mean = 0.03, std = 0.005 }
    plant.friction_model = { distribution = "choice", values = ["coulomb", "stribeck"] }

    [variants]                     # named controllers compared on the same points (a dimension)
    model_reaching = {}
    fixed_gain = { "controller.adaptation" = false, fixed_gain_error = 0.2 }
    model_reference = { "controller.law" = "model_reference" }

    [metrics]                      # see MetricSettings
    window = 5.0
    functions = ["mypackage.metrics:peak_force"]   # user metrics: f(run) -> number

    [records]                      # optional: keep decimated records of every run
    every = 100
    channels = ["platform_velocity", "control"]

The dimensions of the results are, in order: ``variant`` (with [variants]), the grid keys (their
dotted names, e.g. ``plant.mass``), and ``sample`` (with [random]). Runs are numbered in C order
over them; run i's ``simulation.seed`` is drawn from ``numpy.random.SeedSequence(seed,
spawn_key=(i,))``, so a result does not depend on where or when its run was scheduled.
"""

from __future__ import annotations

import json
import math
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from .. import _core
from ..scenario import Scenario, ScenarioError, describe, load_scenario
from ..scenario.errors import unknown
from ..simulation import CHANNELS, validate_scenario

if sys.version_info >= (3, 11):
    import tomllib
else:  # pragma: no cover - exercised on Python 3.10 only
    import tomli as tomllib

__all__ = [
    "DISTRIBUTIONS",
    "Distribution",
    "MetricSettings",
    "RecordSettings",
    "Study",
    "StudyError",
    "load_study",
    "run_seed",
]

#: The distributions of a [random] key and the parameters each one takes.
DISTRIBUTIONS: dict[str, tuple[str, ...]] = {
    "uniform": ("low", "high"),
    "normal": ("mean", "std"),
    "log-uniform": ("low", "high"),
    "choice": ("values",),
}
#: The sections of a study file.
SECTIONS = ("study", "set", "grid", "random", "variants", "metrics", "records")
_STUDY_KEYS = ("name", "description", "scenario", "seed")
#: A [variants] entry that is not a scenario key: the fixed-gain baseline's parameter error. The
#: variant's controller.initial_estimates become the run's true parameters times (1 + error), and
#: adaptation is switched off.
FIXED_GAIN_ERROR = "fixed_gain_error"
#: The dimension names a study adds besides its grid keys.
VARIANT_DIM, SAMPLE_DIM = "variant", "sample"
#: What every run records: every sample of every channel in float64 (what the metrics read).
FULL_RECORD: dict[str, Any] = {
    "simulation.record_every": 1,
    "simulation.record": [],
    "simulation.record_dtype": "float64",
}


class StudyError(ScenarioError):
    """A study is invalid. The message names the study entry (``grid.plant.mass``, ``random.samples``,
    ``variants.fixed_gain``) and what to change; a scenario error of one point names its key and the
    point."""


@dataclass(frozen=True)
class Distribution:
    """One [random] key: ``kind`` (uniform, normal, log-uniform, choice) and its parameters."""

    kind: str
    low: float | None = None
    high: float | None = None
    mean: float | None = None
    std: float | None = None
    values: tuple[Any, ...] | None = None

    def draw(self, rng: np.random.Generator, n: int) -> list[Any]:
        """``n`` draws, as plain Python values (what a scenario key takes)."""
        if self.kind == "uniform":
            assert self.low is not None and self.high is not None
            return [float(v) for v in rng.uniform(self.low, self.high, n)]
        if self.kind == "log-uniform":
            assert self.low is not None and self.high is not None
            return [float(v) for v in np.exp(rng.uniform(math.log(self.low), math.log(self.high), n))]
        if self.kind == "normal":
            assert self.mean is not None and self.std is not None
            return [float(v) for v in rng.normal(self.mean, self.std, n)]
        assert self.values is not None
        return [self.values[int(i)] for i in rng.integers(0, len(self.values), n)]

    def to_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {"distribution": self.kind}
        for name in DISTRIBUTIONS[self.kind]:
            v = getattr(self, name)
            out[name] = list(v) if isinstance(v, tuple) else v
        return out


@dataclass(frozen=True)
class MetricSettings:
    """How the per-run metrics are measured (all times in s, relative to the run's start unless said).

    - ``window``: the final window over which the ratios, the transmissibility error and the
      divergence test are measured (default 5 s: ``duration - window`` to ``duration``).
    - ``frequency_hz``: where the platform/target ratio of a sine study is taken (default: the
      scenario's ``excitation.frequency_hz``).
    - ``band_hz``: the band of a random study's band-rms ratio and transmissibility error (default:
      the scenario's excitation band).
    - ``tolerance``: the "within 5 % of the target" region of the plots and of the settling time.
    - ``settling_window``: the window of the settling time's ratio (default 1 s; 10 periods at 10 Hz).
    - ``divergence_ratio``: a run diverged if its platform velocity rms over the final window exceeds
      this many times the base velocity rms, or anything recorded is not finite, or
    - ``saturation_limit``: its output is saturated on more than this fraction of the final window's
      samples (a limit cycle against the actuator's range: a k_d loop out of phase margin, which the
      rails keep within about 10 times the base motion).
    - ``functions``: user metrics as ``"module:function"``, each ``f(run) -> number``.
    """

    window: float = 5.0
    frequency_hz: float | None = None
    band_hz: tuple[float, float] | None = None
    tolerance: float = 0.05
    settling_window: float = 1.0
    divergence_ratio: float = 10.0
    saturation_limit: float = 0.5
    functions: tuple[str, ...] = ()


@dataclass(frozen=True)
class RecordSettings:
    """Decimated records kept per run: every ``every``-th control sample of ``channels``."""

    every: int
    channels: tuple[str, ...]


@dataclass(frozen=True)
class Study:
    """A checked study: build it with :meth:`Study.create` or :func:`load_study`."""

    name: str
    scenario: str
    overrides: Mapping[str, Any]
    grid: Mapping[str, tuple[Any, ...]]
    random: Mapping[str, Distribution]
    samples: int
    random_seed: int
    seed: int
    variants: Mapping[str, Mapping[str, Any]]
    metrics: MetricSettings
    records: RecordSettings | None = None
    description: str = ""
    #: The random draws, key -> one value per sample (drawn once, from ``random_seed``).
    draws: Mapping[str, tuple[Any, ...]] = field(default_factory=dict)

    # ---- construction ----
    @classmethod
    def create(
        cls,
        scenario: str | os.PathLike[str] | Scenario = "paper-10hz",
        *,
        overrides: Mapping[str, Any] | None = None,
        grid: Mapping[str, Sequence[Any]] | None = None,
        random: Mapping[str, Any] | None = None,
        variants: Mapping[str, Mapping[str, Any]] | None = None,
        metrics: Mapping[str, Any] | MetricSettings | None = None,
        records: Mapping[str, Any] | RecordSettings | None = None,
        seed: int = 0,
        name: str = "study",
        description: str = "",
        base_dir: Path | None = None,
    ) -> Study:
        """Checks every entry and every point, and returns the study. ``random`` holds the
        distributions by key plus ``samples`` and optionally ``seed``, as the [random] table does.
        Raises :class:`StudyError` naming the entry at fault."""
        if isinstance(scenario, Scenario):
            raise StudyError(
                "study.scenario",
                "give the scenario by name or file path (a study stores it as text), and changes to it as overrides",
            )
        sc_name = os.fspath(scenario)
        if base_dir is not None and not _is_builtin(sc_name) and not Path(sc_name).is_absolute():
            sc_name = str((base_dir / sc_name).resolve())
        seed_v = _integer(seed, "study.seed", 0, 2**63 - 1)
        grid_t = _grid(grid or {})
        random_t, samples, random_seed = _random(dict(random or {}), seed_v)
        both = sorted(set(grid_t) & set(random_t))
        if both:
            raise StudyError(f"random.{both[0]}", "is also swept in [grid]; a key is swept in one of them")
        study = cls(
            name=_text(name, "study.name"),
            description=_text(description, "study.description"),
            scenario=sc_name,
            overrides=dict(_flatten(dict(overrides or {}), "set")),
            grid=grid_t,
            random=random_t,
            samples=samples,
            random_seed=random_seed,
            seed=seed_v,
            variants=_variants(variants or {}),
            metrics=_metric_settings(metrics),
            records=_record_settings(records),
            draws={},
        )
        rng = np.random.default_rng(random_seed)
        draws = {k: tuple(d.draw(rng, samples)) for k, d in random_t.items()}
        object.__setattr__(study, "draws", draws)
        study.check()
        return study

    # ---- shape ----
    @property
    def dims(self) -> tuple[str, ...]:
        """The dimensions of the results, in order."""
        return (
            *((VARIANT_DIM,) if self.variants else ()),
            *self.grid,
            *((SAMPLE_DIM,) if self.random else ()),
        )

    @property
    def coords(self) -> dict[str, list[Any]]:
        """Each dimension's coordinate values."""
        out: dict[str, list[Any]] = {}
        if self.variants:
            out[VARIANT_DIM] = list(self.variants)
        for k, values in self.grid.items():
            out[k] = list(values)
        if self.random:
            out[SAMPLE_DIM] = list(range(self.samples))
        return out

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(v) for v in self.coords.values())

    @property
    def size(self) -> int:
        """The number of runs."""
        return math.prod(self.shape)

    def point(self, index: int) -> dict[str, Any]:
        """The coordinates of run ``index`` (C order over :attr:`dims`)."""
        where = np.unravel_index(index, self.shape)
        return {d: self.coords[d][int(i)] for d, i in zip(self.dims, where, strict=True)}

    def indices(self) -> Iterator[int]:
        return iter(range(self.size))

    # ---- the runs ----
    def base_scenario(self) -> Scenario:
        return load_scenario(self.scenario, self.overrides or None)

    def run_overrides(self, index: int) -> dict[str, Any]:
        """The scenario overrides of run ``index`` on top of the base scenario: the variant's, the grid
        point's, the sample's draws and the derived seed (unless the study sweeps ``simulation.seed``)."""
        point = self.point(index)
        o: dict[str, Any] = {}
        if self.variants:
            o.update({k: v for k, v in self.variants[point[VARIANT_DIM]].items() if k != FIXED_GAIN_ERROR})
        for k in self.grid:
            o[k] = point[k]
        if self.random:
            for k, values in self.draws.items():
                o[k] = values[point[SAMPLE_DIM]]
        if "simulation.seed" not in o and "simulation.seed" not in self.overrides:
            o["simulation.seed"] = run_seed(self.seed, index)
        return o

    def run_scenario(self, index: int, base: Scenario | None = None, channels: Sequence[str] | None = None) -> Scenario:
        """The resolved scenario of run ``index`` (``base``: :meth:`base_scenario`, passed in to save
        reading it again), recording every sample of ``channels`` in float64 (None: of every channel).
        A fixed-gain variant's initial estimates are made from this point's plant."""
        base = self.base_scenario() if base is None else base
        sc = base.with_overrides(self.run_overrides(index))
        if self.variants:
            error = self.variants[self.point(index)[VARIANT_DIM]].get(FIXED_GAIN_ERROR)
            if error is not None:
                true = np.asarray(sc.to_config().true_params(), dtype=np.float64)
                sc = sc.with_overrides(
                    {"controller.adaptation": False, "controller.initial_estimates": [(1.0 + error) * v for v in true]}
                )
        # The metrics read every sample in float64 (a user metric may read any channel).
        return sc.with_overrides({**FULL_RECORD, "simulation.record": list(channels or [])})

    def check(self) -> None:
        """Builds and validates every run's configuration (C++ ``SimulationConfig.validate``), so that
        a bad key or value is refused before anything runs. The error names the key and the point."""
        try:
            base = self.base_scenario()
        except ScenarioError as e:
            raise StudyError(e.key or "study.scenario", f"{e.detail} (the study's base scenario)") from None
        except (ValueError, OSError) as e:
            raise StudyError("study.scenario", str(e)) from None
        shapes: set[tuple[int, int, int]] = set()
        duration = None
        for i in self.indices():
            try:
                sc = self.run_scenario(i, base)
                validate_scenario(sc)
            except ScenarioError as e:
                raise StudyError(e.key, f"{e.detail} (run {i}: {self._where(i)})") from None
            except ValueError as e:
                raise StudyError("", f"{e} (run {i}: {self._where(i)})") from None
            shapes.add((sc.n_dof, sc.n_actuators, sc.n_params))
            duration_i, engage_i = float(sc.get_key("simulation.duration")), float(sc.get_key("simulation.engage_at"))
            if self.metrics.window > duration_i:
                raise StudyError(
                    "metrics.window",
                    f"{self.metrics.window:g} s is longer than the run ({duration_i:g} s; run {i}: {self._where(i)})",
                )
            if 0.0 <= engage_i < duration_i and duration_i - self.metrics.window < engage_i:
                raise StudyError(
                    "metrics.window",
                    f"the final window [{duration_i - self.metrics.window:g}, {duration_i:g}) s starts before the "
                    f"engage at {engage_i:g} s, so it would measure the passive platform; shorten metrics.window "
                    f"or lengthen simulation.duration (run {i}: {self._where(i)})",
                )
            if self.records is not None:
                d = (duration_i, sc.get_key("controller.sample_rate_hz"))
                if duration is not None and d != duration:
                    raise StudyError(
                        "records",
                        "decimated records need the same duration and sample rate in every run; this study "
                        f"sweeps them (run {i}: {self._where(i)})",
                    )
                duration = d
        if len(shapes) > 1:
            raise StudyError(
                "grid",
                "every run of a study must have the same DOF, actuators and parameters (the results are one "
                f"array per metric); these points give {sorted(shapes)}",
            )
        if self.records is not None:
            missing = [c for c in self.records.channels if c not in CHANNELS]
            if missing:
                raise StudyError("records.channels", unknown(missing[0], list(CHANNELS), "channels", noun="channel"))

    def _where(self, index: int) -> str:
        return ", ".join(f"{k} = {v!r}" for k, v in self.point(index).items())

    # ---- identity ----
    def to_dict(self) -> dict[str, Any]:
        """The study as plain data (what a store records, and what ``--resume`` compares)."""
        return {
            "name": self.name,
            "description": self.description,
            "scenario": self.scenario,
            "seed": self.seed,
            "set": dict(self.overrides),
            "grid": {k: list(v) for k, v in self.grid.items()},
            "random": {
                **{k: d.to_dict() for k, d in self.random.items()},
                **({"samples": self.samples, "seed": self.random_seed} if self.random else {}),
            },
            "variants": {k: dict(v) for k, v in self.variants.items()},
            "metrics": {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self.metrics).items()},
            "records": None
            if self.records is None
            else {**asdict(self.records), "channels": list(self.records.channels)},
            "version": str(_core.__version__),
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict(), sort_keys=True, allow_nan=False)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], base_dir: Path | None = None) -> Study:
        """The study of a file's tables (or of :meth:`to_dict`)."""
        unknown_sections = [
            k for k in data if k not in (*SECTIONS, "name", "description", "scenario", "seed", "version")
        ]
        if unknown_sections:
            raise StudyError(unknown_sections[0], unknown(unknown_sections[0], list(SECTIONS), "sections", "section"))
        head = dict(data.get("study", {}))
        for k in ("name", "description", "scenario", "seed"):  # to_dict() keeps them at the top
            if k in data:
                head.setdefault(k, data[k])
        bad = [k for k in head if k not in _STUDY_KEYS]
        if bad:
            raise StudyError(f"study.{bad[0]}", unknown(bad[0], list(_STUDY_KEYS), "keys of [study]"))
        if "scenario" not in head:
            raise StudyError("study.scenario", 'missing: name the base scenario, e.g. scenario = "paper-10hz"')
        random = dict(data.get("random", {}))
        return cls.create(
            head["scenario"],
            overrides=_table(data.get("set", {}), "set"),
            grid=_table(data.get("grid", {}), "grid"),
            random=random,
            variants=_table(data.get("variants", {}), "variants"),
            metrics=_table(data.get("metrics", {}), "metrics"),
            records=data.get("records"),
            seed=head.get("seed", 0),
            name=head.get("name", "study"),
            description=head.get("description", ""),
            base_dir=base_dir,
        )


def load_study(source: str | os.PathLike[str], overrides: Mapping[str, Any] | None = None) -> Study:
    """A study from a TOML file, or a built-in study by name (``robustness``). ``overrides`` are
    added to its [set] table."""
    from . import builtin_studies

    path = Path(source)
    builtin = builtin_studies()
    if str(source) in builtin and not path.exists():
        path = builtin[str(source)]
    elif not path.exists():
        raise StudyError(
            "study",
            f"{source}: no such study file, and not a built-in study (built-in: {', '.join(sorted(builtin))})",
        )
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise StudyError("", f"{path}: not valid TOML: {e}") from None
    if overrides:
        data.setdefault("set", {})
        data["set"] = {**dict(_flatten(data["set"], "set")), **dict(overrides)}
    data.setdefault("study", {}).setdefault("name", path.stem)
    return Study.from_dict(data, base_dir=path.parent)


def run_seed(study_seed: int, index: int) -> int:
    """``simulation.seed`` of run ``index``: from the study seed and the index only (63 bits)."""
    state = np.random.SeedSequence(study_seed, spawn_key=(index,)).generate_state(1, np.uint64)[0]
    return int(state) >> 1


# --------------------------------------------------------------------------- checks
def _is_builtin(name: str) -> bool:
    from ..scenario import builtin_scenarios

    return name in builtin_scenarios()


def _text(v: object, key: str) -> str:
    if not isinstance(v, str):
        raise StudyError(key, f"expected a string, got {describe(v)}")
    return v


def _integer(v: object, key: str, lo: int, hi: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not lo <= int(v) <= hi:
        raise StudyError(key, f"expected an integer in [{lo}, {hi}], got {describe(v)}")
    return int(v)


def _number(v: object, key: str, positive: bool = False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or not math.isfinite(float(v)):
        raise StudyError(key, f"expected a finite number, got {describe(v)}")
    if positive and float(v) <= 0:
        raise StudyError(key, f"expected a number > 0, got {v!r}")
    return float(v)


def _flatten(
    table: Mapping[str, Any], where: str, leaf: Callable[[Any], bool] | None = None
) -> Iterator[tuple[str, Any]]:
    """Dotted keys of a TOML table whose keys were written ``plant.mass = ...`` (nested tables) or
    ``"plant.mass" = ...``: ``(section.key, value)``. ``leaf(v)``: a table that is a value."""
    if not isinstance(table, Mapping):
        raise StudyError(where, f"expected a table, got {describe(table)}")
    for k, v in table.items():
        if isinstance(v, Mapping) and not (leaf is not None and leaf(v)):
            for kk, vv in _flatten(v, f"{where}.{k}", leaf):
                yield f"{k}.{kk}", vv
        else:
            yield str(k), v


def _table(v: object, where: str) -> dict[str, Any]:
    if not isinstance(v, Mapping):
        raise StudyError(where, f"expected a table, got {describe(v)}")
    return dict(v)


def _grid(grid: Mapping[str, Any]) -> dict[str, tuple[Any, ...]]:
    out: dict[str, tuple[Any, ...]] = {}
    for k, values in _flatten(grid, "grid"):
        if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) and not isinstance(values, np.ndarray):
            raise StudyError(f"grid.{k}", f"expected a list of values, got {describe(values)}")
        vals = tuple(v.item() if isinstance(v, np.generic) else v for v in values)
        if not vals:
            raise StudyError(f"grid.{k}", "is empty; give at least one value")
        if len(set(map(repr, vals))) != len(vals):
            raise StudyError(f"grid.{k}", f"has a value twice: {list(vals)!r}")
        if k in (VARIANT_DIM, SAMPLE_DIM):
            raise StudyError(f"grid.{k}", f"'{k}' is a dimension of its own; sweep scenario keys")
        out[k] = vals
    return out


def _is_distribution(v: Any) -> bool:
    return isinstance(v, Mapping) and "distribution" in v


def _random(table: dict[str, Any], study_seed: int) -> tuple[dict[str, Distribution], int, int]:
    samples = table.pop("samples", None)
    seed = table.pop("seed", study_seed)
    dists: dict[str, Distribution] = {}
    for k, spec in _flatten(table, "random", _is_distribution):
        key = f"random.{k}"
        if not _is_distribution(spec):
            raise StudyError(
                key,
                f'expected a distribution table such as {{ distribution = "uniform", low = 0, high = 1 }}, got '
                f"{describe(spec)}",
            )
        kind = spec["distribution"]
        if kind not in DISTRIBUTIONS:
            raise StudyError(
                f"{key}.distribution", unknown(str(kind), list(DISTRIBUTIONS), "distributions", "distribution")
            )
        params = {p: spec[p] for p in spec if p != "distribution"}
        want = DISTRIBUTIONS[kind]
        extra = [p for p in params if p not in want]
        if extra:
            raise StudyError(f"{key}.{extra[0]}", f"is not a parameter of '{kind}'; it takes {', '.join(want)}")
        lacking = [p for p in want if p not in params]
        if lacking:
            raise StudyError(f"{key}.{lacking[0]}", f"missing: '{kind}' takes {', '.join(want)}")
        if kind == "choice":
            values = params["values"]
            if isinstance(values, (str, bytes)) or not isinstance(values, Sequence) or not values:
                raise StudyError(f"{key}.values", f"expected a non-empty list of values, got {describe(values)}")
            dists[k] = Distribution(kind, values=tuple(values))
        elif kind == "normal":
            dists[k] = Distribution(
                kind, mean=_number(params["mean"], f"{key}.mean"), std=_number(params["std"], f"{key}.std", True)
            )
        else:
            lo, hi = _number(params["low"], f"{key}.low"), _number(params["high"], f"{key}.high")
            if not lo < hi:
                raise StudyError(f"{key}.high", f"must be above low ({lo!r}), got {hi!r}")
            if kind == "log-uniform" and lo <= 0:
                raise StudyError(f"{key}.low", f"a log-uniform distribution needs low > 0, got {lo!r}")
            dists[k] = Distribution(kind, low=lo, high=hi)
    if dists and samples is None:
        raise StudyError("random.samples", "missing: say how many draws, e.g. samples = 100")
    if not dists and samples is not None:
        raise StudyError("random.samples", "is set but [random] names no key to draw")
    n = _integer(samples, "random.samples", 1, 10**7) if dists else 0
    return dists, n, _integer(seed, "random.seed", 0, 2**63 - 1)


def _variants(variants: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    out: dict[str, dict[str, Any]] = {}
    for name, table in variants.items():
        if not isinstance(table, Mapping):
            raise StudyError(f"variants.{name}", f"expected a table of scenario overrides, got {describe(table)}")
        o = dict(_flatten(table, f"variants.{name}"))
        if FIXED_GAIN_ERROR in o:
            err = _number(o[FIXED_GAIN_ERROR], f"variants.{name}.{FIXED_GAIN_ERROR}")
            if err <= -1.0:
                raise StudyError(f"variants.{name}.{FIXED_GAIN_ERROR}", f"must be > -1 (a fraction), got {err!r}")
            o[FIXED_GAIN_ERROR] = err
        out[str(name)] = o
    return out


def _metric_settings(m: Mapping[str, Any] | MetricSettings | None) -> MetricSettings:
    if m is None:
        return MetricSettings()
    if isinstance(m, MetricSettings):
        return m
    names = [f.name for f in fields(MetricSettings)]
    bad = [k for k in m if k not in names]
    if bad:
        raise StudyError(f"metrics.{bad[0]}", unknown(bad[0], names, "metric settings", "setting"))
    kw: dict[str, Any] = {}
    for k, v in m.items():
        key = f"metrics.{k}"
        if k == "functions":
            if isinstance(v, str) or not isinstance(v, Sequence) or not all(isinstance(s, str) and ":" in s for s in v):
                raise StudyError(key, f'expected a list of "module:function" strings, got {describe(v)}')
            kw[k] = tuple(v)
        elif k == "band_hz":
            if isinstance(v, str) or not isinstance(v, Sequence) or len(v) != 2:
                raise StudyError(key, f"expected [low, high] in Hz, got {describe(v)}")
            lo, hi = _number(v[0], key, True), _number(v[1], key, True)
            if not lo < hi:
                raise StudyError(key, f"expected low < high, got {list(v)!r}")
            kw[k] = (lo, hi)
        elif k == "frequency_hz":
            kw[k] = None if v is None else _number(v, key, True)
        else:
            kw[k] = _number(v, key, True)
            if k in ("saturation_limit", "tolerance") and kw[k] >= 1.0:
                raise StudyError(key, f"is a fraction: expected a number in (0, 1), got {v!r}")
    return MetricSettings(**kw)


def _record_settings(r: Mapping[str, Any] | RecordSettings | None) -> RecordSettings | None:
    if r is None or isinstance(r, RecordSettings):
        return r
    if not isinstance(r, Mapping):
        raise StudyError("records", f"expected a table with every and channels, got {describe(r)}")
    bad = [k for k in r if k not in ("every", "channels")]
    if bad:
        raise StudyError(f"records.{bad[0]}", "unknown; [records] takes every and channels")
    every = _integer(r.get("every", 100), "records.every", 1, 10**9)
    channels = r.get("channels", ["platform_velocity", "target_velocity"])
    if isinstance(channels, str) or not isinstance(channels, Sequence) or not all(isinstance(c, str) for c in channels):
        raise StudyError("records.channels", f"expected a list of channel names, got {describe(channels)}")
    return RecordSettings(every, tuple(c for c in channels if c != "t"))
