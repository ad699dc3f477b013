"""Reading and writing files with one-line errors that name the file and what is wrong with it.

Every file skyreach reads (a scenario .toml/.json, a run .npz given as a scenario or to ``plot``,
a recorded base motion .npz or text table) goes through these helpers, so a truncated zip, a bad
CRC, random bytes, a directory, a missing permission or a wrong array all come out as a
:class:`FileError` (a ``ValueError``), ``"<path>: <what is wrong>"``, prefixed with the scenario
key that named the file (``"excitation.recorded_file: /data/rec.npz: ..."``). Arrays are never
loaded with pickle.
"""

from __future__ import annotations

import hashlib
import io
import math
import os
import re
import zipfile
import zlib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "FileError",
    "MissingFileError",
    "read_bytes",
    "read_text",
    "read_npz",
    "read_table",
    "numeric_array",
    "check_output_path",
    "sha256",
]


class FileError(ValueError):
    """A file cannot be read, or does not hold what it should."""

    def __init__(self, path: str | os.PathLike[str], detail: str, key: str | None = None) -> None:
        #: The file, as given.
        self.path = str(path)
        #: What is wrong with it.
        self.detail = detail
        #: The scenario key that named the file ("excitation.recorded_file"), or None.
        self.key = key
        text = f"{self.path}: {detail}"
        ValueError.__init__(self, f"{key}: {text}" if key else text)


class MissingFileError(FileError, FileNotFoundError):
    """The file does not exist (also a ``FileNotFoundError``)."""

    def __init__(self, path: str | os.PathLike[str], detail: str, key: str | None = None) -> None:
        FileError.__init__(self, path, detail, key)


def _os_error(path: str | os.PathLike[str], e: OSError, key: str | None) -> FileError:
    if isinstance(e, FileNotFoundError):
        return MissingFileError(path, "file not found", key)
    if isinstance(e, IsADirectoryError):
        return FileError(path, "is a directory, not a file", key)
    if isinstance(e, PermissionError):
        return FileError(path, "permission denied (cannot read it)", key)
    return FileError(path, f"cannot read it: {e.strerror or e}", key)


def read_bytes(path: str | os.PathLike[str], key: str | None = None) -> bytes:
    """The file's content. Empty paths, missing files, directories and unreadable files are errors."""
    if not str(path).strip():
        raise FileError(repr(str(path)), "empty file name; give the path of a file", key)
    p = Path(path)
    if p.is_dir():
        raise FileError(path, "is a directory, not a file", key)
    try:
        with open(p, "rb") as f:
            return f.read()
    except OSError as e:
        raise _os_error(path, e, key) from None


def sha256(data: bytes) -> str:
    """Hex SHA-256 of a file's content (what a run records of its recorded base motion)."""
    return hashlib.sha256(data).hexdigest()


def read_text(
    path: str | os.PathLike[str], key: str | None = None, what: str = "a text file", data: bytes | None = None
) -> str:
    """The file decoded as UTF-8 (a BOM is dropped). Empty files and other encodings are errors."""
    if data is None:
        data = read_bytes(path, key)
    if not data.strip():
        raise FileError(path, f"empty file (expected {what})", key)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        hint = "; it looks like binary data" if b"\0" in data[:4096] else ""
        raise FileError(
            path, f"not UTF-8 text (byte 0x{data[e.start]:02x} at offset {e.start}){hint}; expected {what}", key
        ) from None


_ZIP_MAGIC = (b"PK\x03\x04", b"PK\x05\x06")
_NPY_MAGIC = b"\x93NUMPY"


def read_npz(path: str | os.PathLike[str], key: str | None = None, data: bytes | None = None) -> dict[str, np.ndarray]:
    """Every array of a .npz (written by ``np.savez``), read eagerly and without pickle."""
    if data is None:
        data = read_bytes(path, key)
    if not data:
        raise FileError(path, "empty file (expected a .npz archive written by numpy.savez)", key)
    if data.startswith(_NPY_MAGIC):
        raise FileError(
            path, "is a single .npy array, not a .npz archive; write it with numpy.savez(path, name=array)", key
        )
    if not data.startswith(_ZIP_MAGIC):
        raise FileError(path, "not a .npz file (not a zip archive); write it with numpy.savez", key)
    name = ""
    try:
        with np.load(io.BytesIO(data), allow_pickle=False) as z:
            out: dict[str, np.ndarray] = {}
            for name in z.files:
                value = z[name]
                if not isinstance(value, np.ndarray):
                    raise FileError(path, f"member {name!r} is not a .npy array", key)
                out[name] = value
            return out
    except FileError:
        raise
    except (zipfile.BadZipFile, zlib.error, EOFError) as e:
        where = f" (in array {name!r})" if name else ""
        raise FileError(path, f"corrupted or truncated .npz{where}: {e}", key) from None
    except ValueError as e:
        if "pickle" in str(e) or "Object arrays" in str(e):
            raise FileError(
                path,
                f"array {name!r} holds Python objects; skyreach reads only numeric and "
                "string arrays (never pickled data)",
                key,
            ) from None
        where = f"array {name!r} " if name else ""
        raise FileError(path, f"{where}is not a valid .npy array: {' '.join(str(e).split())}", key) from None
    except OSError as e:
        raise _os_error(path, e, key) from None


