"""The posture and occupant study: a tiny grid against direct calls of the model's statics, modes
and linear response, closed-form limits of the responses, the peak finder, flagged points, and
the files the study writes."""

import json
import sys
from pathlib import Path

import equinox as eqx
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxseat.analyses import transmissibility
from jaxseat.seat import linear_modes, seat_equilibrium

EXPERIMENTS = Path(__file__).resolve().parents[1] / "experiments"
sys.path.insert(0, str(EXPERIMENTS))  # the paper's experiments: experiments/paper

from paper.posture import (  # noqa: E402
    PostureGrid,
    mannequin_table,
    peak,
    point_model,
    point_response,
    posture_study,
    run_study,
)

# 100 and 102.5 deg hold the mannequin; behind 125 deg the frictionless pan lets it slide out
TINY = PostureGrid(
    back_deg=(100.0, 102.5, 125.0), pan_deg=(), occupants=("mannequin",), variants=("none",), back_support=()
)


DEG = np.pi / 180.0
Q_PAPER = (0.1153, 0.1210, 110.41 * DEG, 7.80 * DEG, -31.90 * DEG)  # settled, 4 decimals
# The study's own tests settle a tiny grid and compare it with seat_equilibrium, modes and files:
# about 1.5 min of compiling on 2 shared cores, so they run with the slow tests; the default tests
# check the response, the peak finder and the grid's bad input.
slow_study = pytest.mark.slow


@pytest.fixture(scope="module")
def paper_point():
    """The headless mannequin in the paper's seat, its equilibrium polished by Newton."""
    m = point_model("none", "mannequin", 4.0, 110.0)
    eq = eqx.filter_jit(lambda m, q: m.solve_equilibrium(q, iterations=30))(m, jnp.asarray(Q_PAPER))
    assert float(eq.residual) < 1e-9
    return m, eq


@pytest.fixture(scope="module")
def tiny():
    return run_study(TINY)


@pytest.fixture(scope="module")
def direct():
    """seat_equilibrium (damped settling from the generic posture, then Newton) at the tiny
    grid's two seated points."""
    out = {}
    for b in TINY.back_deg[:2]:
        m = point_model("none", "mannequin", 4.0, b)
        out[b] = (m, seat_equilibrium(m))
    return out


@slow_study
def test_equilibria_match_seat_equilibrium_cold_and_warm(tiny, direct):
    """The first back angle is settled from the generic posture, the second from its neighbour's
    equilibrium: both equal a cold seat_equilibrium of the same model."""
    for b, (_, rep) in direct.items():
        p = tiny.sel(variant="none", back_angle=b, lane=0)
        assert int(p["status"]) == 0
        np.testing.assert_allclose([float(p["hip_x"]), float(p["hip_z"])], rep.q[:2], atol=1e-8)
        np.testing.assert_allclose(float(p["theta1"]), np.rad2deg(rep.q[2]), atol=1e-6)
        nb = rep.n_bottom
        np.testing.assert_allclose(float(p["strain_bottom_max"]), rep.strains[:nb].max(), atol=1e-8)
        back = rep.strains[nb:]
        np.testing.assert_allclose(float(p["strain_back_mean"]), back[back > 0].mean(), atol=1e-8)


@slow_study
def test_frequencies_match_linear_modes(tiny, direct):
    modes = eqx.filter_jit(lambda m, eq, v: linear_modes(m, eq, v)[0])
    for b, (m, rep) in direct.items():
        p = tiny.sel(variant="none", back_angle=b, lane=0)
        f_el = np.asarray(modes(m, rep.equilibrium, "elastic"))
        f_ve = np.asarray(modes(m, rep.equilibrium, "viscoelastic"))
        np.testing.assert_allclose(p["natural_frequency"].values[: f_el.size], f_el, rtol=1e-7)
        np.testing.assert_allclose(p["natural_frequency_prony"].values[: f_ve.size], f_ve, rtol=1e-7)
        assert np.all(np.isnan(p["natural_frequency"].values[f_el.size :]))


