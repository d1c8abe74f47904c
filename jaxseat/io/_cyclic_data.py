"""Files of the foam identification: cyclic-test records (CSV) in, a ``[foam]`` table (TOML) out.

CSV format: a header row naming the columns, then one sample per row. Required columns
``time_s`` (s), ``strain`` (compression > 0, dimensionless) and ``stress_pa`` (Pa); other columns are
ignored, blank lines and lines starting with ``#`` are skipped. The TOML written by
``write_foam_toml`` has the layout of ``configs/foam/table1.toml`` and loads with
``foam = { file = "..." }`` in a run config.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np

from ..foam import FoamParams, find_cycles
from ._config import ConfigError

COLUMNS = ("time_s", "strain", "stress_pa")
MIN_SAMPLES = 20


class CyclicDataError(ConfigError):
    """A cyclic-test record that cannot be used (a ``ConfigError``, so the CLI reports it)."""


def read_cyclic_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Read a cyclic compression record; returns (time in s, strain, stress in Pa) as float arrays.

    Raises:
        CyclicDataError: missing file or header, a missing required column, a non-numeric or
            non-finite value (row and column named), time not strictly increasing, fewer than
            20 samples, or a strain history that never reverses (no unloading branch).
    """
    path = Path(path)
    if not path.exists():
        raise CyclicDataError(f"cyclic data: no such file {str(path)!r}")
    with open(path, newline="") as fh:
        rows = [
            (n, row)
            for n, row in enumerate(csv.reader(fh), start=1)
            if row and any(c.strip() for c in row) and not row[0].lstrip().startswith("#")
        ]
    if not rows:
        raise CyclicDataError(
            f"cyclic data {str(path)!r} is empty; expected a header row {','.join(COLUMNS)}"
        )
    header_line, header = rows[0]
    names = [c.strip().lower() for c in header]
    if all(_is_number(c) for c in header):
        raise CyclicDataError(
            f"cyclic data {str(path)!r}: line {header_line} is numeric but a header row is required; "
            f"add the line '{','.join(COLUMNS)}' at the top"
        )
    missing = [c for c in COLUMNS if c not in names]
    if missing:
        raise CyclicDataError(
            f"cyclic data {str(path)!r}: missing column(s) {', '.join(repr(c) for c in missing)} in the "
            f"header on line {header_line} ({','.join(names)}); the header must name {','.join(COLUMNS)} "
            "(units s, 1, Pa)"
        )
    idx = [names.index(c) for c in COLUMNS]
    data = np.empty((len(rows) - 1, 3))
    for r, (line, row) in enumerate(rows[1:]):
        for j, (col, i) in enumerate(zip(COLUMNS, idx, strict=True)):
            cell = row[i].strip() if i < len(row) else ""
            try:
                value = float(cell)
            except ValueError:
                raise CyclicDataError(
                    f"cyclic data {str(path)!r}, line {line}: column '{col}' has {cell!r}, not a number"
                ) from None
            if not math.isfinite(value):
                raise CyclicDataError(f"cyclic data {str(path)!r}, line {line}: column '{col}' is {cell!r}")
            data[r, j] = value
    time, strain, stress = data.T
    check_cyclic_record(time, strain, stress, where=f"cyclic data {str(path)!r}")
    return time, strain, stress


def _is_number(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def check_cyclic_record(time, strain, stress, where: str = "cyclic data") -> None:
    """Raise ``CyclicDataError`` unless the record can go into the two-stage fit."""
    time = np.asarray(time, float)
    if time.size < MIN_SAMPLES:
        raise CyclicDataError(f"{where}: {time.size} samples; the fit needs at least {MIN_SAMPLES}")
    bad = np.flatnonzero(np.diff(time) <= 0)
    if bad.size:
        i = int(bad[0])
        raise CyclicDataError(
            f"{where}: column 'time_s' is not strictly increasing: data row {i + 2} has {time[i + 1]!r} s "
            f"after {time[i]!r} s; sort the rows by time and drop repeated times"
        )
    if not find_cycles(strain):
        raise CyclicDataError(
            f"{where}: column 'strain' never reverses, so there is no unloading branch; the record must hold "
            "at least one loading (strain rising) branch followed by unloading (strain falling)"
        )


def write_cyclic_csv(path: str | Path, time, strain, stress) -> Path:
    """Write a record in the format ``read_cyclic_csv`` reads (full float64 precision)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    data = np.column_stack([np.asarray(x, float) for x in (time, strain, stress)])
    np.savetxt(path, data, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.17g")
    return path


def _toml_list(x) -> str:
    return "[" + ", ".join(_toml_float(v) for v in np.asarray(x, float).ravel()) + "]"


def _toml_float(v) -> str:
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"cannot write a non-finite foam parameter ({v!r})")
    return repr(v)  # shortest round-trip form, always with '.' or an exponent (a TOML float)


def write_foam_toml(foam: FoamParams, path: str | Path, comment: str = "") -> Path:
    """Write ``foam`` as a ``[foam]`` table (k, a, alpha, strain_max) with ``comment`` as a header.

    Values are written at full precision, so the polynomial (whose coefficients cancel strongly)
    is reproduced exactly. Load it with ``{"foam": {"file": str(path)}}`` in a run config.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    lines = [f"# {c}".rstrip() for c in comment.splitlines()] if comment else []
    lines += [
        "# Units: Pa for k and a, 1/s for alpha.",
        "[foam]",
        f"k = {_toml_list(foam.k)}  # Pa, k1 first",
        f"a = {_toml_list(foam.a)}  # Pa, Prony moduli",
        f"alpha = {_toml_list(foam.alpha)}  # 1/s, Prony decay rates",
        f"strain_max = {_toml_float(foam.strain_max)}  # valid polynomial range",
    ]
    path.write_text("\n".join(lines) + "\n")
    return path
