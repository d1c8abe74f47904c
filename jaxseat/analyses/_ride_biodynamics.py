"""Biodynamic quantities of a frequency response: normalized apparent mass and its resonance against
the excitation level.

The apparent mass is the vertical force on the occupant over the base acceleration. A dataset that
holds it (``apparent_mass``, kg) is used as it is. A single-output dataset of the relative
displacement ``x`` of a mass on a moving base (harmonic-1 ``amplitude``/``phase`` about a base
acceleration ``a sin ωt``) gives it in closed form: the force on the mass is m times its absolute
acceleration, so ``M/m = (−ω² X − i a)/(−i a) = 1 − i ω² X / a`` with X the complex displacement
amplitude and a = ``accel_g`` · g. Normalized by its low-frequency value (m), the apparent mass reads
1 at 0 Hz for both.
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from ..engine import G
from ._peaks import find_peaks


def normalized_apparent_mass(ds: xr.Dataset) -> xr.DataArray:
    """|M(f)| / M(0) (1): from ``apparent_mass`` (divided by its value at the lowest frequency), or
    from a relative-displacement response (see the module docstring).

    Raises:
        ValueError: the dataset has neither ``apparent_mass`` nor a single-output ``amplitude``
            with ``phase`` and ``accel_g``.
    """
    if "apparent_mass" in ds:
        am = ds["apparent_mass"]
        out = am / am.isel(freq_hz=0)
    elif {"amplitude", "phase"} <= set(ds.data_vars) and "accel_g" in ds.coords and "output" not in ds.dims:
        x = ds["amplitude"].sel(harmonic=1) * np.exp(1j * ds["phase"].sel(harmonic=1))
        omega = 2 * np.pi * ds["freq_hz"]
        out = np.abs(1.0 - 1j * omega**2 * x / (ds["accel_g"] * G))
    else:
        raise ValueError(
            "normalized_apparent_mass needs 'apparent_mass', or a single-output relative displacement "
            "'amplitude'/'phase' with an 'accel_g' coordinate (a frequency-response Dataset)"
        )
    return out.rename("normalized_apparent_mass").assign_attrs(
        units="1", long_name="apparent mass / its low-frequency value"
    )


def resonance_vs_level(ds: xr.Dataset, level: str = "accel_g", band: tuple[float, float] | None = None):
    """Frequency (Hz) of the largest peak of the normalized apparent mass per excitation level (and
    per every other dimension but ``freq_hz``), refined by the vertex of the parabola through the
    log values at the peak sample and its neighbours; NaN where the curve has no interior peak."""
    nam = normalized_apparent_mass(ds)
    if level not in nam.dims:
        raise ValueError(
            f"resonance_vs_level: the dataset has no {level!r} dimension (dims {dict(nam.sizes)})"
        )

    f = ds["freq_hz"].values

    def peak(v):
        p = find_peaks(f, v, n=None, band=band)
        if not p:
            return np.nan
        i = max(p, key=lambda d: d["value"])["index"]
        if not 0 < i < f.size - 1:
            return f[i]
        y0, y1, y2 = np.log(v[i - 1 : i + 2])  # vertex of the parabola through the log values
        den = y0 - 2.0 * y1 + y2
        delta = 0.5 * (y0 - y2) / den if den < 0 else 0.0
        return f[i] + np.clip(delta, -0.5, 0.5) * 0.5 * (f[i + 1] - f[i - 1])

    out = xr.apply_ufunc(peak, nam, input_core_dims=[["freq_hz"]], vectorize=True)
    return out.rename("resonance_hz").assign_attrs(units="Hz", long_name="apparent-mass resonance frequency")
