"""Studies: grid and Monte Carlo sweeps of scenario keys, run on Dask, with xarray/zarr results.

>>> import skyreach
>>> ds = skyreach.sweep("paper-10hz", grid={"plant.mass": [0.5, 1, 2], "sensors.delay_samples": [0, 2]},
...                     overrides={"simulation.duration": 15.0})             # doctest: +SKIP
>>> ds["ratio"].sel(dof=0).to_pandas()                                       # doctest: +SKIP

A study is data (:class:`Study`, from a TOML file by :func:`load_study`; the format is in
:mod:`.spec`); :func:`run_study` runs it (a local Dask cluster by default, or any dask.distributed
cluster), writing a zarr store as runs finish, resumable; :mod:`.metrics` is what each run reports;
:mod:`.plot` draws the maps; :mod:`.robustness` is the built-in robustness study and its report.
Needs the ``sweep`` extra: ``pip install "skyreach[sweep]"`` (dask.distributed, xarray, zarr, tqdm).
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from ..simulation import Run
from .spec import DISTRIBUTIONS, Distribution, MetricSettings, RecordSettings, Study, StudyError, load_study, run_seed

__all__ = [
    "DISTRIBUTIONS",
    "Distribution",
    "MetricSettings",
    "RecordSettings",
    "Study",
    "StudyError",
    "builtin_studies",
    "load_study",
    "open_results",
    "run_seed",
    "run_study",
    "sweep",
]

_BUILTIN = Path(__file__).with_name("builtin")


def builtin_studies() -> dict[str, Path]:
    """The built-in studies: name -> its TOML file."""
    return {p.stem: p for p in sorted(_BUILTIN.glob("*.toml"))}


def sweep(
    scenario: str | os.PathLike[str] = "paper-10hz",
    grid: Mapping[str, Sequence[Any]] | None = None,
    random: Mapping[str, Any] | None = None,
    metrics: Mapping[str, Callable[[Run], Any]] | None = None,
    client: Any = None,
    *,
    overrides: Mapping[str, Any] | None = None,
    variants: Mapping[str, Mapping[str, Any]] | None = None,
    settings: Mapping[str, Any] | MetricSettings | None = None,
    records: Mapping[str, Any] | None = None,
    seed: int = 0,
    name: str = "study",
    store: str | os.PathLike[str] | None = None,
    resume: bool = False,
    scheduler: str | None = None,
    workers: int | None = None,
    progress: bool = False,
    retry_failed: bool = False,
) -> Any:
    """Runs a study and returns its ``xarray.Dataset``: one data variable per metric
    (:data:`skyreach.studies.metrics.METRICS` and the user ``metrics``), dimensions ``variant`` (with
    ``variants``), the grid keys, ``sample`` (with ``random``), then ``dof`` / ``actuator`` /
    ``parameter`` / ``status`` where a metric has them; ``run_state`` and ``error`` say which runs
    failed and why.

    ``grid``: ``{key: [values]}``, a full factorial. ``random``: ``{key: {"distribution": ...},
    "samples": N, "seed": S}``. ``variants``: named override sets compared on every point (an entry
    ``fixed_gain_error`` makes the fixed-gain baseline from each point's true parameters).
    ``settings``: :class:`MetricSettings` fields. ``records``: ``{"every": m, "channels": [...]}``
    keeps decimated records. Every key and value is checked before anything runs (a
    :class:`StudyError` names it). ``client``/``scheduler``/``workers``, ``store``/``resume``/
    ``retry_failed`` and ``progress`` as for :func:`run_study`.
    """
    study = Study.create(
        scenario,
        overrides=overrides,
        grid=grid,
        random=random,
        variants=variants,
        metrics=settings,
        records=records,
        seed=seed,
        name=name,
    )
    return run_study(
        study,
        store=store,
        resume=resume,
        client=client,
        scheduler=scheduler,
        workers=workers,
        metrics=metrics,
        progress=progress,
        retry_failed=retry_failed,
    )


def run_study(study: Study, **kwargs: Any) -> Any:
    """Runs a :class:`Study`: see :func:`skyreach.studies.execute.run_study`."""
    from .execute import run_study as _run

    return _run(study, **kwargs)


def open_results(store: str | os.PathLike[str]) -> Any:
    """A study's results from its zarr store: see :func:`skyreach.studies.execute.open_results`."""
    from .execute import open_results as _open

    return _open(store)
