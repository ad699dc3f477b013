"""Snapshots, warm start and their files (issue 10 item 2; docs/guides/snapshots.md).

- The one list of configuration fields (config_fields.hpp) covers every ControllerConfig field the
  bindings and the scenarios know, and each field's hash responds to that field alone.
- A controller restored from a state file continues bit for bit (both laws, robust options on).
- Estimates files round-trip exactly, and engaging from loaded estimates is bumpless.
- Loading into another configuration names the field; bad, corrupt and wrong-version files name the
  file and what is wrong, and leave the controller unchanged.
"""

from __future__ import annotations

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest

import skyreach
from skyreach import _core, scenario
from skyreach._files import FileError
from skyreach.state_files import ConfigMismatchError, load_estimates, load_state, save_estimates, save_state

FS = 10000.0


def robust_config(n: int = 1) -> _core.ControllerConfig:
    """The paper's settings with the robust options and the sensor-fault detectors on."""
    c = _core.ControllerConfig.paper(n)
    half = 1e-3 * np.sqrt(np.diag(c.P))
    c.projection = "box"
    c.projection_min = -half
    c.projection_max = half
    c.nominal_estimates = np.zeros(len(half))
    c.dead_zone = 1e-8
    c.leakage = "sigma"
    c.leakage_rate = 0.05
    c.friction_boundary_layer = 1e-5
    c.fault_output = "hold_last"
    c.frozen_samples = 50
    c.max_geophone_slew = np.full(n, 5.0)
    return c


def tracking(law: _core.ControllerConfig) -> _core.ModelReferenceConfig:
    return _core.ModelReferenceConfig(law)