def numeric_array(
    arrays: Mapping[str, np.ndarray],
    name: str,
    path: str | os.PathLike[str],
    key: str | None,
    ndims: tuple[int, ...] = (1, 2),
    finite: bool = True,
) -> np.ndarray:
    """``arrays[name]`` as float64, checked: present, real numbers, ``ndim`` in ``ndims``, finite."""
    if name not in arrays:
        have = ", ".join(sorted(arrays)) or "none"
        raise FileError(path, f"has no {name!r} array (arrays in it: {have})", key)
    a = arrays[name]
    if a.dtype.kind not in "fiu":
        raise FileError(path, f"array {name!r} has dtype {a.dtype}; expected real numbers (float64)", key)
    if a.ndim not in ndims:
        want = " or ".join(f"{d}-D" for d in ndims)
        raise FileError(path, f"array {name!r} has shape {a.shape}; expected a {want} array", key)
    a = np.asarray(a, dtype=float)
    if finite and a.size and not np.isfinite(a).all():
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise FileError(path, f"array {name!r} has a non-finite value {a[idx]!r} at index {idx}", key)
    return a


_SPLIT = re.compile(r"[\s,;]+")


def read_table(path: str | os.PathLike[str], key: str | None = None, data: bytes | None = None) -> np.ndarray:
    """A text table of numbers, one row per line, columns separated by spaces, tabs, commas or
    semicolons. Blank lines and ``#`` comments are skipped, and so is one header row of names
    (a first row with no number in it)."""
    text = read_text(path, key, "a text table of numbers", data)
    rows: list[list[float]] = []
    header_seen = False
    width = 0
    first_line = 0
    for lineno, line in enumerate(text.splitlines(), start=1):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        fields = [f for f in _SPLIT.split(body) if f]
        values: list[float] = []
        bad: str | None = None
        for f in fields:
            try:
                values.append(float(f))
            except ValueError:
                bad = f
                break
        if bad is not None:
            if not rows and not header_seen and not any(_is_float(f) for f in fields):
                header_seen = True  # a header row of column names
                continue
            raise FileError(
                path,
                f"line {lineno}: cannot read {bad!r} as a number (a table holds numbers only, "
                "after at most one header row; mark other text with '#')",
                key,
            )
        if not all(math.isfinite(v) for v in values):
            raise FileError(path, f"line {lineno}: non-finite value in {body!r}", key)
        if rows and len(values) != width:
            raise FileError(path, f"line {lineno} has {len(values)} columns, line {first_line} has {width}", key)
        if not rows:
            width, first_line = len(values), lineno
        rows.append(values)
    if not rows:
        raise FileError(path, "no rows of numbers in the table", key)
    return np.array(rows, dtype=float)


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def check_output_path(path: str | os.PathLike[str], what: str) -> Path:
    """Checks, before any work is done, that ``path`` can be written: its folder exists and is
    writable, and it is not itself a folder. ``what`` names the option (``--out``)."""
    p = Path(path)
    if not str(path).strip():
        raise FileError(repr(str(path)), "empty file name", what)
    if p.is_dir():
        raise FileError(path, "is a directory; give a file name inside it", what)
    parent = p.parent
    if not parent.exists():
        raise MissingFileError(path, f"the directory {str(parent)!r} does not exist; create it first", what)
    if not parent.is_dir():
        raise FileError(path, f"{str(parent)!r} is not a directory", what)
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise FileError(path, "permission denied (cannot write there)", what)
    return p


def atomic_write(path: Path, write: Any) -> None:
    """Calls ``write(file_object)`` on a temporary file next to ``path``, then renames it over
    ``path``: an interrupted or failed write never leaves a truncated file behind."""
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        with open(tmp, "wb") as f:
            write(f)
        os.replace(tmp, path)
    except BaseException:
        try:
            tmp.unlink()
        except OSError:
            pass
        raise
