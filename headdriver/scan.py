"""A decoded measurement: points in the head frame with normals and per-point quality."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, cast

import numpy as np

PLY_FIELDS = (
    ("x", "f4"),
    ("y", "f4"),
    ("z", "f4"),
    ("nx", "f4"),
    ("ny", "f4"),
    ("nz", "f4"),
    ("modulation", "f4"),
    ("sigma_mm", "f4"),
    ("camera", "u1"),
    ("px", "u2"),
    ("py", "u2"),
)
COLOUR_FIELDS = (("cielab_l", "f4"), ("cielab_a", "f4"), ("cielab_b", "f4"))
LAB_NAMES = tuple(name for name, _ in COLOUR_FIELDS)


@dataclass(frozen=True)
class Scan:
    """``points`` (n, 3) float32 mm, head frame; ``normals`` (n, 3) float32 unit (NaN where
    unknown); ``modulation`` (n,) DN; ``sigma_mm`` (n,) predicted 1-sigma error along the
    camera ray from the phase noise; ``camera`` (n,) uint8; ``pixel`` (n, 2) uint16 (x, y);
    ``lab`` (n, 3) float32 CIELab (D65, 2 deg; NaN where no colour), or None before colour."""

    points: np.ndarray
    normals: np.ndarray
    modulation: np.ndarray
    sigma_mm: np.ndarray
    camera: np.ndarray
    pixel: np.ndarray
    metadata: dict = field(default_factory=dict)
    lab: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.points)

    def with_colour(self, lab: np.ndarray) -> Scan:
        """The same scan with per-point CIELab ``lab`` (n, 3)."""
        if np.shape(lab) != (len(self), 3):
            raise ValueError(f"lab must be ({len(self)}, 3), got {np.shape(lab)}")
        return replace(self, lab=np.asarray(lab, dtype=np.float32))

    def _fields(self) -> tuple[tuple[str, str], ...]:
        return PLY_FIELDS + (COLOUR_FIELDS if self.lab is not None else ())

    def save_ply(self, path: Path | str) -> Path:
        """Binary little-endian PLY with every field; written atomically."""
        path = Path(path)
        fields = self._fields()
        table = np.empty(len(self), dtype=[(name, "<" + kind) for name, kind in fields])
        for k, name in enumerate("xyz"):
            table[name] = self.points[:, k]
            table["n" + name] = self.normals[:, k]
        table["modulation"], table["sigma_mm"], table["camera"] = (
            self.modulation,
            self.sigma_mm,
            self.camera,
        )
        table["px"], table["py"] = self.pixel[:, 0], self.pixel[:, 1]
        if self.lab is not None:
            for k, (name, _) in enumerate(COLOUR_FIELDS):
                table[name] = self.lab[:, k]
        types = {"f4": "float", "u1": "uchar", "u2": "ushort"}
        header = [
            "ply",
            "format binary_little_endian 1.0",
            "comment scancell scan, head frame, mm",
            f"element vertex {len(self)}",
            *[f"property {types[k]} {n}" for n, k in fields],
            "end_header",
        ]
        partial = path.with_name(path.name + ".partial")
        with open(partial, "wb") as handle:
            handle.write(("\n".join(header) + "\n").encode())
            handle.write(table.tobytes())
        partial.replace(path)
        return path

    @classmethod
    def load_ply(cls, path: Path | str) -> Scan:
        """The scan :meth:`save_ply` wrote to ``path``."""
        points, normals, modulation, sigma, camera, px, py, lab = read_ply_columns(
            path,
            ("x", "y", "z"),
            ("nx", "ny", "nz"),
            ("modulation",),
            ("sigma_mm",),
            ("camera",),
            ("px",),
            ("py",),
            LAB_NAMES,
        )
        # every field but colour is in every scan's layout, so only ``lab`` can be None
        assert points is not None and normals is not None and modulation is not None
        assert sigma is not None and camera is not None and px is not None and py is not None
        return cls(points, normals, modulation, sigma, camera, np.stack([px, py], axis=1), lab=lab)


def read_ply_columns(path: Path | str, *groups: tuple[str, ...]) -> list[np.ndarray | None]:
    """Columns of the scan :meth:`Scan.save_ply` wrote to ``path``, without reading the rest:
    per group of consecutive fields of one type (such as ("x", "y", "z")) an (n, k) array, an
    (n,) one for a single field, None where the file lacks the fields (colour before colour).
    Each is copied out of the packed rows as bytes (the rows are unaligned, and numpy gathers
    unaligned fields one by one, which is slow)."""
    data = Path(path).read_bytes()
    end = data.index(b"end_header\n") + len(b"end_header\n")
    header = data[:end].decode().splitlines()
    count = int(next(line.split()[2] for line in header if line.startswith("element vertex")))
    coloured = any(line.endswith(" cielab_l") for line in header)
    layout = np.dtype(
        [(name, "<" + kind) for name, kind in PLY_FIELDS + (COLOUR_FIELDS if coloured else ())]
    )
    if len(data) - end < count * layout.itemsize:
        raise ValueError(
            f"{path}: {len(data) - end} bytes of points where its header promises {count} points "
            f"({count * layout.itemsize} bytes): the file is cut short; "
            "restore it from the archive's backup"
        )
    rows = np.frombuffer(data, dtype=np.uint8, count=count * layout.itemsize, offset=end).reshape(
        count, layout.itemsize
    )

    fields = layout.fields
    assert fields is not None  # a structured dtype always has fields

    def column(names: tuple[str, ...]) -> np.ndarray | None:
        if names[0] not in fields:
            return None
        # a field is (dtype, offset), or (dtype, offset, title) where it has a title: none has
        kind, offset = cast("tuple[np.dtype[Any], int]", fields[names[0]])
        if any(fields[name] != (kind, offset + k * kind.itemsize) for k, name in enumerate(names)):
            raise ValueError(f"{names} are not consecutive fields of one type in a scan's PLY")
        block = np.ascontiguousarray(rows[:, offset : offset + len(names) * kind.itemsize]).view(
            kind
        )
        return block.reshape(count, len(names)) if len(names) > 1 else block.reshape(count)

    return [column(names) for names in groups]