def stream(n: int, start: int, count: int, seed: int = 5) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """10 Hz base motion through the gap sensor and geophone, noise, one NaN and one spike."""
    rng = np.random.default_rng(seed + start)
    k = np.arange(start, start + count)[:, None]
    ph = 0.4 * np.arange(n)[None, :]
    w, t = 2 * np.pi * 10.0, k / FS
    d = -5e-6 * np.sin(w * t + ph) + 2e-8 * rng.standard_normal((count, n))
    g = 4e-6 * np.cos(w * t + ph) + 3e-8 * rng.standard_normal((count, n))
    v0 = 5e-6 * w * np.cos(w * t + ph)
    d[count // 3, 0] = np.nan
    g[count // 2, n - 1] = 1e-3
    return d, g, v0


def run(ctl, d, g, v0, engage_at: int = -1) -> dict:
    if isinstance(ctl, _core.ModelReferenceController):
        return ctl.process(d, g, v0, engage_at)
    return ctl.process(d, g, engage_at)


def make(cfg):
    return _core.ModelReferenceController(cfg) if isinstance(cfg, _core.ModelReferenceConfig) else _core.Controller(cfg)


# ---- the field list -------------------------------------------------------------------------------


def _properties(cls: type) -> set[str]:
    return {n for n in dir(cls) if not n.startswith("_") and isinstance(getattr(cls, n), property)}


def test_field_list_covers_every_config_field() -> None:
    names = _core.config_field_names()
    assert len(names) == len(set(names))
    assert set(names) == _properties(_core.ControllerConfig)
    scenario_keys = {k.name for k in scenario.SCHEMA if k.section == "controller"}
    # law, precision: which controller the simulator builds; tracking_bandwidth_hz: the model-reference one's own.
    assert set(names) == scenario_keys - {"law", "precision", "tracking_bandwidth_hz"}
    mr = _core.config_fingerprint(_core.ModelReferenceConfig())
    assert list(mr) == [f"law.{n}" for n in names] + ["tracking_bandwidth_hz"]
    assert _properties(_core.ModelReferenceConfig) == {"law", "tracking_bandwidth_hz"}
    assert list(_core.config_fingerprint(_core.ControllerConfig())) == names


_OTHER_CHOICE = {"diagonal": "symmetric", "hold_last": "zero", "box": "ellipsoid", "sigma": "e"}


def _perturbed(value):
    if isinstance(value, bool):
        return not value
    if isinstance(value, int):
        return value + 1
    if isinstance(value, float):
        return value * 1.5 + 1.0
    if isinstance(value, str):
        return _OTHER_CHOICE[value]
    a = np.asarray(value, dtype=float)
    if a.size == 0:
        return np.ones(1)
    out = a.copy()
    out.flat[0] = out.flat[0] - 1.0 if np.isfinite(out.flat[0]) else 0.0
    return out


@pytest.mark.parametrize("name", _core.config_field_names())
def test_each_field_hash_responds_to_that_field_only(name: str) -> None:
    c = robust_config(2)
    before = _core.config_fingerprint(c)
    setattr(c, name, _perturbed(getattr(c, name)))
    after = _core.config_fingerprint(c)
    assert [k for k in before if before[k] != after[k]] == [name]


# ---- bit-exact continuation through a file --------------------------------------------------------


@pytest.mark.parametrize(
    "law,n", [("model_reaching", 1), ("model_reaching", 3), ("model_reference", 1), ("model_reference", 2)]
)
def test_restore_from_a_state_file_continues_bit_for_bit(tmp_path: Path, law: str, n: int) -> None:
    cfg = robust_config(n) if law == "model_reaching" else tracking(robust_config(n))
    a, b, fresh = make(cfg), make(cfg), make(cfg)
    run(a, *stream(n, 0, 12000), engage_at=1000)
    path = save_state(tmp_path / "state.json", a, cfg)
    assert json.loads(path.read_text())["law"] == law
    load_state(path, b)
    assert b.snapshot() == a.snapshot()
    fresh.engage()
    later = stream(n, 12000, 9000)
    ra, rb, rf = run(a, *later), run(b, *later), run(fresh, *later)
    for key in ra:
        assert np.array_equal(ra[key], rb[key]), key
    assert (ra["status"] != _core.StepStatus.OK.value).sum() >= 2  # the fault paths were crossed
    assert not np.array_equal(ra["control"], rf["control"])  # an unrestored controller differs
    assert np.abs(ra["params"][-1]).max() > 0.0
    assert b.snapshot() == a.snapshot()


def test_snapshot_bytes_api(tmp_path: Path) -> None:
    cfg = robust_config()
    a, b = make(cfg), make(cfg)
    run(a, *stream(1, 0, 3000), engage_at=100)
    blob = a.snapshot()
    b.restore(np.frombuffer(blob, dtype=np.uint8))  # a numpy uint8 array works as bytes do
    assert b.snapshot() == blob
    b.restore(bytearray(blob))
    with pytest.raises(ValueError, match="truncated"):
        b.restore(blob[:-1])
    with pytest.raises(ValueError, match="trailing bytes"):
        b.restore(blob + b"\0")
    with pytest.raises(ValueError, match="shorter than a snapshot's header"):
        b.restore(b"\0" * 10)
    bad = bytearray(blob)
    bad[0] ^= 0xFF
    with pytest.raises(ValueError, match="^restore\\(\\): magic: not a skyreach snapshot"):
        b.restore(bad)
    bad = bytearray(blob)
    bad[-3] ^= 0x01
    with pytest.raises(ValueError, match="checksum"):
        b.restore(bad)
    with pytest.raises(ValueError, match="contiguous 1-D uint8"):
        b.restore(np.zeros(4, dtype=np.float64))
    assert b.snapshot() == blob  # every refusal left it as it was


# ---- estimates and the bumpless engage ------------------------------------------------------------


def test_estimates_file_round_trips_exactly_and_is_readable(tmp_path: Path) -> None:
    cfg = robust_config()
    a = make(cfg)
    run(a, *stream(1, 0, 20000), engage_at=0)
    path = save_estimates(tmp_path / "estimates.json", a, cfg)
    data = json.loads(path.read_text(encoding="utf-8"))
    assert data["format"] == "skyreach-estimates" and data["version"] == 1
    assert data["param_names"] == ["k", "c", "m", "f"]
    assert data["config"]["dead_zone"] == 1e-8 and data["config"]["projection"] == "box"
    assert data["config"]["output_max"] == [10.0]
    b = make(cfg)
    got = load_estimates(path, b)
    assert np.array_equal(got, a.estimates) and np.array_equal(b.estimates, a.estimates)
    assert list(tmp_path.iterdir()) == [path]  # written atomically: no temporary left behind


@pytest.mark.parametrize("law", ["model_reaching", "model_reference"])
def test_engaging_from_loaded_estimates_is_bumpless(tmp_path: Path, law: str) -> None:
    cfg = robust_config() if law == "model_reaching" else tracking(robust_config())
    learner = make(cfg)
    run(learner, *stream(1, 0, 20000), engage_at=0)
    path = save_estimates(tmp_path / "a.json", learner, cfg)
    warm = make(cfg)
    d, g, v0 = stream(1, 30000, 2001)
    d[:, 0] = np.where(np.isnan(d[:, 0]), 0.0, d[:, 0])
    g[:, 0] = np.clip(g[:, 0], -1e-5, 1e-5)
    run(warm, d[:2000], g[:2000], v0[:2000])  # the filters run, disengaged
    a_hat = load_estimates(path, warm)
    warm.engage()
    args = (d[2000, 0], g[2000, 0]) + ((v0[2000, 0],) if law == "model_reference" else ())
    assert warm.step(*args) == _core.StepStatus.OK
    assert np.array_equal(warm.sigma, np.zeros(1))  # seated: sigma-hat = 0 exactly
    implied = warm.B_pinv @ (warm.regressor() @ a_hat)  # B+ Y a-hat: what the estimates imply
    assert abs(implied[0]) > 1e-4
    np.testing.assert_allclose(warm.output, implied, rtol=1e-13, atol=0.0)


def test_set_estimates_checks_the_projection_set() -> None:
    cfg = robust_config()
    ctl = make(cfg)
    outside = np.array([2e4, 0.0, 0.0, 0.0])  # the box is +/-1e-3 sqrt(P): k within +/-1e4
    with pytest.raises(ValueError, match="^estimates: parameter 0 = 20000 is outside the projection box"):
        ctl.set_estimates(outside)
    with pytest.raises(ValueError, match="^estimates: parameter 0 = 20000 is outside the projection box"):
        ctl.estimates = outside  # the property goes through the same check
    with pytest.raises(ValueError, match="^estimates: parameter 2 is nan"):
        ctl.set_estimates([0.0, 0.0, np.nan, 0.0])
    with pytest.raises(ValueError, match="^estimates: need a vector of 4 parameters"):
        ctl.set_estimates([0.0, 0.0])
    assert np.array_equal(ctl.estimates, np.zeros(4))
    ctl.estimates = [5000.0, 4.0, 1.0, 0.0]
    assert np.array_equal(ctl.estimates, [5000.0, 4.0, 1.0, 0.0])


# ---- refusals -------------------------------------------------------------------------------------


def _other(cfg, name: str, value):
    c = cfg.copy()
    setattr(c.law if isinstance(c, _core.ModelReferenceConfig) and name != "tracking_bandwidth_hz" else c, name, value)
    return c


@pytest.mark.parametrize(
    "law,name,value,field",
    [
        ("model_reaching", "dead_zone", 2e-8, "dead_zone"),
        ("model_reaching", "leakage", "e", "leakage"),
        ("model_reaching", "frozen_samples", 60, "frozen_samples"),
        ("model_reference", "leakage_rate", 0.1, "law.leakage_rate"),
        ("model_reference", "tracking_bandwidth_hz", [12.0], "tracking_bandwidth_hz"),
    ],
)
@pytest.mark.parametrize("kind", ["state", "estimates"])
def test_loading_into_another_configuration_names_the_field(
    tmp_path: Path, law: str, name: str, value, field: str, kind: str
) -> None:
    cfg = robust_config() if law == "model_reaching" else tracking(robust_config())
    a = make(cfg)
    run(a, *stream(1, 0, 3000), engage_at=0)
    save, load = (save_state, load_state) if kind == "state" else (save_estimates, load_estimates)
    path = save(tmp_path / "f.json", a, cfg)
    b = make(_other(cfg, name, value))
    before = b.snapshot()
    with pytest.raises(ConfigMismatchError, match=f"^{field}: .*f.json was saved by a controller with {field} = ") as e:
        load(path, b)
    assert e.value.field == field
    assert b.snapshot() == before


def test_loading_into_another_law_or_size_names_it(tmp_path: Path) -> None:
    cfg = robust_config()
    path = save_state(tmp_path / "s.json", make(cfg), cfg)
    with pytest.raises(
        ConfigMismatchError, match="^law: .* saved by the model_reaching controller; this is a model_reference one"
    ):
        load_state(path, make(tracking(cfg)))
    with pytest.raises(ConfigMismatchError, match="^dofs: .* with 1 dofs; this one has 3"):
        load_state(path, make(robust_config(3)))
    with pytest.raises(ValueError, match="^config: not the configuration this controller was built with: dead_zone"):
        save_state(tmp_path / "t.json", make(cfg), _other(cfg, "dead_zone", 1e-7))


def _state_file(tmp_path: Path) -> tuple[Path, dict, _core.Controller]:
    cfg = robust_config()
    a = make(cfg)
    run(a, *stream(1, 0, 3000), engage_at=0)
    path = save_state(tmp_path / "state.json", a, cfg)
    return path, json.loads(path.read_text()), make(cfg)


def _edited(tmp_path: Path, data: dict, **changes) -> Path:
    out = dict(data, **changes)
    p = tmp_path / f"edited-{len(list(tmp_path.iterdir()))}.json"
    p.write_text(json.dumps(out))
    return p


def test_bad_files_name_the_file_and_what_is_wrong(tmp_path: Path) -> None:
    path, data, ctl = _state_file(tmp_path)
    before = ctl.snapshot()
    blob = bytearray(base64.b64decode(data["snapshot"]))
    blob[100] ^= 0x04
    cases = [
        (tmp_path / "missing.json", "file not found"),
        (tmp_path, "is a directory"),
        (_edited(tmp_path, data, version=2), "file version 2, this skyreach reads version 1 \\(written by a newer"),
        (
            _edited(tmp_path, data, format="skyreach-estimates"),
            "is a 'skyreach-estimates' file, not 'skyreach-state': read it with load_estimates",
        ),
        (_edited(tmp_path, data, snapshot=base64.b64encode(bytes(blob)).decode()), "SHA-256 does not match"),
        (_edited(tmp_path, data, snapshot="@@not base64@@"), "not valid base64"),
        (_edited(tmp_path, data, estimates=[1.0, 2.0, 3.0, 4.0]), "'estimates' do not match the snapshot"),
        (_edited(tmp_path, data, estimates=[1.0, 2.0]), "'estimates' and 'param_names' need 4 entries"),
        (_edited(tmp_path, data, snapshot_format_version=9), "its snapshot has format version 9"),
        (_edited(tmp_path, data, fingerprint={"x": 1}), "written by another skyreach version"),
        (_edited(tmp_path, {k: v for k, v in data.items() if k != "config"}), "has no 'config' entry"),
        (_edited(tmp_path, data, dofs="one"), "'dofs' must be of type int, got 'one'"),
    ]
    for p, what in cases:
        with pytest.raises(ValueError, match=f"^{re.escape(str(p))}: .*{what}"):
            load_state(p, ctl)
    truncated = tmp_path / "truncated.json"
    truncated.write_text(path.read_text()[: len(path.read_text()) // 2])
    with pytest.raises(FileError, match=f"^{re.escape(str(truncated))}: not valid JSON"):
        load_state(truncated, ctl)
    nan = tmp_path / "nan.json"
    est = json.loads(path.read_text())
    est["format"] = "skyreach-estimates"
    nan.write_text(json.dumps(est).replace(json.dumps(est["estimates"]), "[NaN, 0.0, 0.0, 0.0]"))
    with pytest.raises(FileError, match=f"^{re.escape(str(nan))}: estimates\\[0\\] \\(k\\) must be a finite number"):
        load_estimates(nan, ctl)
    with pytest.raises(FileError, match="not a skyreach state file"):
        load_state(_edited(tmp_path, {"hello": 1}), ctl)
    assert ctl.snapshot() == before  # nothing touched it
    load_state(path, ctl)  # and the good file still loads


def test_exports() -> None:
    for name in (
        "save_estimates",
        "load_estimates",
        "save_state",
        "load_state",
        "ConfigMismatchError",
        "config_fingerprint",
        "config_field_names",
    ):
        assert name in skyreach.__all__ and hasattr(skyreach, name)
