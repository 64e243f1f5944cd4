"""Reading and checking the fields of a TOML file (a site or a hardware file), with errors
that name the file, the field and the rule."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


class FileFieldError(ValueError):
    """A file is malformed. The message names the file, the field and what is allowed."""

    def __init__(self, path: Path | str, field: str, problem: str) -> None:
        super().__init__(f"{path}: {field}: {problem}")
        self.path = str(path)
        self.field = field


class Fields:
    """A table of a TOML file with its dotted location, for precise error messages; every
    error is a ``error`` (a :class:`FileFieldError`) naming the file and the field."""

    def __init__(
        self, path: Path | str, where: str, table: Any, error: type[FileFieldError] = FileFieldError
    ) -> None:
        if not isinstance(table, dict):
            raise error(
                path, where or "(top level)", f"must be a table, got {type(table).__name__}"
            )
        self.path, self.where, self.table, self._error = path, where, table, error
        self._used: set[str] = set()

    def _name(self, key: str) -> str:
        return f"{self.where}.{key}" if self.where else key

    def error(self, key: str, problem: str) -> FileFieldError:
        return self._error(self.path, self._name(key), problem)

    def get(self, key: str, default: Any = ..., *, required: bool = False) -> Any:
        self._used.add(key)
        if key in self.table:
            return self.table[key]
        if required or default is ...:
            raise self.error(key, "is missing (required)")
        return default

    def text(self, key: str, default: Any = ...) -> str:
        value = self.get(key, default)
        if not isinstance(value, str) or not value.strip():
            raise self.error(key, f"must be a non-empty string, got {value!r}")
        return value

    def number(
        self, key: str, default: Any = ..., *, low: float | None = None, high: float | None = None
    ) -> float:
        value = self.get(key, default)
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise self.error(key, f"must be a number, got {value!r}")
        if (low is not None and value < low) or (high is not None and value > high):
            raise self.error(key, f"must be between {low} and {high}, got {value}")
        return float(value)

    def integer(self, key: str, default: Any = ..., *, low: int | None = None) -> int:
        value = self.get(key, default)
        if (
            isinstance(value, bool)
            or not isinstance(value, int)
            or (low is not None and value < low)
        ):
            raise self.error(
                key, f"must be an integer{f' >= {low}' if low is not None else ''}, got {value!r}"
            )
        return value

    def numbers(
        self, key: str, count: int | None = None, default: Any = ..., *, low: float | None = None
    ) -> tuple[float, ...]:
        value = self.get(key, default)
        ok = (
            isinstance(value, Sequence)
            and not isinstance(value, str)
            and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
        )
        if not ok or (count is not None and len(value) != count) or not value:
            size = f"{count} numbers" if count else "a non-empty list of numbers"
            raise self.error(key, f"must be {size}, got {value!r}")
        if low is not None and min(value) < low:
            raise self.error(key, f"values must be >= {low}, got {value!r}")
        return tuple(float(v) for v in value)

    def interval(self, key: str, low: float, high: float) -> tuple[float, float]:
        start, stop = self.numbers(key, 2)
        if not low <= start < stop <= high:
            raise self.error(
                key,
                f"must be [start, stop] with {low} <= start < stop <= {high}, got {[start, stop]}",
            )
        return start, stop

    def unit_vector(self, key: str) -> np.ndarray:
        vector = np.array(self.numbers(key, 3))
        length = float(np.linalg.norm(vector))
        if abs(length - 1.0) > 1e-6:
            raise self.error(key, f"must be a unit vector (length 1), got length {length:.6g}")
        return vector

    def table_list(self, key: str, *, required: bool = True) -> list[Fields]:
        value = self.get(key, [] if not required else ...)
        if not isinstance(value, list) or (required and not value):
            raise self.error(key, "must be a non-empty array of tables ([[...]])")
        return [
            Fields(self.path, f"{self._name(key)}[{i}]", item, self._error)
            for i, item in enumerate(value)
        ]

    def sub(self, key: str) -> Fields:
        return Fields(self.path, self._name(key), self.get(key, {}), self._error)

    def reject_unknown(self) -> None:
        unknown = sorted(set(self.table) - self._used)
        if unknown:
            raise self.error(
                unknown[0], f"unknown field (known here: {', '.join(sorted(self._used))})"
            )
