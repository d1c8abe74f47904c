"""The seat's head, pivoting back and body size in the config: parsing (against the model API),
grid dimensions, derived values in the attributes, fit addresses, bad input, and every analysis
with the extra coordinates (against closed forms, the model API, another method, the rigid seat).
"""

import json
import math
import tomllib
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import jaxseat
from jaxseat import ConfigError
from jaxseat.seat import (
    BACK_PIVOT_PARAMETERS,
    HEAD_PARAMETERS,
    BackPivot,
    Head,
    Occupant,
    Seat,
    SeatOccupant,
    body_segments,
    linear_modes,
    linear_response,
    seat_equilibrium,
    seat_model,
)
from jaxseat.setups import foam_from_spec, get_setup, load_config, schema_tables

DEG = math.pi / 180.0
REFERENCE = Path(__file__).parent / "data" / "seat_default_reference.json"
EQ = {"model": "seat_occupant", "analysis": {"kind": "equilibrium"}}
# The paper's 110 deg back tips a headed torso over (see the docs: model/seat_extensions).
UPRIGHT = {"angles": {"seat_back": 100.0}}
BOTH = {**EQ, "occupant": {"head": True}, "seat": {"back_pivot": True, **UPRIGHT}}


def _model(cfg, **point):
    spec = load_config(cfg)
    p = {k: v for k, v in spec.params.items() if k != "accel_g"}
    p = {k: (point[k] if k in point else v) for k, v in p.items()}
    assert not any(isinstance(v, list) for v in p.values()), p
    return seat_model(p, spec.extra, foam_from_spec(spec)), spec


def _leaves_equal(a, b):
    la, lb = jax.tree.leaves(a), jax.tree.leaves(b)
    assert len(la) == len(lb)
    for x, y in zip(la, lb, strict=True):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), rtol=1e-14, atol=0)


# --- parsing --------------------------------------------------------------------------------------
def test_true_takes_the_documented_defaults():
    model, spec = _model(BOTH)
    assert model.n_q == 7 and model.coordinates[5:] == ("theta_head", "theta_back")
    _leaves_equal(model.occupant.head, Head())
    _leaves_equal(model.seat.back_pivot, BackPivot())
    for name, (default, unit) in {**HEAD_PARAMETERS, **BACK_PIVOT_PARAMETERS}.items():
        assert spec.params[name] == pytest.approx(default) and spec.units[name] == unit
    # the resolved config is a config: it loads to the same parameters
    assert load_config(tomllib.loads(spec.toml())).params == spec.params


def test_tables_build_the_model_api_parts():
    cfg = {
        **EQ,
        "occupant": {"body": "male_50th", "head": {"neck_stiffness": 60.0, "neck_angle": -10.0}},
        "seat": {"back_pivot": {"stiffness": 3000.0, "preload": 2.0}},
    }
    model, spec = _model(cfg)
    seg = body_segments(78.0, 1.75)
    head = Head(
        mass=seg["head_mass"],
        inertia=seg["head_inertia"],
        length=seg["head_length"],
        com_fraction=seg["head_com_fraction"],
        neck_stiffness=60.0,
        neck_angle=-10.0 * DEG,
    )
    _leaves_equal(model.occupant, Occupant.from_body(78.0, 1.75, head=head))
    _leaves_equal(model.seat.back_pivot, BackPivot(stiffness=3000.0, preload=2.0 * DEG))
    assert spec.params["body_mass"] == 78.0 and spec.params["body_stature"] == 1.75
    assert "mass_torso" not in spec.params and "head_mass" not in spec.params  # from the body
    # the resolved config holds the body's numbers and reloads to the same model
    again, _ = _model(tomllib.loads(spec.toml()))
    _leaves_equal(again, model)
    # an explicit head value wins over the body's
    m2, _ = _model({**EQ, "occupant": {"body": {"mass": 78.0, "stature": 1.75}, "head": {"mass": 4.0}}})
    assert float(m2.occupant.head.mass) == 4.0
    assert float(m2.occupant.head.length) == pytest.approx(seg["head_length"])


