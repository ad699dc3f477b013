"""The kinds of value a scenario key holds, one class each.

A kind checks a value as written (TOML, JSON, ``--set``, a Python mapping) and returns it in its
canonical form (:meth:`Kind.check`), converts a canonical value to what the bound
``skyreach._core`` object takes, broadcast to the plant's and controller's sizes
(:meth:`Kind.to_bound`), and converts a bound value back to the most compact canonical value that
converts to it exactly (:meth:`Kind.from_bound`): ``to_bound(from_bound(x)) == x``, bit for bit.
"""

from __future__ import annotations

import numbers
import re
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from .errors import ScenarioError, describe, unknown

Value = bool | int | float | str | list[Any]

INT_MIN, INT_MAX = -(2**31), 2**31 - 1  # a C++ int
_SHA256 = re.compile(r"[0-9a-fA-F]{64}\Z")


@dataclass(frozen=True)
class Dims:
    """The sizes values broadcast to: n DOF, r actuators, p parameters, and the sizes of the
    blocks K, C, M [, F] of the parameter vector (eq. 18)."""

    n: int
    r: int
    p: int
    blocks: tuple[int, ...]


def is_bool(v: object) -> bool:
    return isinstance(v, bool) or type(v).__name__ == "bool_"  # numpy.bool_


def is_number(v: object) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and not is_bool(v)


def to_plain(v: object) -> object:
    """numpy arrays and scalars (from the Python API) to plain lists and numbers."""
    if hasattr(v, "tolist") and hasattr(v, "dtype"):
        return v.tolist()
    if isinstance(v, (tuple, list)):
        return [to_plain(x) for x in v]
    return v


def _number(key: str, v: object) -> float:
    if not is_number(v):
        raise ScenarioError(key, f"expected a number, got {describe(v)}")
    return float(v)  # type: ignore[arg-type]


def _array(key: str, v: object, max_dim: int) -> float | list[Any]:
    """A number, a list of numbers or (max_dim 2) a rectangular list of lists, as floats."""
    what = "a number or a list of numbers" if max_dim == 1 else "a number, a list or a list of lists of numbers"
    if is_number(v):
        return float(v)  # type: ignore[arg-type]
    if not isinstance(v, list) or not v:
        raise ScenarioError(key, f"expected {what}, got {describe(v)}")
    if all(is_number(x) for x in v):
        return [float(x) for x in v]
    if max_dim >= 2 and all(isinstance(row, list) for row in v):
        width = len(v[0])
        out: list[list[float]] = []
        for i, row in enumerate(v):
            if len(row) != width or not row:
                raise ScenarioError(
                    key, f"rows must have equal, non-zero length; row 0 has {width} entries, row {i} has {len(row)}"
                )
            if not all(is_number(x) for x in row):
                raise ScenarioError(key, f"row {i}: expected numbers, got {describe(row)}")
            out.append([float(x) for x in row])
        return out
    raise ScenarioError(key, f"expected {what}, got {describe(v)}")


def _bits(a: np.ndarray) -> np.ndarray:
    return np.ascontiguousarray(a, dtype=float).view(np.uint64)


def _all_same(a: np.ndarray) -> bool:
    """Every entry has the bit pattern of the first (so -0.0 and 0.0 differ)."""
    b = _bits(a).ravel()
    return bool(np.all(b == b[0]))


def _diagonal(a: np.ndarray) -> bool:
    """Square, and every entry off the diagonal is +0.0 (what a diagonal broadcasts to)."""
    return a.ndim == 2 and a.shape[0] == a.shape[1] and bool(np.all(_bits(a)[~np.eye(len(a), dtype=bool)] == 0))