@slow_study
def test_flagged_point_is_kept_not_fatal(tiny):
    p = tiny.sel(variant="none", back_angle=125.0, lane=0)
    assert int(p["status"]) != 0 and str(p["reason"].values)
    if int(p["status"]) == 1:  # no equilibrium: nothing measured
        assert np.isnan(float(p["sth_peak"])) and np.all(np.isnan(p["natural_frequency"].values))


_response = eqx.filter_jit(point_response)


def test_response_limits_closed_form(paper_point):
    """At a very low frequency the occupant follows the base: transmissibilities → 1 and the
    apparent mass → the occupant's mass (Table 2: 59.93 kg of segments). Far above the modes the
    H-point is isolated (|T| < 1) and the apparent mass falls below the static mass."""
    m, eq = paper_point
    hip, head, am = (complex(x) for x in _response(m, eq, 1e-3))
    assert abs(hip - 1) < 1e-4 and abs(head - 1) < 1e-4
    assert abs(am - 59.93) < 1e-3 * 59.93
    hip, head, am = (abs(complex(x)) for x in _response(m, eq, 40.0))
    assert hip < 1 and head < 1 and am < 59.93


def test_grid_lanes_and_bad_input():
    g = PostureGrid()
    lanes = g.lanes()
    assert lanes[0] == ("mannequin", 4.0, 1.0) and len(lanes) == len(set(lanes))
    assert {o for o, _, _ in lanes} == set(g.occupants)
    with pytest.raises(ValueError, match="unknown variants"):
        PostureGrid(variants=("none", "arms")).validate()
    with pytest.raises(ValueError, match="unknown variants/occupants"):
        PostureGrid(occupants=("giant",)).validate()


def test_peak_finder_on_a_closed_form_resonance():
    """|1/(1 − r² + 2iζr)| peaks at r = √(1 − 2ζ²) with the value 1/(2ζ√(1 − ζ²))."""
    f = np.arange(0.5, 15.0, 0.05)
    fn, zeta = 4.0, 0.1
    r = f / fn
    f_pk, v_pk = peak(f, np.abs(1 / (1 - r**2 + 2j * zeta * r)))
    assert abs(f_pk - fn * np.sqrt(1 - 2 * zeta**2)) < 0.01
    assert abs(v_pk - 1 / (2 * zeta * np.sqrt(1 - zeta**2))) / v_pk < 0.01
    assert np.isnan(peak(f, np.full_like(f, np.nan))[0])


@slow_study
def test_study_writes_table_json_and_figures(tmp_path, tiny, monkeypatch):
    from paper import posture as _posture

    monkeypatch.setattr(_posture, "run_study", lambda grid, progress: tiny)
    summary = posture_study(tmp_path, progress=False, grid=TINY)
    data = json.loads((tmp_path / "posture_study.json").read_text())
    assert data["points"] == 3 and len(data["points_detail"]) == 3
    assert data["mannequin"]["none"]["100"]["sth_peak"]["freq_hz"] > 0
    assert summary["status_counts"]["ok"] == 2
    table, md = mannequin_table(tiny)
    assert md.count("\n| none |") == 3
    for name in summary["figures"]:
        assert (tmp_path / name).stat().st_size > 10_000


@pytest.mark.slow  # ~1 min on 2 shared cores: the state-space linearization compiles the vector field; the
# default test_response_limits_closed_form checks the response's limits
def test_response_matches_the_state_space_transmissibility(paper_point):
    """The closed-form response (complex Prony modulus on the tangent space) against the engine's
    state-space linearization (Prony states explicit): H-point and neck-point vertical."""
    model, eq = paper_point
    f = np.array([1.0, 3.0, 5.5, 9.0])
    names = model.output_names
    picks = (names.index("hip_z"), names.index(model.head_outputs[1]))
    ref = np.asarray(transmissibility(model, f, picks, jnp.ones(2), eq))
    ours = np.array([[complex(x) for x in _response(model, eq, fi)[:2]] for fi in f]).T
    np.testing.assert_allclose(np.abs(ours), np.abs(ref), rtol=1e-6)
    np.testing.assert_allclose(ours, ref, rtol=1e-6, atol=1e-9)
    jax.clear_caches()
