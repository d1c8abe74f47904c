"""Occupants of other sizes: segment masses, lengths, centres of mass and inertias from a total body
mass M (kg) and a stature H (m).

``proportions="winter"`` uses standard anthropometric ratios:

- segment masses and centre-of-mass positions and radii of gyration from the segment table of
  Winter's "Biomechanics and Motor Control of Human Movement" (after Dempster): thigh 0.100 M,
  centre of mass 0.433 of its length from the hip, radius of gyration 0.323; foot and leg 0.061 M,
  0.606 from the knee along knee-to-ankle, 0.416; head and neck 0.081 M at the ear canal, 0.495;
  head, arms and trunk (HAT) 0.678 M, 0.626 of the hip-to-shoulder length from the hip, 0.496;
- segment lengths from Drillis and Contini's fractions of the stature (as drawn in Winter): hip
  (greater trochanter) 0.530 H, knee 0.285 H, ankle 0.039 H, shoulder 0.818 H, chin 0.870 H.

The model's torso is HAT without the head (both arms folded in, as on the mannequin), from the hip
to the chin (0.340 H); its centre of mass and inertia are HAT's less the head's, all centres taken
on the torso axis. Femur: both thighs, hip to knee (0.245 H). Shin: both legs with the feet, knee
to sole (0.285 H). Head: chin to vertex (0.130 H), its centre half-way, radius of gyration 0.495 of
the neck-to-centre distance. Without a head the model carries 0.919 M, like the headless mannequin.

``proportions="mannequin"`` scales the paper's mannequin (Table 2 and the default head) isometrically:
masses ∝ M, lengths ∝ H, inertias ∝ M H², from M = 65.2 kg (its segments and the default head) and
H = 1.830 m (the stature its hip-to-neck torso implies, 0.6223 m / 0.340).

Presets: the sizes of the Hybrid III dummy family, which were chosen from US adult anthropometric
surveys: 5th-percentile female 49 kg, 1.52 m; 50th-percentile male 78 kg, 1.75 m; 95th-percentile
male 101 kg, 1.88 m.
"""

from __future__ import annotations

import numpy as np

from ._mannequin import (
    COM_FRACTION,
    HEAD_COM_FRACTION,
    HEAD_INERTIA,
    HEAD_LENGTH,
    HEAD_MASS,
    HEAD_MASS_FRACTION,
    MANNEQUIN_MASS,
    TABLE2_INERTIA,
    TABLE2_LENGTH,
    TABLE2_MASS,
)

MASS_RANGE = (40.0, 120.0)  # kg
STATURE_RANGE = (1.45, 1.95)  # m
PRESETS = {"female_5th": (49.0, 1.52), "male_50th": (78.0, 1.75), "male_95th": (101.0, 1.88)}
PROPORTIONS = ("winter", "mannequin")
SEGMENTS = ("torso", "femur", "shin")

# Drillis and Contini heights as fractions of the stature
HIP, KNEE, ANKLE, SHOULDER, CHIN = 0.530, 0.285, 0.039, 0.818, 0.870
HEAD_HEIGHT = 1.0 - CHIN
# Winter (after Dempster): mass fraction, centre of mass from the proximal end, radius of gyration
THIGH = (0.100, 0.433, 0.323)
FOOT_AND_LEG = (0.061, 0.606, 0.416)
HEAD_AND_NECK = (HEAD_MASS_FRACTION, 1.000, 0.495)
HAT = (0.678, 0.626, 0.496)

MANNEQUIN_BODY_MASS = MANNEQUIN_MASS + HEAD_MASS  # kg, 65.2
MANNEQUIN_STATURE = TABLE2_LENGTH[0] / (CHIN - HIP)  # m, 1.830


def _check_body(mass: float, stature: float) -> None:
    for name, value, (lo, hi), unit in (
        ("occupant.body.mass", mass, MASS_RANGE, "kg"),
        ("occupant.body.stature", stature, STATURE_RANGE, "m"),
    ):
        if not (np.isfinite(value) and lo <= value <= hi):
            raise ValueError(
                f"{name} = {value:g} {unit} is outside {lo:g}-{hi:g} {unit}, the adult range the "
                "anthropometric ratios are meant for; give per-segment occupant values instead"
            )