class Kind:
    """What one key's value may be. Subclasses set ``name``, the kind's name (``Key.kind``)."""

    name: str
    #: The values are numbers, so JSON, which has no inf/nan, writes those as strings.
    numeric: ClassVar[bool] = False
    #: ``--set`` takes the value's unquoted text as it is (a path: dots, slashes, spaces).
    raw_text: ClassVar[bool] = False
    #: The valid values of a choice.
    choices: tuple[str, ...] = ()

    def check(self, key: str, v: object) -> Value:
        """``v`` (plain lists and numbers) in canonical form; :class:`ScenarioError` naming ``key``."""
        raise NotImplementedError

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        """The canonical value ``v`` as the bound object's attribute takes it."""
        return v

    def from_bound(self, v: Any) -> Value | None:
        """A bound attribute's value as a canonical value (None: empty, the key is left out)."""
        raise TypeError(f"a {self.name} has no bound attribute")

    def absent(self) -> Any:
        """What the bound attribute is given when an optional key is absent (None: its default)."""
        return None


class FloatKind(Kind):
    name = "float"
    numeric = True

    def check(self, key: str, v: object) -> Value:
        return _number(key, v)

    def from_bound(self, v: Any) -> Value | None:
        return float(v)


class IntKind(Kind):
    """An integer the C++ core keeps in an ``int``."""

    name = "int"

    def check(self, key: str, v: object) -> Value:
        if is_bool(v) or not isinstance(v, numbers.Integral):
            raise ScenarioError(key, f"expected an integer, got {describe(v)}")
        iv = int(v)
        if not INT_MIN <= iv <= INT_MAX:
            raise ScenarioError(key, f"expected an integer in [{INT_MIN}, {INT_MAX}], got {iv}")
        return iv

    def from_bound(self, v: Any) -> Value | None:
        return int(v)


class IndexKind(IntKind):
    """A DOF or actuator index (from 0) of a fault-table entry."""

    def check(self, key: str, v: object) -> Value:
        iv = super().check(key, v)
        if not 0 <= int(iv) <= INT_MAX:  # type: ignore[arg-type]
            raise ScenarioError(key, f"expected a DOF or actuator index >= 0 (from 0), got {iv}")
        return iv


class CountKind(Kind):
    """A number of samples >= 1 (a C++ long long)."""

    name = "count"

    def check(self, key: str, v: object) -> Value:
        if is_bool(v) or not isinstance(v, numbers.Integral) or not 1 <= int(v) < 2**63:
            raise ScenarioError(key, f"expected a whole number of samples >= 1 (1: every sample), got {describe(v)}")
        return int(v)

    def from_bound(self, v: Any) -> Value | None:
        return int(v)


class SeedKind(Kind):
    """The seed of the noise generators (a C++ std::uint64_t)."""

    name = "seed"

    def check(self, key: str, v: object) -> Value:
        if is_bool(v) or not isinstance(v, numbers.Integral):
            raise ScenarioError(key, f"expected an integer, got {describe(v)}")
        iv = int(v)
        if not 0 <= iv < 2**64:
            raise ScenarioError(key, f"expected an integer in [0, 2^64), got {iv}")
        return iv

    def from_bound(self, v: Any) -> Value | None:
        return int(v)


class BoolKind(Kind):
    name = "bool"

    def check(self, key: str, v: object) -> Value:
        if not is_bool(v):
            raise ScenarioError(key, f"expected true or false, got {describe(v)}")
        return bool(v)

    def from_bound(self, v: Any) -> Value | None:
        return bool(v)


@dataclass(frozen=True)
class ChoiceKind(Kind):
    """One of a few names (case-insensitive as written; lower case once checked)."""

    choices: tuple[str, ...]
    name = "choice"

    def check(self, key: str, v: object) -> Value:
        if not isinstance(v, str) or v.lower() not in self.choices:
            raise ScenarioError(key, f"expected one of {', '.join(repr(c) for c in self.choices)}, got {describe(v)}")
        return v.lower()

    def from_bound(self, v: Any) -> Value | None:
        return str(v)


class PathKind(Kind):
    name = "path"
    raw_text = True

    def check(self, key: str, v: object) -> Value:
        if not isinstance(v, str):
            raise ScenarioError(key, f"expected a file path (string), got {describe(v)}")
        if not v.strip():
            raise ScenarioError(key, "empty file path; give the path of a file")
        return v


