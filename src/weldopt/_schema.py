"""Small validation helpers shared by the robot-file and task-file readers.

Each reader wraps a TOML table in a :class:`Table`, which remembers the file and the dotted
path of the table, takes keys one by one with a type and shape check, and finally rejects any
key it was not asked for. Every error names the file and the field.
"""

from __future__ import annotations

import math
import os
import re
import stat
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import tomllib

from weldopt.ceilings import MAX_COORDINATE, MAX_FILE_BYTES
from weldopt.errors import WeldoptError

ErrorFactory = Callable[[str | Path | None, str | None, str], WeldoptError]

_MISSING = object()
_NUMBER = re.compile(r"^\d+(\.\d*)?([eE][+-]?\d+)?$")


def read_toml(path: Path, error: ErrorFactory) -> dict[str, Any]:
    """Read a TOML file, turning every way it can be unreadable into ``error(path, None, ...)``.

    The path must name a regular file (a folder, a FIFO or a device is refused without being
    opened, so a FIFO cannot block), of at most :data:`~weldopt.ceilings.MAX_FILE_BYTES`, in
    UTF-8, and valid TOML; nesting too deep for the parser is refused too.
    """
    try:
        st = os.stat(path)
    except (FileNotFoundError, NotADirectoryError):
        raise error(path, None, "file not found") from None
    except (OSError, ValueError) as exc:  # ValueError: a NUL byte in the path
        raise error(path, None, f"cannot read: {getattr(exc, 'strerror', None) or exc}") from None
    if stat.S_ISDIR(st.st_mode):
        raise error(path, None, "is a folder, not a TOML file")
    if not stat.S_ISREG(st.st_mode):
        raise error(
            path, None, f"is not a regular file (it is a {_kind(st.st_mode)}); give a TOML file"
        )
    too_big = (
        f"is larger than the ceiling of {MAX_FILE_BYTES:,} bytes (MAX_FILE_BYTES) for a "
        "robot or task file; is it the right file?"
    )
    if st.st_size > MAX_FILE_BYTES:
        raise error(path, None, too_big.replace("larger", f"{st.st_size:,} bytes, larger", 1))
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # replaced since the stat
                raise error(path, None, "is not a regular file; give a TOML file")
            data = fh.read(MAX_FILE_BYTES + 1)  # bounded even if the file grows meanwhile
    except OSError as exc:
        raise error(path, None, f"cannot read: {exc.strerror or exc}") from None
    if len(data) > MAX_FILE_BYTES:
        raise error(path, None, too_big)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
        raise error(
            path,
            None,
            f"not UTF-8 text (byte 0x{data[exc.start]:02x} at line {line}, column {col}); "
            "TOML files must be saved as UTF-8",
        ) from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(path, None, f"not valid TOML: {exc}") from None
    except RecursionError:
        raise error(path, None, "not valid TOML: arrays or tables nested too deeply") from None


def _kind(mode: int) -> str:
    for test, name in (
        (stat.S_ISFIFO, "FIFO (named pipe)"),
        (stat.S_ISCHR, "character device"),
        (stat.S_ISBLK, "block device"),
        (stat.S_ISSOCK, "socket"),
    ):
        if test(mode):
            return name
    return "special file"


def angle_value(value: Any) -> float:
    """A number, or a product/quotient of numbers and ``pi``, as radians.

    Strings such as ``"-pi/2"``, ``"2*pi/3"`` or ``"-170/180*pi"`` are accepted.
    """
    if isinstance(value, str):
        text = value.replace(" ", "")
        sign = 1.0
        if text[:1] in "+-" and text:
            sign = -1.0 if text[0] == "-" else 1.0
            text = text[1:]
        parts = re.split(r"([*/])", text)
        if not text or len(parts) % 2 == 0:
            raise ValueError(f"cannot read angle {value!r} (use a number or e.g. '-pi/2')")
        result = sign
        op = "*"
        for i, tok in enumerate(parts):
            if i % 2:
                op = tok
                continue
            if tok == "pi":
                x = math.pi
            elif _NUMBER.match(tok):
                x = float(tok)
            else:
                raise ValueError(f"cannot read angle {value!r} (use a number or e.g. '-pi/2')")
            if op == "/" and x == 0.0:
                raise ValueError(f"division by zero in angle {value!r}")
            result = result * x if op == "*" else result / x
        return result
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {type(value).__name__} {value!r}")
    return float(value)


