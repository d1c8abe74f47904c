"""Write the shipped reference biodynamic curves, ``jaxseat/data/biodynamics/*.csv``.

Each curve is evaluated from a published closed-form expression on 0.5-20 Hz in 0.1 Hz steps,
checked against the values its source quotes (the script stops on a mismatch), and written with
its citation in the file's ``#`` comment lines:

- ``iso5982_sth_mean``: ISO 5982:2001 seat-to-head transmissibility, idealized mean, vertical;
- ``fairley_griffin_1989_normalized_apparent_mass``: single-degree-of-freedom representation of
  the normalized vertical apparent mass measured by Fairley & Griffin (1989).

Run from the repository root: ``python experiments/make_biodynamic_targets.py [OUT_DIR]``. The
output is deterministic (moduli rounded to 1e-6, phases to 1e-3 deg), so running it again
reproduces the shipped files byte for byte.
"""

import sys
from pathlib import Path

import numpy as np

from jaxseat.io import write_biodynamic_csv

OUT_DIR = Path(__file__).resolve().parents[1] / "jaxseat" / "data" / "biodynamics"
FREQ_HZ = np.arange(5, 201) / 10.0  # 0.5 ... 20.0 Hz, 0.1 Hz steps
SCRIPT = "experiments/make_biodynamic_targets.py"

# ISO 5982:2001 Annex C, seat-to-head transmissibility: H(s) = K prod(s^2 + A s + B) / prod(s^2 + C s + D)
# with s = j f, f in Hz
ISO_K = 275.0
ISO_A = (13.16, 4.24, 3.62)
ISO_B = (149.65, 38.0, 9.83)
ISO_C = (28.21, 10.69, 3.67, 3.78)
ISO_D = (324.0, 121.0, 30.25, 12.96)

# Fairley & Griffin (1989), SDOF fit of the mean normalized apparent mass
FG_F0_HZ = 5.0
FG_ZETA = 0.475


def iso5982_sth(f_hz) -> np.ndarray:
    """ISO 5982:2001 idealized mean seat-to-head transmissibility (complex, 1) at ``f_hz`` (Hz)."""
    s = 1j * np.asarray(f_hz, dtype=float)
    num = np.prod([s * s + a * s + b for a, b in zip(ISO_A, ISO_B, strict=True)], axis=0)
    den = np.prod([s * s + c * s + d for c, d in zip(ISO_C, ISO_D, strict=True)], axis=0)
    return ISO_K * num / den


def fairley_griffin_normalized_apparent_mass(f_hz) -> np.ndarray:
    """M(f)/M(0) (complex, 1) of the SDOF base-driven model, f0 = 5 Hz, zeta = 0.475, no seat mass."""
    r = np.asarray(f_hz, dtype=float) / FG_F0_HZ
    return (1 + 2j * FG_ZETA * r) / (1 - r * r + 2j * FG_ZETA * r)


def _expect(what: str, got: float, want: float, tol: float) -> None:
    if not abs(got - want) <= tol:
        raise AssertionError(f"{what}: evaluated {got:.4f}, the source gives {want} (tolerance {tol})")


def _peak(fn, lo: float = 0.1, hi: float = 20.0, step: float = 1e-4) -> tuple[float, float]:
    """(frequency in Hz, modulus) of the largest modulus of ``fn`` on a fine grid."""
    f = np.arange(round(lo / step), round(hi / step) + 1) * step
    m = np.abs(fn(f))
    i = int(np.argmax(m))
    return float(f[i]), float(m[i])


def check_iso5982_sth() -> dict:
    """Compare the transfer function with the values quoted with it; returns them."""
    mods = {0.0: 1.000, 2.0: 1.074, 4.0: 1.472, 5.0: 1.465, 6.0: 1.262, 10.0: 0.962, 20.0: 0.495}
    phases = {4.0: -17.3, 5.0: -34.6, 10.0: -66.1, 20.0: -108.1}
    for f, want in mods.items():
        _expect(f"ISO 5982 |H| at {f} Hz", float(np.abs(iso5982_sth(f))), want, 5e-4)
    for f, want in phases.items():
        _expect(f"ISO 5982 phase at {f} Hz (deg)", float(np.degrees(np.angle(iso5982_sth(f)))), want, 0.05)
    f_pk, m_pk = _peak(iso5982_sth)
    _expect("ISO 5982 peak frequency (Hz)", f_pk, 4.48, 0.005)
    _expect("ISO 5982 peak |H|", m_pk, 1.502, 5e-4)
    return {"modulus": mods, "phase_deg": phases, "peak": (f_pk, m_pk)}


def check_fairley_griffin() -> dict:
    """Check the SDOF curve's peak and phases against the values stated for it; returns them."""
    fn = fairley_griffin_normalized_apparent_mass
    f_pk, m_pk = _peak(fn)
    _expect("Fairley & Griffin peak frequency (Hz)", f_pk, 4.32, 0.01)
    _expect("Fairley & Griffin peak modulus", m_pk, 1.51, 0.005)
    phases = {5.0: -46.5, 10.0: -85.0}
    for f, want in phases.items():
        _expect(f"Fairley & Griffin phase at {f} Hz (deg)", float(np.degrees(np.angle(fn(f)))), want, 0.5)
    return {"phase_deg": phases, "peak": (f_pk, m_pk), "at_0.5_hz": float(np.abs(fn(0.5)))}