class Sha256Kind(Kind):
    name = "sha256"
    raw_text = True

    def check(self, key: str, v: object) -> Value:
        if not isinstance(v, str) or not _SHA256.match(v):
            raise ScenarioError(key, f"expected 64 hexadecimal digits (a SHA-256), got {describe(v)}")
        return v.lower()


class ChannelsKind(Kind):
    """A list of record channel names (``_core.record_channels()``), ``t`` first: every run
    records its time base. [] means every channel."""

    name = "channels"

    def check(self, key: str, v: object) -> Value:
        from .. import _core

        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            raise ScenarioError(
                key, f'expected a list of channel names (e.g. ["t", "platform_velocity"]), got {describe(v)}'
            )
        known = [c.name for c in _core.record_channels()]
        for name in v:
            if name not in known:
                raise ScenarioError(
                    key,
                    f"unknown channel {name!r}"
                    + unknown(name, known, "channels", "channel").removeprefix("unknown channel"),
                )
            if v.count(name) > 1:
                raise ScenarioError(key, f"channel {name!r} is listed twice")
        return ["t", *(x for x in v if x != "t")] if v else []

    def from_bound(self, v: Any) -> Value | None:
        return [str(x) for x in v]


_PER = {"n": "one per DOF", "r": "one per actuator, r = {r}", "p": "one per parameter, p = {p}"}


@dataclass(frozen=True)
class VectorKind(Kind):
    """One number per DOF (``per`` "n"), actuator ("r") or parameter ("p"): a number is broadcast
    to every one of them."""

    per: str
    name: str = field(init=False)
    numeric = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "name", {"n": "dof", "r": "act", "p": "params"}[self.per])

    def check(self, key: str, v: object) -> Value:
        return _array(key, v, 1)

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        size = getattr(dims, self.per)
        if isinstance(v, float):
            return np.full(size, v)
        if len(v) != size:
            what = _PER[self.per].format(r=dims.r, p=dims.p)
            raise ScenarioError(key, f"expected a number or a list of {size} ({what}), got a list of {len(v)}")
        return np.array(v, dtype=float)

    def from_bound(self, v: Any) -> Value | None:
        a = np.asarray(v, dtype=float).ravel()
        if a.size == 0:
            return None
        return float(a[0]) if _all_same(a) else a.tolist()


def _matrix(key: str, v: Any, rows: int, cols: int, what: str) -> np.ndarray:
    """A number c (c I), a diagonal or a rows x cols list of lists, as a rows x cols matrix."""
    if isinstance(v, float) or (isinstance(v, list) and not isinstance(v[0], list)):
        if rows != cols:
            raise ScenarioError(key, f"expected a {rows} x {cols} list of lists ({what})")
        diag = [v] * rows if isinstance(v, float) else v
        if len(diag) != rows:
            raise ScenarioError(
                key,
                f"expected a number, a diagonal of {rows} or a {rows} x {cols} list of "
                f"lists ({what}); got a list of {len(diag)}",
            )
        return np.diag(np.array(diag, dtype=float))
    if len(v) != rows or len(v[0]) != cols:
        raise ScenarioError(key, f"expected {rows} x {cols} ({what}), got {len(v)} x {len(v[0])}")
    return np.array(v, dtype=float)


@dataclass(frozen=True)
class MatrixKind(Kind):
    """A ``rows`` x ``cols`` matrix ("n" DOF, "r" actuators): a number c meaning c I, a 1-D list
    meaning a diagonal, or a 2-D list. ``what`` says where the sizes come from (a format string of
    n and r)."""

    rows: str
    cols: str
    what: str
    name = "matrix"
    numeric = True
    #: from_bound writes c I as the number c (not where a list fixes the DOF count).
    scalar: ClassVar[bool] = True

    def check(self, key: str, v: object) -> Value:
        return _array(key, v, 2)

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        return _matrix(key, v, getattr(dims, self.rows), getattr(dims, self.cols), self.what.format(n=dims.n, r=dims.r))

    def from_bound(self, v: Any) -> Value | None:
        a = np.asarray(v, dtype=float)
        if a.size == 0:
            return None
        if _diagonal(a):
            d = np.diag(a).copy()
            return float(d[0]) if self.scalar and _all_same(d) else d.tolist()
        return list(a.tolist())