def test_new_parameters_are_grid_dimensions():
    cfg = {
        **EQ,
        "occupant": {
            "body": {"mass": [60.0, 90.0], "stature": 1.75},
            "head": {"neck_stiffness": [30.0, 60.0]},
        },
        "seat": {"back_pivot": {"stiffness": [1000.0, 4000.0]}},
    }
    spec = load_config(cfg)
    assert list(spec.grid) == ["body_mass", "neck_stiffness", "back_pivot_stiffness"]
    m, _ = _model(cfg, body_mass=90.0, neck_stiffness=30.0, back_pivot_stiffness=4000.0)
    assert float(m.occupant.head.neck_stiffness) == 30.0 and float(m.seat.back_pivot.stiffness) == 4000.0
    np.testing.assert_allclose(np.asarray(m.occupant.mass), Occupant.from_body(90.0, 1.75).mass, rtol=1e-14)


def test_schema_lists_the_new_keys():
    rows = schema_tables()["seat_occupant"]
    occ = {r["key"]: r for r in rows["occupant"]}
    seat = {r["key"]: r for r in rows["seat"]}
    assert occ["head.neck_stiffness"]["unit"] == "N m/rad" and occ["head.neck_stiffness"]["default"] == "40.0"
    assert occ["head.neck_angle"]["unit"] == "deg" and "true" in occ["head"]["rule"]
    assert "'male_95th'" in occ["body"]["rule"] and occ["body.mass"]["unit"] == "kg"
    assert seat["back_pivot.stiffness"]["rule"] == "> 0"
    ref = (Path(__file__).parents[1] / "docs" / "reference" / "config.md").read_text()
    assert "head.neck_stiffness" in ref and "back_pivot.stiffness" in ref and "body.stature" in ref


@pytest.mark.parametrize(
    "occupant,seat,match",
    [
        ({}, {"back_pivot": {"stiffness": 0.0}}, r"seat\.back_pivot\.stiffness' must be > 0"),
        ({}, {"back_pivot": {"stiffness": -5.0}}, r"seat\.back_pivot\.stiffness' must be > 0"),
        ({}, {"back_pivot": {"stifness": 5.0}}, r"seat\.back_pivot\.stifness.*Did you mean 'stiffness'"),
        ({}, {"back_pivot": "yes"}, r"seat\.back_pivot' must be a table"),
        ({"body": {"mass": 30.0, "stature": 1.7}}, {}, r"occupant\.body\.mass' must be in \[40, 120\]"),
        ({"body": {"mass": 70.0, "stature": 2.3}}, {}, r"occupant\.body\.stature' must be in \[1.45, 1.95\]"),
        ({"body": {"mass": 70.0}}, {}, r"occupant\.body\.stature' is missing"),
        ({"body": "giant"}, {}, r"occupant\.body' = 'giant'; choose one of"),
        (
            {"body": "male_50th", "mass": {"torso": 30.0}, "length": {"shin": 0.4}},
            {},
            r"'occupant\.body' and 'occupant\.mass', 'occupant\.length' are both given",
        ),
        ({"head": {"com_fraction": 1.5}}, {}, r"occupant\.head\.com_fraction' must be in \[0, 1\]"),
        ({"head": {"neck_stiffness": 0.0}}, {}, r"occupant\.head\.neck_stiffness' must be > 0"),
        ({"head": {"neck_angle": 95.0}}, {}, r"occupant\.head\.neck_angle' must be in \(-90, 90\)"),
        ({"head": {"mass": 0.0, "inertia": 0.0}}, {}, r"occupant\.head\.mass' must be > 0"),
    ],
)
def test_bad_inputs_name_the_key(occupant, seat, match):
    with pytest.raises(ConfigError, match=match):
        load_config({**EQ, "occupant": occupant, "seat": seat})