def _winter(mass: float, stature: float) -> dict[str, float]:
    m, h = mass, stature
    # HAT less the head, all centres on the torso axis (heights above the hip, m)
    m_hat, z_hat = HAT[0] * m, HAT[1] * (SHOULDER - HIP) * h
    i_hat = m_hat * (HAT[2] * (SHOULDER - HIP) * h) ** 2
    head_len = HEAD_HEIGHT * h
    m_head, z_head = HEAD_AND_NECK[0] * m, (CHIN - HIP) * h + 0.5 * head_len
    i_head = m_head * (HEAD_AND_NECK[2] * 0.5 * head_len) ** 2
    m_torso = m_hat - m_head
    z_torso = (m_hat * z_hat - m_head * z_head) / m_torso
    i_torso = i_hat + m_hat * (z_hat - z_torso) ** 2 - i_head - m_head * (z_head - z_torso) ** 2
    len_torso, len_femur, len_shin = (CHIN - HIP) * h, (HIP - KNEE) * h, KNEE * h
    leg = (KNEE - ANKLE) * h  # knee to ankle, the length Winter's foot-and-leg ratios refer to
    return {
        "mass_torso": m_torso,
        "mass_femur": 2 * THIGH[0] * m,
        "mass_shin": 2 * FOOT_AND_LEG[0] * m,
        "inertia_torso": i_torso,
        "inertia_femur": 2 * THIGH[0] * m * (THIGH[2] * len_femur) ** 2,
        "inertia_shin": 2 * FOOT_AND_LEG[0] * m * (FOOT_AND_LEG[2] * leg) ** 2,
        "length_torso": len_torso,
        "length_femur": len_femur,
        "length_shin": len_shin,
        "com_fraction_torso": z_torso / len_torso,
        "com_fraction_femur": THIGH[1],
        "com_fraction_shin": FOOT_AND_LEG[1] * leg / len_shin,
        "head_mass": m_head,
        "head_inertia": i_head,
        "head_length": head_len,
        "head_com_fraction": 0.5,
    }


def _mannequin(mass: float, stature: float) -> dict[str, float]:
    sm, sh = mass / MANNEQUIN_BODY_MASS, stature / MANNEQUIN_STATURE
    out = {}
    for i, seg in enumerate(SEGMENTS):
        out[f"mass_{seg}"] = TABLE2_MASS[i] * sm
        out[f"inertia_{seg}"] = TABLE2_INERTIA[i] * sm * sh**2
        out[f"length_{seg}"] = TABLE2_LENGTH[i] * sh
        out[f"com_fraction_{seg}"] = COM_FRACTION[i]
    out["head_mass"] = HEAD_MASS * sm
    out["head_inertia"] = HEAD_INERTIA * sm * sh**2
    out["head_length"] = HEAD_LENGTH * sh
    out["head_com_fraction"] = HEAD_COM_FRACTION
    return out


def body_segments(mass: float, stature: float, proportions: str = "winter") -> dict[str, float]:
    """Segment values of a body of ``mass`` (kg) and ``stature`` (m), flat and named like the
    config (SI units: kg, kg m², m, fractions): ``mass_torso`` …, ``head_mass`` …, plus
    ``body_mass`` and ``body_stature``. ValueError for a mass or stature outside the tables' range
    (``MASS_RANGE``, ``STATURE_RANGE``)."""
    if proportions not in PROPORTIONS:
        raise ValueError(f"occupant.body.proportions = {proportions!r}; choose one of {PROPORTIONS}")
    mass, stature = float(mass), float(stature)
    _check_body(mass, stature)
    seg = _winter(mass, stature) if proportions == "winter" else _mannequin(mass, stature)
    return {"body_mass": mass, "body_stature": stature, **seg}


def preset_body(name: str) -> tuple[float, float]:
    """(mass kg, stature m) of a preset occupant size."""
    if name not in PRESETS:
        raise ValueError(f"occupant.body.preset = {name!r}; choose one of {tuple(PRESETS)}")
    return PRESETS[name]
