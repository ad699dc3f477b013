"""Property test of issue 8: random extreme values, sizes and strings at every `--set` key and every
bound constructor. The outcome is always a result or a one-line error naming the key; never a
signal, a hang or a traceback.

The inputs are thrown by tests/python/hostile_inputs.py in a child process, so that a crash is seen
as the child's signal (with the input that caused it, from the child's last "try" line) and a hang
as the child's timeout.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

SCRIPT = Path(__file__).with_name("hostile_inputs.py")
SEEDS = [int(s) for s in os.environ.get("SKYREACH_HOSTILE_SEEDS", "1,2").split(",")]
EXAMPLES = int(os.environ.get("SKYREACH_HOSTILE_EXAMPLES", "4"))
TIMEOUT_S = 600  # the default run takes ~30-60 s on a loaded 2-core machine


# Keys whose values are judged together: an error may name either one. A plant given by matrices
# needs all three; a damping ratio moves the pole of its own section; eq. (17) is a condition on the
# target and the geophone together, and its message says which corner to move; ranges name their
# upper end.
_PLANT = ("plant.M", "plant.C", "plant.K")
_EQ17 = ("controller.corrected_frequency_hz", "controller.geophone_frequency_hz")
COUPLED: dict[str, tuple[str, ...]] = {
    **{k: _PLANT for k in _PLANT},
    "sensors.geophone_damping": ("sensors.geophone_frequency_hz",),
    "sensors.anti_aliasing_damping": ("sensors.anti_aliasing_hz",),
    "sensors.base_sensor_damping": ("sensors.base_sensor_bandwidth_hz",),
    "controller.target_frequency_hz": _EQ17,
    "controller.target_damping": _EQ17,
    "controller.corrected_damping": _EQ17,
    "controller.geophone_damping": _EQ17,
    "controller.geophone_correction": _EQ17,
    "controller.output_min": ("controller.output_max",),
    "excitation.ambient_low_hz": ("excitation.ambient_high_hz",),
    "excitation.band_low_hz": ("excitation.band_high_hz",),
    # The disconnected-geophone test needs its two thresholds once its window is on.
    "controller.disconnect_samples": ("controller.disconnect_geophone_range", "controller.disconnect_gap_range"),
}


@pytest.mark.parametrize("seed", SEEDS)
def test_every_key_and_constructor_survives_hostile_input(seed: int, tmp_path: Path) -> None:
    try:
        # TMPDIR: records that go to disk stay under this test's folder, even if the child crashes.
        child = subprocess.run(
            [sys.executable, str(SCRIPT), str(seed), str(EXAMPLES)],
            capture_output=True,
            text=True,
            timeout=TIMEOUT_S,
            check=False,
            env={**os.environ, "TMPDIR": str(tmp_path)},
        )
    except subprocess.TimeoutExpired as e:
        last = (e.stderr or b"").decode(errors="replace").strip().splitlines()[-1:] if e.stderr else []
        pytest.fail(f"hung for {TIMEOUT_S} s; last input: {last}")
    tried = [line for line in child.stderr.splitlines() if line.startswith("try ")]
    assert child.returncode == 0, (
        f"exit {child.returncode} (a negative value is a signal) on: {tried[-1:]}\n{child.stderr[-3000:]}"
    )
    outcomes = json.loads(child.stdout.strip().splitlines()[-1])["outcomes"]
    assert len(outcomes) == len(tried) > 0

    keyed = [o for o in outcomes if "status" in o]
    assert keyed, "no scenario key was tried"
    for o in keyed:
        err = o["stderr"].strip()
        if o["status"] == 0:
            continue
        if o["status"] == 130:  # a valid run longer than the harness's deadline, stopped as by Ctrl-C
            assert re.fullmatch(r"skyreach: interrupted after \d+ of \d+ samples \(.*", err), o
            continue
        assert o["status"] == 2, o
        assert "Traceback" not in err and err.count("\n") == 0, o
        assert err.startswith("skyreach: error: "), o
        # The error names the key that was set: as its field, or in its text ("... more than the
        # 1e-06 GB memory limit (simulation.memory_limit_gb) ..."), or as the documented partner of
        # a coupled pair. A file error names the file.
        field, _, message = err[len("skyreach: error: ") :].partition(": ")
        target = o["target"]
        assert (
            field == target
            or field.startswith(target + "[")
            or target in message
            or field in COUPLED.get(target, ())
            or (field == "simulation.substeps" and "use substeps >=" in message)
            or "recorded" in target
        ), o

    built = [o for o in outcomes if "outcome" in o]
    assert {o["target"] for o in built} >= {"Controller", "ModelReferenceController", "Filter"}
    for o in built:
        if o["outcome"] == "ValueError":
            # A refused configuration names its field: "<field>: <what is wrong>".
            field, sep, what = o["message"].partition(": ")
            assert sep and field and " " not in field and what, o