def test_false_leaves_the_part_out():
    m, spec = _model({**EQ, "occupant": {"head": False}, "seat": {"back_pivot": False}})
    assert m.n_q == 5 and "head" not in spec.raw["occupant"] and "back_pivot" not in spec.raw["seat"]


# --- derived values, addresses --------------------------------------------------------------------
def test_derived_values_in_the_attributes():
    cfg = {**EQ, "occupant": {"body": {"mass": [60.0, 90.0], "stature": 1.8}, "head": True}}
    attrs = get_setup("seat_occupant").result_attrs(load_config(cfg))
    doc = json.loads(attrs["derived_parameters"])
    assert doc["grid_dims"] == ["body_mass"]
    vals = doc["values"]
    for i, mass in enumerate((60.0, 90.0)):
        seg = body_segments(mass, 1.8)
        for k in ("mass_torso", "inertia_femur", "head_mass", "head_inertia"):
            assert vals[k]["value"][i] == pytest.approx(seg[k], rel=1e-14)
    assert vals["length_torso"]["value"] == pytest.approx(body_segments(60.0, 1.8)["length_torso"])
    assert vals["length_torso"]["unit"] == "m" and vals["inertia_femur"]["unit"] == "kg m^2"
    assert vals["neck_stiffness"] == {"unit": "N m/rad", "value": 40.0}
    assert get_setup("seat_occupant").result_attrs(load_config(EQ)) == {}  # the paper's seat: none


def test_fit_addresses_of_the_new_parameters():
    addrs = get_setup("seat_occupant").addresses(9, 2)
    for name in ("occupant.head_mass", "occupant.neck_stiffness", "occupant.neck_angle"):
        assert name in addrs
    for name in ("seat.back_pivot_stiffness", "seat.back_pivot_damping", "seat.back_pivot_preload"):
        assert name in addrs
    model, spec = _model(BOTH)
    a = addrs["occupant.neck_angle"]
    m2 = a.set_model(model, 5.0)  # degrees, like the config
    assert float(m2.occupant.head.neck_angle) == pytest.approx(5 * DEG) and a.get_model(m2) == pytest.approx(
        5.0
    )
    b = addrs["seat.back_pivot_stiffness"]
    assert b.get_model(b.set_model(model, 1234.0)) == 1234.0
    cfg = json.loads(json.dumps(spec.raw))
    b.set_config(cfg, 1234.0)
    assert cfg["seat"]["back_pivot"]["stiffness"] == 1234.0
    grad = jax.grad(lambda k: b.set_model(model, k).seat.back_pivot.stiffness * 2.0)(1.0)
    assert float(grad) == 2.0  # traceable
    with pytest.raises(ConfigError, match=r"occupant\.neck_stiffness' needs occupant\.head"):
        addrs["occupant.neck_stiffness"].set_model(SeatOccupant(), 50.0)


# --- analyses -------------------------------------------------------------------------------------
# in the default suite: the paper seat's settling is compiled by test_seat.py's runs already
def test_default_equilibrium_unchanged():
    """The paper's seat gives the numbers it gave before the extensions (saved from main)."""
    ref = json.loads(REFERENCE.read_text())
    ds = jaxseat.run(EQ, progress=False)
    np.testing.assert_allclose(ds["q"].values, ref["equilibrium_q"], rtol=1e-12, atol=1e-14)
    assert list(ds.coords["coordinate"].values) == ["xi", "zeta", "theta1", "theta2", "theta3"]
    assert "derived_parameters" not in ds.attrs