def _table(h: np.ndarray, quantity: str) -> dict:
    n = FREQ_HZ.size
    return {
        "freq_hz": FREQ_HZ,
        "quantity": [quantity] * n,
        "axis": ["z"] * n,
        "modulus": np.round(np.abs(h), 6),
        "phase_deg": np.round(np.degrees(np.angle(h)), 3),
    }


ISO_COMMENTS = (
    "ISO 5982:2001 seat-to-head transmissibility (STH), vertical (z): idealized mean (target) curve.",
    "Source: ISO 5982:2001, Annex C, transfer function approximating the weighted mean (target) values:",
    "  H(s) = K (s^2 + A1 s + B1)(s^2 + A2 s + B2)(s^2 + A3 s + B3)",
    "         / ((s^2 + C1 s + D1)(s^2 + C2 s + D2)(s^2 + C3 s + D3)(s^2 + C4 s + D4)),",
    "  s = j f with f in Hz (not rad/s); K = 275; A = 13.16, 4.24, 3.62; B = 149.65, 38.0, 9.83;",
    "  C = 28.21, 10.69, 3.67, 3.78; D = 324, 121, 30.25, 12.96.",
    "Caveat: the constants come from one public transcription of the standard, said to be checked",
    "against its Table 3; treat them as one source. ISO 5982:2001 was withdrawn in 2019 and superseded",
    "by ISO 5982:2019.",
    "Columns: modulus = |H| (1); phase_deg = arg H (deg, negative: the head lags the seat);",
    "0.5-20 Hz in 0.1 Hz steps. |H(0)| = 1.000; peak |H| = 1.502 at 4.48 Hz.",
    "Conditions of the standard's values: subjects of 49-93 kg, erect posture, rigid flat seat without",
    "backrest, feet supported and vibrated with the seat, sinusoidal or broad-band random vertical",
    "vibration up to about 5 m/s^2 r.m.s. (unweighted).",
    f"Generated by {SCRIPT}; do not edit by hand.",
)

FG_COMMENTS = (
    "Normalized vertical apparent mass of the seated body, M(f)/M(0): single-degree-of-freedom",
    "representation of the mean of 60 subjects (24 men, 24 women, 12 children) measured by",
    "Fairley, T.E. and Griffin, M.J. (1989), The apparent mass of the seated human body: vertical",
    "vibration. Journal of Biomechanics 22(2), 81-94.",
    "Model: M(f)/M(0) = (1 + 2j zeta r) / (1 - r^2 + 2j zeta r), r = f/f0, f0 = 5 Hz (31.4 rad/s),",
    "zeta = 0.475; the mass fixed to the seat is taken as zero, which gives the largest peak.",
    "The SDOF parameters are a handbook summary of the measured mean (Biomedical Engineering and",
    "Design Handbook, Vol. 1, McGraw-Hill, chapter 'Vibration, mechanical shock, and impact', Fig. 11.7),",
    "not the measured curve itself.",
    "Normalization: by the model's static value M(0). Fairley and Griffin normalized each subject by",
    "the apparent mass at 0.5 Hz; the model's value there is 1.010.",
    "Level: the measured resonance falls from about 6 Hz to about 4 Hz as the r.m.s. acceleration",
    "rises from 0.25 to 2.0 m/s^2, so this is a mid-level curve.",
    "Conditions: legs supported so that they move in phase with the seat; no backrest.",
    "Columns: modulus (1); phase_deg (deg, force relative to the seat acceleration); 0.5-20 Hz in",
    "0.1 Hz steps. Peak 1.51 at 4.32 Hz.",
    f"Generated by {SCRIPT}; do not edit by hand.",
)


def curves() -> dict[str, tuple[dict, tuple[str, ...]]]:
    """File name (without ``.csv``) -> (biodynamic table, comment lines), after the checks."""
    check_iso5982_sth()
    check_fairley_griffin()
    return {
        "iso5982_sth_mean": (_table(iso5982_sth(FREQ_HZ), "sth"), ISO_COMMENTS),
        "fairley_griffin_1989_normalized_apparent_mass": (
            _table(fairley_griffin_normalized_apparent_mass(FREQ_HZ), "normalized_apparent_mass"),
            FG_COMMENTS,
        ),
    }


def main(out_dir: str | Path = OUT_DIR) -> dict[str, Path]:
    """Write every curve into ``out_dir``; returns name -> path."""
    return {
        name: write_biodynamic_csv(table, Path(out_dir) / f"{name}.csv", comments)
        for name, (table, comments) in curves().items()
    }


if __name__ == "__main__":
    for name, path in main(*sys.argv[1:2]).items():
        print(f"{name}: {path}")
