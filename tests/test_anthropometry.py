"""Occupants of other sizes: segment values from a body mass and stature against the anthropometric
tables they come from (Winter's segment table, Drillis and Contini's stature fractions)."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from jaxseat.seat import (
    MASS_RANGE,
    PRESETS,
    STATURE_RANGE,
    Head,
    Occupant,
    Seat,
    SeatOccupant,
    body_segments,
    seat_equilibrium,
)

SEGMENTS = ("torso", "femur", "shin")
masses = st.floats(*MASS_RANGE)
statures = st.floats(*STATURE_RANGE)


def test_segments_follow_the_tables():
    m, h = 78.0, 1.75
    seg = body_segments(m, h)
    total = sum(seg[f"mass_{s}"] for s in SEGMENTS)
    assert total == pytest.approx(0.919 * m, rel=1e-12)  # the headless model carries all but the head
    assert total + seg["head_mass"] == pytest.approx(m, rel=1e-12)
    assert seg["mass_femur"] == pytest.approx(0.200 * m) and seg["mass_shin"] == pytest.approx(0.122 * m)
    assert seg["length_torso"] == pytest.approx(0.340 * h)  # hip (0.530 H) to chin (0.870 H)
    assert seg["length_femur"] == pytest.approx(0.245 * h)  # hip to knee (0.285 H)
    assert seg["length_shin"] == pytest.approx(0.285 * h)  # knee to sole
    assert seg["head_length"] == pytest.approx(0.130 * h)
    assert seg["com_fraction_femur"] == 0.433
    assert seg["inertia_femur"] == pytest.approx(0.2 * m * (0.323 * 0.245 * h) ** 2)
    # foot and leg: centre 0.606 and radius of gyration 0.416 of the knee-to-ankle length 0.246 H
    assert seg["com_fraction_shin"] * seg["length_shin"] == pytest.approx(0.606 * 0.246 * h)
    assert seg["inertia_shin"] == pytest.approx(0.122 * m * (0.416 * 0.246 * h) ** 2)
    assert seg["body_mass"] == m and seg["body_stature"] == h


@settings(max_examples=30, deadline=None)
@given(masses, statures)
def test_torso_and_head_recompose_winters_hat(m, h):
    """Torso and head put back together (parallel-axis theorem) are Winter's head-arms-trunk
    segment: 0.678 M, centre 0.626 and radius of gyration 0.496 of hip-to-shoulder (0.288 H)."""
    seg = body_segments(m, h)
    mt, mh = seg["mass_torso"], seg["head_mass"]
    zt = seg["com_fraction_torso"] * seg["length_torso"]
    zh = seg["length_torso"] + seg["head_com_fraction"] * seg["head_length"]
    mass = mt + mh
    z = (mt * zt + mh * zh) / mass
    inertia = seg["inertia_torso"] + mt * (zt - z) ** 2 + seg["head_inertia"] + mh * (zh - z) ** 2
    assert mass == pytest.approx(0.678 * m, rel=1e-12)
    assert z == pytest.approx(0.626 * 0.288 * h, rel=1e-12)
    assert inertia == pytest.approx(mass * (0.496 * 0.288 * h) ** 2, rel=1e-10)
    assert seg["inertia_torso"] > 0 and 0.3 < seg["com_fraction_torso"] < 0.6


@settings(max_examples=30, deadline=None)
@given(masses, statures, st.floats(0.8, 1.2), st.sampled_from(["winter", "mannequin"]))
def test_scaling_laws(m, h, a, proportions):
    """Masses scale with M, lengths with H, inertias with M H², fractions not at all."""
    m2, h2 = np.clip(m * a, *MASS_RANGE), np.clip(h * a, *STATURE_RANGE)
    s1, s2 = body_segments(m, h, proportions), body_segments(m2, h2, proportions)
    ra, rb = m2 / m, h2 / h
    for s in SEGMENTS:
        assert s2[f"mass_{s}"] == pytest.approx(s1[f"mass_{s}"] * ra, rel=1e-12)
        assert s2[f"length_{s}"] == pytest.approx(s1[f"length_{s}"] * rb, rel=1e-12)
        assert s2[f"inertia_{s}"] == pytest.approx(s1[f"inertia_{s}"] * ra * rb**2, rel=1e-12)
        assert s2[f"com_fraction_{s}"] == pytest.approx(s1[f"com_fraction_{s}"], rel=1e-12)


def test_mannequin_proportions_reproduce_table2_at_its_own_size():
    occ, head = Occupant(), Head()
    ref_mass = float(np.sum(occ.mass) + head.mass)
    seg = body_segments(ref_mass, 0.6223 / 0.340, "mannequin")
    for i, s in enumerate(SEGMENTS):
        assert seg[f"mass_{s}"] == pytest.approx(float(occ.mass[i]), rel=1e-12)
        assert seg[f"inertia_{s}"] == pytest.approx(float(occ.inertia[i]), rel=1e-12)
        assert seg[f"length_{s}"] == pytest.approx(float(occ.length[i]), rel=1e-12)
    assert seg["head_mass"] == pytest.approx(float(head.mass), rel=1e-12)
    assert ref_mass == pytest.approx(65.21, abs=0.01)  # Table 2 is 91.9 % of this body


def test_presets_and_head():
    occ = Occupant.from_preset("male_50th", head=True)
    m, _ = PRESETS["male_50th"]
    assert float(np.sum(occ.mass) + occ.head.mass) == pytest.approx(m)
    assert float(occ.head.mass) == pytest.approx(0.081 * m)
    assert Occupant.from_preset("female_5th").head is None
    custom = Head(mass=4.0)
    assert Occupant.from_body(70.0, 1.7, head=custom).head is custom


@pytest.mark.parametrize(
    "mass,stature,match",
    [
        (30.0, 1.7, r"occupant\.body\.mass = 30 kg is outside 40-120 kg"),
        (150.0, 1.7, r"occupant\.body\.mass = 150 kg is outside"),
        (float("nan"), 1.7, r"occupant\.body\.mass"),
        (70.0, 1.2, r"occupant\.body\.stature = 1\.2 m is outside 1\.45-1\.95 m"),
        (70.0, 2.1, r"occupant\.body\.stature = 2\.1 m"),
    ],
)
def test_out_of_range_body_is_an_error(mass, stature, match):
    with pytest.raises(ValueError, match=match):
        Occupant.from_body(mass, stature)


def test_bad_names_are_errors():
    with pytest.raises(ValueError, match=r"occupant\.body\.proportions.*winter"):
        body_segments(70.0, 1.7, "giant")
    with pytest.raises(ValueError, match=r"occupant\.body\.preset.*male_50th"):
        Occupant.from_preset("male_99th")


@pytest.mark.slow
def test_fiftieth_percentile_male_sits_in_the_paper_seat():
    rep = seat_equilibrium(SeatOccupant(Occupant.from_preset("male_50th"), Seat()))
    assert rep.stable and rep.plausible
    assert rep.strains.max() < 0.7