@pytest.mark.slow  # ~15 s (60 s on a loaded core): settling a 7-coordinate seat; the parsing and the model
# parts are checked by the default tests above, the model's equilibrium by test_seat_head_back.py
def test_equilibrium_with_head_and_back_matches_the_model_api():
    ds = jaxseat.run(BOTH, progress=False)
    assert list(ds.coords["coordinate"].values)[5:] == ["theta_head", "theta_back"]
    model = SeatOccupant(Occupant(head=True), Seat(seat_back_angle=100 * DEG, back_pivot=True))
    rep = seat_equilibrium(model)
    np.testing.assert_allclose(ds["q"].values, rep.q, rtol=1e-9, atol=1e-12)
    q, h = ds["q"].values, model.occupant.head
    # the head's balance at the neck in closed form: k (θ_h − θ₁ − α) = −m g f L cos θ_h
    lever = float(h.com_fraction * h.length)
    moment = float(h.neck_stiffness) * (q[5] - q[2] - float(h.neck_angle))
    assert moment == pytest.approx(-float(h.mass) * 9.81 * lever * np.cos(q[5]), rel=1e-6)
    assert ds["points"].shape[-2] == 9 and bool(ds["plausible"])
    assert json.loads(ds.attrs["derived_parameters"])["values"]["back_pivot_stiffness"]["value"] == 2000.0


@pytest.mark.slow  # ~40 s on a loaded core (settling + modes + impulse records of 7 coordinates)
def test_modes_with_head_and_back():
    ds = jaxseat.run({**BOTH, "analysis": {"kind": "modes"}}, progress=False)
    f = ds["natural_frequency"].sel(variant="elastic").values
    assert f.shape == (6,)
    model = SeatOccupant(Occupant(head=True), Seat(seat_back_angle=100 * DEG, back_pivot=True))
    rep = seat_equilibrium(model)
    f_api = np.asarray(
        linear_modes(SeatOccupant(model.occupant, model.seat, q_guess=rep.q), rep.equilibrium)[0]
    )
    np.testing.assert_allclose(f, f_api, rtol=1e-8)
    # the impulse method (FFT peaks of a free response, in ascending order; a weakly excited mode
    # shows no peak) finds only frequencies of the linearization
    imp = ds["impulse_frequency"].sel(variant="elastic").values
    imp = imp[np.isfinite(imp)]
    assert len(imp) >= 4
    nearest = np.min(np.abs(imp[:, None] / f[None, :] - 1.0), axis=1)
    assert nearest.max() < 0.03, (imp, f)


def _sth_linear(model, rep, freqs, accel):
    """|head centre-of-mass absolute vertical amplitude| / |base amplitude| of the closed-form
    linear response."""
    jac = jax.jacfwd(lambda q: model.points(q)[8])(jnp.asarray(rep.q))
    out = []
    for f in freqs:
        x = linear_response(model, rep.equilibrium, f, accel)
        z = 1j * accel / (2 * np.pi * f) ** 2
        out.append(abs(complex((jac @ x)[1]) + z) / abs(z))
    return np.asarray(out)


@pytest.mark.slow  # ~3 min on a loaded core: three steady-state methods with 7 coordinates
def test_frequency_response_by_every_method_with_head_and_back():
    freqs, accel_g = [3.0, 5.0], 0.02
    base = {
        **BOTH,
        "analysis": {"kind": "frequency_response"},
        "excitation": {"accel_g": accel_g},
        "steady_state": {"rtol": 1e-9, "atol": 1e-11},
    }
    out = {}
    for method in ("transient", "shooting", "harmonic_balance"):
        sweep = {"freq_hz": freqs, "harmonics": 2, "method": method}
        ds = jaxseat.run({**base, "sweep": sweep}, progress=False)
        assert (ds["status"].values == 0).all(), method
        out[method] = ds
    for k in ("sth_vertical", "head_angle", "back_angle", "hip_z", "apparent_mass"):
        a = out["transient"][k].values
        for m in ("shooting", "harmonic_balance"):
            np.testing.assert_allclose(out[m][k].values, a, rtol=5e-3, err_msg=f"{k} {m}")
    ds = out["shooting"]
    assert list(ds.coords["coordinate"].values)[5:] == ["theta_head", "theta_back"]
    model = SeatOccupant(Occupant(head=True), Seat(seat_back_angle=100 * DEG, back_pivot=True))
    rep = seat_equilibrium(model)
    model = SeatOccupant(model.occupant, model.seat, q_guess=rep.q)
    lin = _sth_linear(model, rep, freqs, accel_g * 9.81)
    np.testing.assert_allclose(ds["sth_vertical"].values.ravel(), lin, rtol=0.03)
    # the neck point's transmissibility is kept, and differs from the head's
    assert not np.allclose(ds["sth_vertical_neck"].values, ds["sth_vertical"].values, rtol=1e-3)


