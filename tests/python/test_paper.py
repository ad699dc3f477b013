"""``skyreach paper --quick``: what issue 3 says must be shown, checked on the quick run's numbers."""

from __future__ import annotations

import ast
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import skyreach
from skyreach.cli import main
from skyreach.paper import (
    COMPACT_RECORD_DTYPE,
    COMPACT_RECORD_EVERY,
    EXPERIMENTS,
    LITERALS,
    PaperSettings,
    compare_results,
    comparison_markdown,
    experiment_overrides,
    lookup,
)
from skyreach.scenario import load_scenario
from skyreach.simulation import Run

# An earlier report.json for --compare: two of the quick run's numbers, one changed, and one the new
# run does not have.
OLD_REPORT = {"sine": {"sine": {"sigma_at_engage": 0.0, "ratio_to_target": 2.0}}, "gone": 1.5}


@pytest.fixture(scope="module")
def paper(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    out = tmp_path_factory.mktemp("paper")
    old = out / "old.json"
    old.write_text(json.dumps(OLD_REPORT), encoding="utf-8")
    assert main(["paper", "--quick", "--out", str(out), "--compare", str(old)]) == 0
    return out, json.loads((out / "report.json").read_text(encoding="utf-8"))


def test_control_off_amplifies_and_engaged_reaches_skyhook(paper: tuple[Path, dict[str, Any]]) -> None:
    sine = paper[1]["sine"]["sine"]
    assert sine["passive_ratio_to_base"] > 2.5  # the 12 Hz resonance amplifies the 10 Hz base motion (~3x)
    assert sine["ratio_to_target"] == pytest.approx(1.0, abs=0.05)
    assert sine["sigma_at_engage"] == 0.0
    # The passive baseline, never engaged, keeps amplifying.
    assert paper[1]["sine"]["sine_passive"]["ratio_to_base"] > 2.5


def test_smaller_p_settles_more_slowly(paper: tuple[Path, dict[str, Any]]) -> None:
    fast = paper[1]["sine"]["sine"]["settling"]
    slow = paper[1]["sine"]["sine_small_p"]["settling"]
    assert fast["settled"]
    # P / 10 settles later; if it has not settled by the end of its run, later than the run.
    slow_time = slow["settling_time"] if slow["settled"] else slow["observed_for"]
    # "Measurably": at least two settling windows later, and half as long again.
    assert slow_time > fast["settling_time"] + 2 * paper[1]["settings"]["settling_window"]
    assert slow_time > 1.5 * fast["settling_time"]


def test_friction_term_reduces_tracking_error(paper: tuple[Path, dict[str, Any]]) -> None:
    with_f = paper[1]["sine"]["sine"]["tracking_error"]
    without = paper[1]["sine"]["sine_no_friction"]["tracking_error"]
    assert with_f < 0.9 * without


def test_persistent_excitation(paper: tuple[Path, dict[str, Any]]) -> None:
    pe = paper[1]["persistent_excitation"]
    for w in range(len(pe["sine"]["t_first"])):
        assert pe["sine"]["dominance"][w] > 1e3  # one dominant singular value (the paper: 2.0 vs 8.6e-8)
        # Nearly collinear k and m columns: at 10 Hz the mass signal -K-bar s/(s + C-bar) d leads d by
        # atan(C-bar / w) = 9.5 deg; the paper's own Gram gives 10 deg.
        assert pe["sine"]["stiffness_mass_angle_deg"][w] < 12.0
    # Broadband (0.3-20 Hz) base motion parts them: 33 deg expected from the spectra, over 2-s windows
    # that hold little of the lowest frequencies, so the mean of the windows is compared.
    # Unit-free: the 10 Hz Gram of unit-norm columns is far worse conditioned than the broadband one
    # (noise and the friction pulses keep the former far from the ~5e14 of a pure 10 Hz record).
    assert min(pe["sine"]["correlation_condition_number"]) > 10.0 * max(pe["broadband"]["correlation_condition_number"])
    sine_angle = pe["sine"]["mean_stiffness_mass_angle_deg"]
    broadband_angle = pe["broadband"]["mean_stiffness_mass_angle_deg"]
    assert broadband_angle > 2.0 * sine_angle


def test_transmissibility_within_2db_of_the_manifold(paper: tuple[Path, dict[str, Any]]) -> None:
    r = paper[1]["random"]["random"]
    assert r["max_abs_deviation_db_manifold"] < 2.0


def test_model_reference_baseline(paper: tuple[Path, dict[str, Any]]) -> None:
    sine, rnd = paper[1]["sine"], paper[1]["random"]
    # The realistic base sensor makes the model-reference controller measurably worse...
    ideal, realistic = sine["sine_mrac_ideal"]["tracking_error"], sine["sine_mrac_realistic"]["tracking_error"]
    assert realistic > 2.0 * ideal
    assert rnd["random_mrac_realistic"]["tracking_error"] > 1.5 * rnd["random_mrac_ideal"]["tracking_error"]
    # ... while model-reaching, which never reads it, is not worse at all.
    assert sine["sine_realistic_base"]["ratio_to_target"] == sine["sine"]["ratio_to_target"]
    assert sine["sine_realistic_base"]["tracking_error"] == sine["sine"]["tracking_error"]


def test_every_figure_written_and_nonempty(paper: tuple[Path, dict[str, Any]]) -> None:
    out, res = paper
    expected = {
        "fig2",
        "fig4",
        "fig5",
        "fig6",
        "fig7",
        "fig8",
        "fig9",
        "fig10",
        "fig11",
        "baselines_sine",
        "baselines_transmissibility",
    }
    assert set(res["figures"]) == expected
    for name in res["figures"].values():
        data = (out / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000, name
    report = (out / "report.md").read_text(encoding="utf-8")
    for name in res["figures"].values():
        assert f"({name})" in report
    for key, path in res["runs"].items():
        assert (out / path).stat().st_size > 0, key


def test_report_json_holds_every_number_the_report_quotes(paper: tuple[Path, dict[str, Any]]) -> None:
    out, res = paper
    report = (out / "report.md").read_text(encoding="utf-8")
    # Every quoted number is the JSON value at its path, formatted as recorded.
    assert res["quoted"]
    for spec, text in res["quoted"].items():
        path, fmt, scale = spec.split("|")
        value = lookup(res, path)
        if value is None:
            assert text == "n/a"
        elif isinstance(value, bool):
            assert text == ("yes" if value else "no")
        elif isinstance(value, str):
            assert text == value
        else:
            assert text == format(float(value) * float(scale), fmt), spec
    # And the report has no other number: remove the quoted texts and the names with digits.
    rest = report
    for literal in sorted(LITERALS, key=len, reverse=True):
        rest = rest.replace(literal, " ")
    for text in sorted(set(res["quoted"].values()), key=len, reverse=True):
        rest = rest.replace(text, " ")
    stray = re.findall(r"[^\n]{0,30}\d[^\n]{0,30}", rest)
    assert not stray, stray[:10]


def test_runs_are_stored_compact_and_rerun_exactly(paper: tuple[Path, dict[str, Any]]) -> None:
    out, res = paper
    storage = res["runs_storage"]
    assert storage["record_every"] == COMPACT_RECORD_EVERY == 10 and storage["record_dtype"] == "float32"
    assert storage["bytes"] == sum((out / p).stat().st_size for p in res["runs"].values())
    stored = Run.load(out / res["runs"]["sine"])
    assert stored.record_every == 10 and stored["platform_velocity"].dtype == np.float32
    assert stored["t"].dtype == np.float64 and "sigma" in stored.channels and not stored.interrupted
    # The stored configuration records exactly the stored arrays ...
    again = skyreach.simulate(out / res["runs"]["sine"])
    for name in stored.channels:
        assert np.array_equal(again[name], stored[name]), name
    # ... and, set back to every sample in float64, gives the run the report was computed from.
    full = skyreach.simulate(
        stored.scenario.with_overrides({"simulation.record_every": 1, "simulation.record_dtype": "float64"})
    )
    assert full.rows == full.samples == stored.samples
    assert np.array_equal(full["platform_velocity"][::10].astype(np.float32), stored["platform_velocity"])


def test_the_full_paper_run_stores_at_most_100_mb() -> None:
    # The records' bytes of every experiment at the full (not --quick) durations, stored compact;
    # the .npz adds a few hundred bytes per array.
    s = PaperSettings.of(False)
    total = 0.0
    for exp in EXPERIMENTS:
        cfg = load_scenario(
            exp.scenario,
            {
                **experiment_overrides(exp, s),
                "simulation.record_every": COMPACT_RECORD_EVERY,
                "simulation.record_dtype": COMPACT_RECORD_DTYPE,
            },
        ).to_config()
        total += cfg.record_bytes(cfg.samples)
    assert total < 0.95 * 100e6, f"{total / 1e6:.1f} MB"


def test_compare_prints_every_number_beside_its_old_value(paper: tuple[Path, dict[str, Any]]) -> None:
    out, res = paper
    table = (out / "comparison.md").read_text(encoding="utf-8")
    new = res["sine"]["sine"]["ratio_to_target"]
    rows = {line.split(" | ")[0].lstrip("| "): line for line in table.splitlines() if line.startswith("| ")}
    assert rows["sine.sine.sigma_at_engage"] == "| sine.sine.sigma_at_engage | 0.0 | 0.0 | 0 |"
    assert (
        rows["sine.sine.ratio_to_target"]
        == f"| sine.sine.ratio_to_target | 2.0 | {new!r} | {abs(new - 2.0) / 2.0:.3g} |"
    )
    assert rows["gone"] == "| gone | 1.5 | (absent) | — |"
    assert rows["sine.sine.passive_ratio_to_base"].endswith(
        " | (absent) | " + repr(res["sine"]["sine"]["passive_ratio_to_base"]) + " | — |"
    )
    assert "Beyond 1e-09 relative: 1: sine.sine.ratio_to_target" in table
    # Every number of report.json has its row; the quoted texts and file names are not numbers.
    assert sum(1 for p in rows if p.startswith("quoted") or p.startswith("figures")) == 0
    assert len(rows) > 500


def test_relative_differences() -> None:
    old = {"a": 1.0, "b": [0.0, 2.0], "c": True, "d": None, "e": 3.0, "timing": {"total_wall_time": 10.0}}
    new = {"a": 1.0 + 1e-12, "b": [1e-300, 2.0], "c": False, "d": None, "timing": {"total_wall_time": 20.0}}
    rel = {d.path: d.relative for d in compare_results(old, new)}
    assert rel["a"] == pytest.approx(1e-12, rel=1e-3)
    assert rel["b.0"] == math.inf and rel["b.1"] == 0.0 and rel["c"] == math.inf and rel["d"] == 0.0
    assert rel["e"] is None and rel["timing.total_wall_time"] == 1.0
    text = comparison_markdown(compare_results(old, new), "old", "new")
    # Wall times differ from machine to machine: not counted as measured differences.
    assert "Worst relative difference: inf (b.0)" in text and "Beyond 1e-09 relative: 2: b.0, c." in text
    assert "| timing.total_wall_time | 10.0 | 20.0 | 1 (wall time) |" in text


# The modules of skyreach.paper in import order: each may import only from those before it.
PAPER_MODULES = ("settings", "experiments", "metrics", "figures", "report", "compare", "__init__")


def test_paper_modules_import_one_way() -> None:
    package = Path(skyreach.__file__).parent / "paper"
    assert sorted(p.stem for p in package.glob("*.py")) == sorted(PAPER_MODULES)
    for rank, name in enumerate(PAPER_MODULES):
        tree = ast.parse((package / f"{name}.py").read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1 and node.module:
                assert PAPER_MODULES.index(node.module) < rank, f"{name} imports .{node.module}"
        for fn in (n for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))):
            inner = [n for n in ast.walk(fn) if isinstance(n, (ast.Import, ast.ImportFrom))]
            # Only matplotlib is imported where it is used, to keep `import skyreach` light.
            assert all(isinstance(n, ast.Import) and n.names[0].name.startswith("matplotlib") for n in inner), (
                f"{name}.{fn.name} imports inside a function"
            )