class PlantMatrixKind(MatrixKind):
    """plant.M, C, K: like a matrix, but read back as a list (plant.M's length is the DOF count),
    and empty when absent (the plant is given otherwise)."""

    name = "plant_matrix"
    scalar = False

    def absent(self) -> Any:
        return np.zeros((0, 0))


class GainKind(Kind):
    """controller.P: a number (c I), a p x p list of lists, or a diagonal of p entries or one gain
    per block K, C, M, F."""

    name = "gain"
    numeric = True

    def check(self, key: str, v: object) -> Value:
        return _array(key, v, 2)

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        p, blocks = dims.p, dims.blocks
        if isinstance(v, float):
            return np.full(p, v)
        if isinstance(v[0], list):
            return _matrix(key, v, p, p, f"p = {p} parameters")
        if len(v) == p:
            return np.array(v, dtype=float)
        if len(v) == 4 or len(v) == len(blocks):  # one gain per block K, C, M, F (F ignored without friction)
            return np.concatenate([np.full(size, gain) for gain, size in zip(v, blocks, strict=False)])
        raise ScenarioError(
            key,
            f"expected a number, {p} diagonal entries, one gain per block K, C, M, F "
            f"({len(blocks)}), or a {p} x {p} list of lists; got a list of {len(v)}",
        )

    def from_bound(self, v: Any) -> Value | None:
        a = np.asarray(v, dtype=float)
        if a.size == 0:
            return None
        return list(np.diag(a).tolist() if _diagonal(a) else a.tolist())


class ModeListKind(Kind):
    """A list of numbers, one per flexible mode ([] or absent: none)."""

    name = "list"
    numeric = True

    def check(self, key: str, v: object) -> Value:
        if not isinstance(v, list) or not all(is_number(x) for x in v):
            raise ScenarioError(
                key, f"expected a list of numbers, one per flexible mode ([] for none), got {describe(v)}"
            )
        return [float(x) for x in v]

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        return np.array(v, dtype=float)

    def from_bound(self, v: Any) -> Value | None:
        a = np.asarray(v, dtype=float)
        return a.tolist() if a.size else None

    def absent(self) -> Any:
        return np.zeros(0)


class IndicesKind(Kind):
    """A list of DOF indices (integers >= 0), one per flexible mode."""

    name = "indices"

    def check(self, key: str, v: object) -> Value:
        if not isinstance(v, list) or not all(isinstance(x, numbers.Integral) and not is_bool(x) for x in v):
            raise ScenarioError(
                key, f"expected a list of DOF indices (integers), one per flexible mode, got {describe(v)}"
            )
        for i, x in enumerate(v):
            if not 0 <= int(x) <= INT_MAX:
                raise ScenarioError(key, f"entry {i} is {int(x)}; a DOF index is an integer >= 0")
        return [int(x) for x in v]

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        return list(v)

    def from_bound(self, v: Any) -> Value | None:
        return [int(x) for x in v] or None

    def absent(self) -> Any:
        return []


class SsMatrixKind(Kind):
    """A matrix of a state-space plant: a 2-D list, or [] for none."""

    name = "ss_matrix"
    numeric = True

    def check(self, key: str, v: object) -> Value:
        if isinstance(v, list) and not v:
            return []
        if not isinstance(v, list) or not all(isinstance(row, list) for row in v):
            raise ScenarioError(
                key, f"expected a matrix as a list of rows (lists of numbers), or [] for none, got {describe(v)}"
            )
        return _array(key, v, 2)

    def to_bound(self, key: str, v: Any, dims: Dims) -> Any:
        return np.array(v, dtype=float) if v else np.zeros((0, 0))

    def from_bound(self, v: Any) -> Value | None:
        a = np.asarray(v, dtype=float)
        return a.tolist() if a.size else None

    def absent(self) -> Any:
        return np.zeros((0, 0))