@pytest.mark.slow  # ~2 min on a loaded core: settling, FRF of two seats with 5 and 6 coordinates
def test_stiff_back_pivot_gives_the_rigid_results():
    rigid = {**EQ, "seat": UPRIGHT}
    # 1e6 N m/rad: the back turns by 5e-5 rad under the occupant (1.5 deg at the default 2000), its
    # own mode near 160 Hz; the rigid seat's values come back to O(1/k)
    stiff = {**EQ, "seat": {**UPRIGHT, "back_pivot": {"stiffness": 1e6}}}
    q_r = jaxseat.run(rigid, progress=False)["q"].values
    q_s = jaxseat.run(stiff, progress=False)["q"].values
    turn = q_s[5] - 100 * DEG  # the back's rotation under the occupant, ~ moment / k
    assert 0 < turn < 1e-4
    np.testing.assert_allclose(q_s[:5], q_r, atol=1.5 * turn)  # the occupant follows the back
    fr = {"analysis": {"kind": "modes"}}
    f_r = jaxseat.run({**rigid, **fr}, progress=False)["natural_frequency"].values
    f_s = jaxseat.run({**stiff, **fr}, progress=False)["natural_frequency"].values
    # O(1/k), 0.4 % at 1e6 N m/rad (the 1/k law itself: test_seat_head_back.py)
    np.testing.assert_allclose(f_s[:, :4], f_r, rtol=1e-2)
    sw = {"analysis": {"kind": "frequency_response"}, "sweep": {"freq_hz": [4.0], "harmonics": 1}}
    sw["excitation"] = {"accel_g": 0.05}
    h_r = jaxseat.run({**rigid, **sw}, progress=False)
    h_s = jaxseat.run({**stiff, **sw}, progress=False)
    for k in ("hip_z", "hip_x", "sth_vertical"):
        # the modes' O(1/k) shift moves the small fore-aft hip response most (0.8 % at 4 Hz)
        np.testing.assert_allclose(h_s[k].values, h_r[k].values, rtol=1e-2, err_msg=k)


@pytest.mark.slow  # ~1 min on a loaded core: a conservative 7-coordinate transient
def test_transient_conserves_energy_with_head_and_back():
    cfg = {
        **BOTH,
        "analysis": {"kind": "transient"},
        "transient": {"conservative": True, "initial_speed": 0.05, "duration": 1.0, "sample_rate": 100.0},
        "steady_state": {"rtol": 1e-10, "atol": 1e-12},
    }
    ds = jaxseat.run(cfg, progress=False)
    assert ds.attrs["solver_ok"] == 1 and ds["q"].shape == (101, 7)
    e = ds["total_energy"].values
    assert ds["kinetic_energy"].values.max() > 1e-4  # it moves
    assert np.ptp(e) < 1e-6 * max(1.0, abs(e).max())  # neck and pin springs are in the energy
    assert np.abs(ds["constraint_residual"].values).max() < 1e-6


@pytest.mark.slow  # ~1.5 min on a loaded core: rides of a 7-coordinate seat (2 s records)
def test_ride_with_head_and_back():
    # At 0.5 x EM6 this seat compresses a foam element past the stress law's range within the
    # record: that ride stops there, flagged (before, it ran on under the extrapolated law until
    # its step limit, which held up CI for an hour); 0.3 x EM6 stays in range.
    cfg = {
        **BOTH,
        "analysis": {"kind": "ride"},
        "excitation": {
            "kind": "spectrum",
            "spectrum": "EM6",
            "duration": 2.0,
            "sample_rate": 200.0,
            "scale": [0.3, 0.5],
        },
    }
    ds = jaxseat.run(cfg, progress=False)
    ok, bad = ds.sel(scale=0.3), ds.sel(scale=0.5)
    a = ok["seat_accel_z"].values
    assert int(ok.status) == 0 and np.isfinite(a).all() and np.std(a) > 0
    assert 1.0 < float(ok.SEAT) < 10.0
    assert int(bad.status) == 7 and np.isnan(float(bad.SEAT))
    assert int(bad.solver_steps) < 20_000  # stopped at the excursion, not at max_steps