class Table:
    """A TOML table being validated.

    Args:
        data: The table's contents.
        path: The file it comes from (``None`` for data built in Python).
        prefix: Dotted name of this table in the file (``""`` for the top level).
        error: Factory of the exception to raise, called as ``error(path, field, message)``.
    """

    def __init__(
        self, data: Any, path: str | Path | None, prefix: str, error: ErrorFactory
    ) -> None:
        self.path = path
        self.prefix = prefix
        self.error = error
        if not isinstance(data, dict):
            raise error(path, prefix or None, f"expected a table, got {type(data).__name__}")
        self.data = data
        self.used: set[str] = set()

    def field(self, key: str) -> str:
        """Dotted name of ``key`` in the file."""
        return f"{self.prefix}.{key}" if self.prefix else key

    def fail(self, key: str | None, message: str) -> WeldoptError:
        """The exception for ``key`` (not raised)."""
        return self.error(self.path, self.field(key) if key else (self.prefix or None), message)

    def has(self, key: str) -> bool:
        """Whether the key is present."""
        return key in self.data

    def raw(self, key: str, default: Any = _MISSING) -> Any:
        """The value as written, or ``default``; missing without a default is an error."""
        self.used.add(key)
        if key not in self.data:
            if default is _MISSING:
                raise self.fail(key, "missing (required)")
            return default
        return self.data[key]

    def sub(self, key: str, default: Any = _MISSING) -> Table | None:
        """A sub-table, or ``None`` when absent and ``default`` is ``None``."""
        value = self.raw(key, default)
        if value is None:
            return None
        return Table(value, self.path, self.field(key), self.error)

    def number(
        self,
        key: str,
        default: Any = _MISSING,
        *,
        angle: bool = False,
        positive: bool = False,
        nonnegative: bool = False,
        max_abs: float | None = None,
    ) -> float:
        """A finite float (angles may be written as ``"pi/2"``), optionally > 0 or >= 0.

        ``max_abs`` bounds its magnitude (e.g. :data:`~weldopt.ceilings.MAX_COORDINATE` [m]).
        """
        value = self.raw(key, default)
        if value is None:
            return None  # type: ignore[return-value]
        try:
            x = angle_value(value) if angle else _plain_number(value)
        except ValueError as exc:
            raise self.fail(key, str(exc)) from None
        problem = number_problem(
            x, positive=positive, nonnegative=nonnegative, max_abs=max_abs, written=value
        )
        if problem is not None:
            raise self.fail(key, problem)
        return x

    def string(self, key: str, default: Any = _MISSING, choices: tuple[str, ...] = ()) -> str:
        """A string, optionally one of ``choices``."""
        value = self.raw(key, default)
        if value is None:
            return None  # type: ignore[return-value]
        if not isinstance(value, str):
            raise self.fail(key, f"expected a string, got {type(value).__name__} {value!r}")
        if choices and value not in choices:
            raise self.fail(key, f"must be one of {', '.join(map(repr, choices))}; got {value!r}")
        return value

    def boolean(self, key: str, default: Any = _MISSING) -> bool:
        """A TOML boolean."""
        value = self.raw(key, default)
        if not isinstance(value, bool):
            raise self.fail(key, f"expected true or false, got {value!r}")
        return value

    def array(
        self,
        key: str,
        shape: tuple[int | None, ...],
        default: Any = _MISSING,
        *,
        max_abs: float | None = None,
    ) -> np.ndarray:
        """A finite float array of the given shape (``None`` for a free dimension).

        ``max_abs`` bounds the magnitude of every element (e.g. ``MAX_COORDINATE`` [m]).
        """
        value = self.raw(key, default)
        if value is None:
            return None  # type: ignore[return-value]
        return as_array(value, shape, lambda msg: self.fail(key, msg), max_abs=max_abs)

    def tables(self, key: str) -> list[Table]:
        """An array of tables (``[[key]]``)."""
        value = self.raw(key)
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            raise self.fail(key, "expected an array of tables")
        return [
            Table(v, self.path, f"{self.field(key)}[{i}]", self.error) for i, v in enumerate(value)
        ]

    def finish(self) -> None:
        """Reject keys that were never asked for."""
        unknown = sorted(set(self.data) - self.used)
        if unknown:
            known = ", ".join(sorted(self.used)) or "none"
            raise self.fail(unknown[0], f"unknown key (known keys here: {known})")


def _plain_number(value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"expected a number, got {type(value).__name__} {value!r}")
    return float(value)


def as_array(
    value: Any,
    shape: tuple[int | None, ...],
    fail: Callable[[str], WeldoptError],
    *,
    max_abs: float | None = None,
) -> np.ndarray:
    """Convert nested lists to a finite float array of ``shape``; ``fail(msg)`` builds the error.

    With ``max_abs`` every element's magnitude must be at most that.
    """
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError, OverflowError, RecursionError):
        raise fail(f"expected numbers in an array of shape {_fmt(shape)}") from None
    if arr.ndim != len(shape) or any(
        n is not None and n != m for n, m in zip(shape, arr.shape, strict=False)
    ):
        raise fail(f"expected shape {_fmt(shape)}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(arr))[0])
        raise fail(f"non-finite value at index {list(idx)}")
    if max_abs is not None and arr.size and np.max(np.abs(arr)) > max_abs:
        idx = tuple(int(i) for i in np.argwhere(np.abs(arr) > max_abs)[0])
        raise fail(f"{_too_big(float(arr[idx]), max_abs)} at index {list(idx)}")
    return arr


def number_problem(
    x: float,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    max_abs: float | None = None,
    written: Any = None,
) -> str | None:
    """What is wrong with the number ``x`` under a reader's rules, or ``None`` when nothing is.

    The one rule book of the robot file, the task file and the URDF reader: finite, optionally
    ``> 0`` or ``>= 0``, and at most ``max_abs`` in magnitude (e.g.
    :data:`~weldopt.ceilings.MAX_COORDINATE` [m]).

    Args:
        x: The value.
        positive: It must be > 0.
        nonnegative: It must be >= 0.
        max_abs: The largest magnitude allowed.
        written: The value as written (for the "must be finite" message; default ``x``).
    """
    if not math.isfinite(x):
        return f"must be finite, got {x if written is None else written!r}"
    if positive and not x > 0.0:
        return f"must be > 0, got {x:g}"
    if nonnegative and not x >= 0.0:
        return f"must be >= 0, got {x:g}"
    if max_abs is not None and abs(x) > max_abs:
        return _too_big(x, max_abs)
    return None


def _too_big(x: float, max_abs: float) -> str:
    hint = (
        " (coordinates and lengths are in metres; MAX_COORDINATE)"
        if max_abs == MAX_COORDINATE
        else ""
    )
    return f"{x:g} is out of range: the magnitude must be at most {max_abs:g}{hint}"


def _fmt(shape: tuple[int | None, ...]) -> str:
    return "(" + ", ".join("N" if n is None else str(n) for n in shape) + ")"
