"""Hostile input to the Python layer (issue 8): broken files, re-runs whose recorded file changed,
and arguments that used to escape as tracebacks or name the wrong thing. Every bad input must come
out of the CLI as one line ``skyreach: error: <key or file>: <what is wrong>`` with exit status 2.

Runs are tiny (0.05 s) and the CLI runs in-process, so the whole file takes a few seconds."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import numpy as np
import pytest

import skyreach
import skyreach.simulation
from skyreach import ScenarioError, load_scenario
from skyreach._files import sha256
from skyreach.cli import main
from skyreach.scenario import SCHEMA, Key

TINY = ["--set", "simulation.duration=0.05", "--set", "simulation.engage_at=0.01"]
FS = 10000.0


def one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Runs the CLI; asserts exit 2, nothing on stdout, one 'skyreach: error:' line. Returns it."""
    code = main(argv)
    out, err = capsys.readouterr()
    assert code == 2, (argv, out, err)
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("skyreach: error: ")
    assert "Traceback" not in err and "allow_pickle" not in err and "unsafe" not in err
    return lines[0]


@pytest.fixture(scope="module")
def run_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("runs") / "run.npz"
    assert main(["simulate", *TINY, "--out", str(path), "-q"]) == 0
    return path


def _motion(samples: int = 600, scale: float = 1.0) -> np.ndarray:
    return scale * 2e-6 * np.sin(2 * np.pi * 9.0 * np.arange(samples) / FS)


# --------------------------------------------------------------------------- class 6: file errors


