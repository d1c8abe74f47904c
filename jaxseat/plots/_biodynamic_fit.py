"""The figure of a biodynamic fit: per target quantity its modulus (with the published range where
the data give one) and phase, data against fit and start, and the log-modulus residuals."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._common import pyplot, save_png

_LABELS = {
    "apparent_mass": "apparent mass (kg)",
    "normalized_apparent_mass": "normalized apparent mass (1)",
    "impedance": "impedance (N s/m)",
    "sth": "seat-to-head transmissibility (1)",
    "transmissibility": "seat transmissibility (1)",
}


def plot_biodynamic_fit(result, path: str | Path) -> Path:
    """Write the PNG of a ``FitResult`` of biodynamic targets; returns the path."""
    plt = pyplot()
    d = result.data
    groups = sorted({(str(q), str(a)) for q, a in zip(d["quantity"], d["axis"], strict=True)})
    fig, axes = plt.subplots(3, len(groups), figsize=(5.0 * len(groups), 9.0), squeeze=False, sharex=True)
    for col, (q, a) in enumerate(groups):
        s = np.flatnonzero((d["quantity"] == q) & (d["axis"] == a))
        s = s[np.argsort(d["freq_hz"][s])]
        f = d["freq_hz"][s]
        ax_m, ax_p, ax_r = axes[:, col]
        if np.any(np.isfinite(d["lower"][s])):
            ax_m.fill_between(f, d["lower"][s], d["upper"][s], color="0.85", label="published range")
        ax_m.plot(f, d["modulus"][s], "k-", lw=2.0, label="target")
        ax_m.plot(f, result.fitted["modulus"][s], "C0-", label="fit")
        ax_m.plot(f, result.initial["modulus"][s], "C1:", label="start")
        ax_m.set_ylabel(_LABELS.get(q, q))
        ax_m.set_title(f"{q} ({a})")
        ax_m.legend(fontsize=8)
        ax_p.plot(f, d["phase_deg"][s], "k-", lw=2.0)
        ax_p.plot(f, result.fitted["phase_deg"][s], "C0-")
        ax_p.plot(f, result.initial["phase_deg"][s], "C1:")
        ax_p.set_ylabel("phase (deg)")
        ax_r.plot(f, np.log(result.fitted["modulus"][s] / d["modulus"][s]), "C0-")
        ax_r.axhline(0.0, color="k", lw=0.8)
        ax_r.set_ylabel("ln(fit / target)")
        ax_r.set_xlabel("frequency (Hz)")
        for ax in (ax_m, ax_p, ax_r):
            ax.grid(alpha=0.3)
    fig.suptitle(f"{result.model}: fit to {', '.join(q for q, _ in groups)}")
    fig.tight_layout()
    return save_png(fig, path, dpi=110)