@pytest.mark.slow  # ~2 min on a loaded core: an equilibrium and 8 steady states per fit step
def test_fit_recovers_neck_stiffness():
    """Synthetic head and hip data (jaxseat.simulate at 60 N m/rad) give back the neck stiffness
    from a start at 48 N m/rad."""
    steady = {"transient_seconds": 1.0, "transient_time_constants": 8.0, "window_cycles": 2}
    freqs = [2.0, 2.5, 3.0, 4.0]
    rows = {
        "freq_hz": np.tile(freqs, 2),
        "accel_g": np.full(8, 0.005),
        "harmonic": np.ones(8, int),
        "output": np.repeat(["head_x", "hip_z"], 4),
    }

    def config(k):
        return {
            "model": "seat_occupant",
            "occupant": {"head": True},
            "seat": {**UPRIGHT, "viscoelastic": False},
            "excitation": {"accel_g": 0.005},
            "sweep": {"harmonics": 1},
            "steady_state": steady,
            "run": {"progress": False},
            "fit": {
                "parameters": {"neck_stiffness": {"init": k, "lower": 10.0, "upper": 200.0}},
                "adam_steps": 0,
            },
        }

    table = jaxseat.simulate(config(60.0), rows)
    assert table.pop("failed") == 0 and len(table["freq_hz"]) == 8
    # head_x has an antiresonance that crosses 2.5 Hz near 45 N m/rad: from below ~40 the loss has
    # another local minimum (at 32 N m/rad); the start is 20 % off, inside the basin
    res = jaxseat.fit(config(48.0), data=table, progress=False)
    assert res.params["occupant.neck_stiffness"] == pytest.approx(60.0, rel=1e-3)
    assert "head_x" in res.output_names


@pytest.mark.slow  # ~1 min on a loaded core: two settled seats, one FRF solve
def test_grid_point_without_equilibrium_is_flagged_not_fatal():
    cfg = {
        **EQ,
        "occupant": {"head": True},
        "seat": {"angles": {"seat_back": [100.0, 115.0]}},
        "analysis": {"kind": "frequency_response"},
        "sweep": {"freq_hz": [4.0], "harmonics": 1},
        "excitation": {"accel_g": 0.05},
    }
    ds = jaxseat.run(cfg, progress=False)
    assert ds["equilibrium_ok"].values.tolist() == [True, False]
    hz = ds["hip_z"].values
    assert np.isfinite(hz[0]).all() and np.isnan(hz[1]).all()
    with pytest.raises(ConfigError, match="seat equilibrium"):  # one point: an error
        jaxseat.run({**cfg, "seat": {"angles": {"seat_back": 115.0}}}, progress=False)
    md = jaxseat.run({**cfg, "analysis": {"kind": "modes"}}, progress=False)  # modes flag it too
    assert md["equilibrium_ok"].values.tolist() == [True, False]
    f = md["natural_frequency"].values
    assert np.isfinite(f[0]).all() and np.isnan(f[1]).all() and f.shape == (2, 2, 5)


@pytest.mark.slow  # ~30 s on a loaded core: settling of a 6-coordinate seat
def test_head_intersecting_the_back_names_the_key():
    cfg = {**EQ, "occupant": {"head": {"neck_angle": 40.0, "neck_stiffness": 400.0}}, "seat": UPRIGHT}
    with pytest.raises(ConfigError, match=r"head intersects the seat back.*occupant\.head\.neck_angle"):
        jaxseat.run(cfg, progress=False)