def _hostile_npz(tmp: Path, run: Path) -> dict[str, tuple[Path, str]]:
    """name -> (file, what the message must say)."""
    good = run.read_bytes()
    files: dict[str, tuple[bytes | None, str]] = {}
    files["truncated"] = (good[: len(good) // 2], "truncated")
    crc = bytearray(good)
    crc[len(good) // 3] ^= 0xFF  # inside an uncompressed member's data
    files["bad_crc"] = (bytes(crc), "CRC")
    files["random"] = (bytes(np.random.default_rng(1).integers(0, 256, 400, dtype=np.uint8)), "not a zip archive")
    files["empty"] = (b"", "empty file")
    out = {}
    for name, (data, what) in files.items():
        p = tmp / f"{name}.npz"
        p.write_bytes(data)
        out[name] = (p, what)
    buf = tmp / "compressed.npz"
    np.savez_compressed(buf, base_displacement=np.random.default_rng(2).random((2000, 1)), config=np.array("{}"))
    data = bytearray(buf.read_bytes())
    data[300] ^= 0xFF
    buf.write_bytes(bytes(data))
    out["bad_deflate"] = (buf, "corrupted")
    single = tmp / "single.npz"
    with open(single, "wb") as f:
        np.save(f, np.zeros(4))
    out["npy"] = (single, "single .npy array")
    obj = tmp / "objects.npz"
    np.savez(obj, base_displacement=np.array([1, "a", None], dtype=object), config=np.array([None], dtype=object))
    out["objects"] = (obj, "Python objects")
    folder = tmp / "folder.npz"
    folder.mkdir()
    out["directory"] = (folder, "is a directory")
    return out


def test_broken_npz_everywhere_is_one_line_naming_the_file(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, run_file: Path
) -> None:
    for name, (path, what) in _hostile_npz(tmp_path, run_file).items():
        # as a scenario, as the recorded base motion, and as a run to plot
        for argv, key in (
            (["simulate", "--scenario", str(path), *TINY], ""),
            (
                ["simulate", *TINY, "--set", "excitation.kind=recorded", "--set", f"excitation.recorded_file={path}"],
                "excitation.recorded_file: ",
            ),
            (["plot", str(path), "--out", str(tmp_path / "p.png")], ""),
        ):
            line = one_line_error(capsys, argv)
            assert line.startswith(f"skyreach: error: {key}"), (name, line)
            assert path.name in line and what in line, (name, line)
    assert not (tmp_path / "p.png").exists()


def test_npz_without_the_right_arrays(capsys: pytest.CaptureFixture[str], tmp_path: Path, run_file: Path) -> None:
    rec = ["simulate", *TINY, "--set", "excitation.kind=recorded", "--set"]
    cases = {
        "no_disp.npz": ({"base_velocity": np.zeros((10, 1))}, "no 'base_displacement' array"),
        "strings.npz": ({"base_displacement": np.array(["a", "b", "c"])}, "expected real numbers"),
        "cube.npz": ({"base_displacement": np.zeros((4, 1, 2))}, "shape (4, 1, 2)"),
        "nan.npz": ({"base_displacement": np.array([0.0, np.nan, 0.0])}, "non-finite value"),
        "columns.npz": ({"base_displacement": np.zeros((10, 3))}, "shape (10, 3)"),
        "velocity.npz": (
            {"base_displacement": np.zeros((10, 1)), "base_velocity": np.zeros((9, 1))},
            "'base_velocity' has shape (9, 1)",
        ),
    }
    for name, (arrays, what) in cases.items():
        np.savez(tmp_path / name, **arrays)
        line = one_line_error(capsys, [*rec, f"excitation.recorded_file={tmp_path / name}"])
        assert line.startswith(f"skyreach: error: excitation.recorded_file: {tmp_path / name}: "), line
        assert what in line, line
    # A .npz that is not a run, as --scenario and to plot
    line = one_line_error(capsys, ["simulate", "--scenario", str(tmp_path / "cube.npz")])
    assert "cube.npz: has no 'config' array" in line
    assert "not a skyreach run (no 't' array)" in one_line_error(capsys, ["plot", str(tmp_path / "cube.npz")])
    # A run with one array of the wrong shape or dtype is refused by Run.load (and so by plot)
    with np.load(run_file) as z:
        arrays = {k: z[k] for k in z.files}
    for k, bad, what in (
        ("control", arrays["control"][:-1], "'control' has 499 rows; expected 500"),
        ("config", np.array("{not json"), "'config' is not valid JSON"),
        ("params", arrays["params"].astype(str), "'params' has dtype <U"),
    ):
        p = tmp_path / f"bad_{k}.npz"
        np.savez(p, **{**arrays, k: bad})
        assert what in one_line_error(capsys, ["plot", str(p)])


def test_broken_text_files(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    cases = {
        "binary.toml": (bytes(range(128, 256)) * 3, "not UTF-8 text (byte 0x80 at offset 0)"),
        "empty.toml": (b"  \n", "empty file"),
        "syntax.toml": (b"[plant]\nmass = 1.0\n[sensors\n", "invalid TOML"),
        "syntax.json": (b'{"plant": {"mass": 1.0,}}', "invalid JSON"),
        "deep.toml": (b"v = " + b"[" * 5000 + b"]" * 5000, "nested too deeply"),
    }
    for name, (data, what) in cases.items():
        (tmp_path / name).write_bytes(data)
        line = one_line_error(capsys, ["simulate", "--scenario", str(tmp_path / name)])
        assert line.startswith(f"skyreach: error: {tmp_path / name}: "), line
        assert what in line, line
    assert "line 3" in one_line_error(capsys, ["simulate", "--scenario", str(tmp_path / "syntax.toml")])
    assert "not found" in one_line_error(capsys, ["simulate", "--scenario", str(tmp_path / "gone.toml")])
    (tmp_path / "folder.toml").mkdir()
    assert "is a directory" in one_line_error(capsys, ["simulate", "--scenario", str(tmp_path / "folder.toml")])


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0, reason="root reads any file")
def test_unreadable_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    p = tmp_path / "secret.toml"
    p.write_text("[plant]\nmass = 1.0\n")
    p.chmod(0)
    assert "secret.toml: permission denied" in one_line_error(capsys, ["simulate", "--scenario", str(p)])


def test_permission_denied_is_one_line_as_root_too(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Root reads any file, so CI (root) exercises the translation with an open() that refuses.
    import skyreach._files as files

    p = tmp_path / "secret.toml"
    p.write_text("[plant]\nmass = 1.0\n")

    def refuse(*args: object, **kwargs: object) -> None:
        raise PermissionError(13, "Permission denied", str(p))

    monkeypatch.setattr(files, "open", refuse, raising=False)
    assert "secret.toml: permission denied" in one_line_error(capsys, ["simulate", "--scenario", str(p)])


def test_text_tables_header_comments_and_bad_lines(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    x = _motion()
    base = ["excitation.kind=recorded", "excitation.ambient_rms=0.0", "simulation.engage_at=0.01"]
    ref = skyreach.simulate(None, base, base_displacement=x)
    # a header row of names, '#' comments (whole-line and trailing), blank lines and commas are all fine
    table = tmp_path / "with header.csv"
    table.write_text(
        "# measured base motion\nx0_m\n\n"
        + "\n".join(f"{float(v)!r},  # sample {i}" if i % 7 == 0 else repr(float(v)) for i, v in enumerate(x))
        + "\n"
    )
    run = skyreach.simulate(None, [*base, f"excitation.recorded_file={table}"])  # a bare path with a space
    assert np.array_equal(run["platform_velocity"], ref["platform_velocity"])
    # a word inside the data, or a second header, is refused with the line and what to do
    bad = tmp_path / "bad.txt"
    bad.write_text("disp\n1e-6\n2e-6\noops\n3e-6\n")
    line = one_line_error(
        capsys, ["simulate", *TINY, "--set", "excitation.kind=recorded", "--set", f"excitation.recorded_file={bad}"]
    )
    assert f"excitation.recorded_file: {bad}: line 4: cannot read 'oops' as a number" in line and "'#'" in line
    ragged = tmp_path / "ragged.txt"
    ragged.write_text("1 2\n3 4\n5\n")
    assert "line 3 has 1 columns, line 1 has 2" in one_line_error(
        capsys, ["simulate", "--set", "excitation.kind=recorded", "--set", f"excitation.recorded_file={ragged}"]
    )
    only_header = tmp_path / "header.txt"
    only_header.write_text("# nothing\ntime disp\n")
    assert "no rows of numbers" in one_line_error(
        capsys, ["simulate", "--set", "excitation.kind=recorded", "--set", f"excitation.recorded_file={only_header}"]
    )


def test_out_of_memory_and_ctrl_c_are_one_line(
    capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    def oom(*args: object, **kwargs: object) -> None:
        raise MemoryError

    def interrupt(*args: object, **kwargs: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setattr(skyreach.simulation, "simulate", oom)
    line = one_line_error(capsys, ["simulate", *TINY])
    assert "out of memory" in line and "simulation.duration" in line
    monkeypatch.setattr(skyreach.simulation, "simulate", interrupt)
    assert main(["simulate", *TINY]) == 130
    out, err = capsys.readouterr()
    assert out == "" and err.strip() == "skyreach: interrupted"


# --------------------------------------------------------------------------- class 7: a re-run is the run


def _arrays(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as z:
        return {k: z[k] for k in z.files if k != "wall_time"}


def test_rerun_of_a_recorded_run_is_the_run_whatever_the_file_holds(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    rec = tmp_path / "rec.txt"
    np.savetxt(rec, _motion(), header="x0 (m)")
    first, again, gone, renamed = (tmp_path / f"{n}.npz" for n in ("first", "again", "gone", "renamed"))
    sets = [
        "--set",
        "excitation.kind=recorded",
        "--set",
        f"excitation.recorded_file={rec}",
        "--set",
        "simulation.engage_at=0.01",
        "--set",
        "excitation.direction=0.5",
    ]
    assert main(["simulate", *sets, "--out", str(first), "-q"]) == 0
    a = _arrays(first)
    config = json.loads(str(a["config"]))["excitation"]
    old_hash = config["recorded_sha256"]
    assert len(old_hash) == 64 and config["recorded_file"] == str(rec)
    np.testing.assert_array_equal(a["recorded_base_displacement"][:, 0], np.loadtxt(rec))

    # the file changes: --scenario run.npz still repeats the run bit for bit, from the motion it stores
    np.savetxt(rec, _motion(scale=3.0))
    assert main(["simulate", "--scenario", str(first), "--out", str(again), "-q"]) == 0
    b = _arrays(again)
    assert a.keys() == b.keys()
    for k in a:
        assert a[k].dtype == b[k].dtype and np.array_equal(a[k], b[k]), k
    # ... and so does the Python API, from a loaded run
    c = skyreach.simulate(skyreach.Run.load(first).scenario)
    assert np.array_equal(c["platform_velocity"], a["platform_velocity"])

    # its configuration alone (no stored motion) refuses the changed file, naming it and both hashes
    cfg = tmp_path / "config.json"
    cfg.write_text(str(a["config"]))
    line = one_line_error(capsys, ["simulate", "--scenario", str(cfg)])
    assert line.startswith(f"skyreach: error: excitation.recorded_file: {rec}: the file's content has changed")
    new_hash = sha256(rec.read_bytes())
    assert old_hash in line and new_hash in line and new_hash != old_hash

    # naming the file again takes its new content (a different run, with the new hash recorded)
    assert (
        main(
            [
                "simulate",
                "--scenario",
                str(first),
                "--set",
                f"excitation.recorded_file={rec}",
                "--out",
                str(renamed),
                "-q",
            ]
        )
        == 0
    )
    d = _arrays(renamed)
    assert json.loads(str(d["config"]))["excitation"]["recorded_sha256"] == new_hash
    assert not np.array_equal(d["platform_velocity"], a["platform_velocity"])

    # the file is deleted: the run still repeats; the bare configuration says the file is gone
    rec.unlink()
    assert main(["simulate", "--scenario", str(first), "--out", str(gone), "-q"]) == 0
    assert np.array_equal(_arrays(gone)["platform_velocity"], a["platform_velocity"])
    assert f"{rec}: file not found" in one_line_error(capsys, ["simulate", "--scenario", str(cfg)])


def test_rerun_of_a_motion_passed_from_python(tmp_path: Path) -> None:
    x, v = _motion(), np.gradient(_motion(), 1 / FS)
    run = skyreach.simulate(
        None, ["excitation.kind=recorded", "simulation.engage_at=0.01"], base_displacement=x, base_velocity=v
    )
    path = run.save(tmp_path / "api")
    again = skyreach.simulate(path)
    for k in ("platform_velocity", "base_velocity", "recorded_base_velocity", "control"):
        assert np.array_equal(again[k], run[k]), k


# --------------------------------------------------------------------------- class 9: messages


def test_every_integer_key_is_range_checked() -> None:
    int_keys = [k.dotted for k in SCHEMA if k.kind == "int"]
    assert "sensors.delay_samples" in int_keys and "simulation.substeps" in int_keys
    for key in int_keys:
        for value in (2**31, -(2**31) - 1, 10**20):
            with pytest.raises(ScenarioError, match=rf"^{key}: expected an integer in \[-2147483648, 2147483647\]"):
                load_scenario(None, [f"{key}={value}"])
        load_scenario(None, [f"{key}={2**31 - 1}"]).to_config()  # in range: reaches C++, which checks the rest
    with pytest.raises(ScenarioError, match=r"^simulation\.seed: expected an integer in \[0, 2\^64\)"):
        load_scenario(None, {"simulation.seed": 2**64})


HOSTILE = (
    10**20,
    -(10**20),
    2**31,
    1e308,
    -1e308,
    math.nan,
    math.inf,
    -math.inf,
    0,
    -1,
    "x",
    "",
    " ",
    "rec.txt",
    [],
    [[]],
    [1.0] * 40,
    [[1.0, 2.0], [3.0]],
    [[[1.0]]],
    True,
    {"a": 1},
)


@pytest.mark.parametrize("spec", SCHEMA, ids=lambda k: k.dotted)
def test_hostile_values_never_escape_as_pybind11_errors(spec: Key) -> None:
    # Every key, every hostile value: a configuration, or a ValueError that starts with a dotted key.
    for value in HOSTILE:
        try:
            load_scenario(None, {spec.dotted: value}).to_config()
        except ValueError as e:
            assert str(e).split(":", 1)[0] in {k.dotted for k in SCHEMA}, (spec.dotted, value, str(e))
            assert "incompatible" not in str(e) and "0x" not in str(e), (spec.dotted, value, str(e))


def test_set_paths_need_no_quotes_and_other_text_gets_a_hint(tmp_path: Path) -> None:
    sc = load_scenario(None, ["excitation.recorded_file=data/rec.txt"])
    assert sc["excitation"]["recorded_file"] == str(Path("data/rec.txt").resolve())
    quoted = load_scenario(None, ['excitation.recorded_file="a b.txt"'])
    assert quoted["excitation"]["recorded_file"].endswith("a b.txt")
    with pytest.raises(ScenarioError, match=r"^excitation\.kind: cannot parse 'ran dom'.*quote"):
        load_scenario(None, ["excitation.kind=ran dom"])
    for empty in ('excitation.recorded_file=""', "excitation.recorded_file=' '"):
        with pytest.raises(ScenarioError, match=r"^excitation\.recorded_file: empty file path"):
            load_scenario(None, [empty])
    (tmp_path / "s.toml").write_text('[excitation]\nkind = "recorded"\nrecorded_file = ""\n')
    with pytest.raises(ScenarioError, match=r"^excitation\.recorded_file: empty file path"):
        load_scenario(tmp_path / "s.toml")


def test_python_arguments_are_type_checked() -> None:
    with pytest.raises(TypeError, match=r"^overrides: .*got an item 1 \(int\)"):
        skyreach.simulate("paper-10hz", [1, 2])  # type: ignore[list-item]
    with pytest.raises(TypeError, match=r"^overrides: "):
        load_scenario(None, 5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^name_or_path: "):
        load_scenario(3.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"^scenario: "):
        skyreach.simulate(42)  # type: ignore[arg-type]
    for value in (1.0, "abc", {"x": 1}):
        with pytest.raises(TypeError, match=r"^base_displacement: expected an array"):
            skyreach.simulate(None, ["excitation.kind=recorded"], base_displacement=value)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^base_velocity: expected shape .* got \(3, 2, 1\)"):
        skyreach.simulate(
            None, ["excitation.kind=recorded"], base_displacement=np.zeros(3), base_velocity=np.zeros((3, 2, 1))
        )
    with pytest.raises(TypeError, match=r"^base_displacement: expected an array of real numbers"):
        skyreach.simulate(None, ["excitation.kind=recorded"], base_displacement=[[1.0], [2.0, 3.0]])


def test_output_paths_are_checked_before_the_run(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    def must_not_run(*args: object, **kwargs: object) -> None:
        raise AssertionError("the simulation ran before the output path was checked")

    monkeypatch.setattr(skyreach.simulation, "simulate", must_not_run)
    (tmp_path / "dir.npz").mkdir()
    for argv, what in (
        (["--out", str(tmp_path / "missing" / "run.npz")], "does not exist"),
        (["--out", str(tmp_path / "dir.npz")], "is a directory"),
        (["--plot", str(tmp_path / "missing" / "run.png")], "does not exist"),
        (["--plot", str(tmp_path / "run.xyz")], "cannot write an image of type '.xyz'"),
    ):
        line = one_line_error(capsys, ["simulate", *TINY, *argv])
        assert line.startswith(f"skyreach: error: {argv[0]}: ") and what in line, line


def test_print_config_json_is_valid_json_and_round_trips(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    sets = [
        *TINY,
        "--set",
        "controller.output_max=inf",
        "--set",
        "controller.output_min=-inf",
        "--set",
        "simulation.engage_at=-inf",
    ]
    assert main(["simulate", *sets, "--print-config", "json"]) == 0
    text = capsys.readouterr().out

    def no_constants(name: str) -> None:
        raise AssertionError(f"{name} is not JSON")

    data = json.loads(text, parse_constant=no_constants)
    json.dumps(data, allow_nan=False)
    assert data["controller"]["output_max"] == "inf" and data["controller"]["output_min"] == "-inf"
    sc = load_scenario(None, [s for s in sets if s != "--set"])
    (tmp_path / "c.json").write_text(text)
    assert load_scenario(tmp_path / "c.json") == sc
    assert sc.get_key("controller.output_max") == math.inf
    # a run stores the same strict JSON and re-runs from it
    assert main(["simulate", *sets, "--out", str(tmp_path / "r.npz"), "-q"]) == 0
    stored = str(np.load(tmp_path / "r.npz")["config"])
    json.loads(stored, parse_constant=no_constants)
    assert load_scenario(tmp_path / "r.npz") == sc
    # "inf" stays a string where a string is meant
    assert load_scenario(None, {"excitation.recorded_file": "inf"})["excitation"]["recorded_file"].endswith("inf")
