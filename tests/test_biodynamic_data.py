"""Biodynamic data: the shipped reference curves, the CSV and UFF dataset 58 readers and writers."""

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from jaxseat.io import (
    BIODYNAMIC_QUANTITIES,
    ConfigError,
    biodynamic_csv_comments,
    read_biodynamic_csv,
    read_biodynamic_data,
    read_uff58,
    reference_data_path,
    validate_biodynamic_table,
    write_biodynamic_csv,
    write_uff58,
)

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = "experiments/make_biodynamic_targets.py"
ISO = "iso5982_sth_mean"
FG = "fairley_griffin_1989_normalized_apparent_mass"


def _script():
    spec = importlib.util.spec_from_file_location("make_biodynamic_targets", ROOT / SCRIPT)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _at(table, f_hz, key="modulus"):
    return float(np.interp(f_hz, table["freq_hz"], table[key]))


def test_iso5982_sth_file_holds_the_published_values():
    t = read_biodynamic_csv(reference_data_path(ISO))
    assert set(t["quantity"]) == {"sth"} and set(t["axis"]) == {"z"}
    np.testing.assert_allclose(t["freq_hz"], np.arange(5, 201) / 10)
    for f, want in {2: 1.074, 4: 1.472, 5: 1.465, 6: 1.262, 10: 0.962, 20: 0.495}.items():
        assert _at(t, f) == pytest.approx(want, abs=5e-4), f
    for f, want in {4: -17.3, 5: -34.6, 10: -66.1, 20: -108.1}.items():
        assert _at(t, f, "phase_deg") == pytest.approx(want, abs=0.05), f
    assert _at(t, 0.5) == pytest.approx(1.0, abs=0.005)  # |H(0)| = 1, nearly reached at 0.5 Hz
    i = int(np.argmax(t["modulus"]))
    assert abs(t["freq_hz"][i] - 4.48) <= 0.1 and t["modulus"][i] == pytest.approx(1.502, abs=0.002)


def test_fairley_griffin_file_holds_the_sdof_curve():
    t = read_biodynamic_csv(reference_data_path(FG + ".csv"))
    assert set(t["quantity"]) == {"normalized_apparent_mass"}
    i = int(np.argmax(t["modulus"]))
    assert abs(t["freq_hz"][i] - 4.32) <= 0.1 and t["modulus"][i] == pytest.approx(1.51, abs=0.01)
    assert _at(t, 5, "phase_deg") == pytest.approx(-46.5, abs=0.5)
    assert _at(t, 10, "phase_deg") == pytest.approx(-85.0, abs=1.0)


@pytest.mark.parametrize(("name", "cite"), [(ISO, "ISO 5982:2001"), (FG, "Fairley")])
def test_shipped_files_cite_their_source_and_script(name, cite):
    text = "\n".join(biodynamic_csv_comments(reference_data_path(name)))
    assert cite in text and SCRIPT in text


def test_unknown_reference_name_lists_the_available_ones():
    with pytest.raises(ConfigError, match=ISO):
        reference_data_path("iso5982_apparent_mass")


def test_script_reproduces_the_shipped_files(tmp_path):
    written = _script().main(tmp_path)
    assert set(written) == {ISO, FG}
    for name, path in written.items():
        shipped = reference_data_path(name)
        assert path.read_bytes() == shipped.read_bytes(), name
        a, b = read_biodynamic_csv(path), read_biodynamic_csv(shipped)
        np.testing.assert_array_equal(a["modulus"], b["modulus"])


def test_csv_round_trip_keeps_ranges_weights_and_comments(tmp_path):
    table = {
        "freq_hz": [1.0, 2.0, 2.0],
        "quantity": ["apparent_mass", "apparent_mass", "impedance"],
        "modulus": [60.0, 75.5, 900.0],
        "lower": [50.0, np.nan, 700.0],
        "upper": [70.0, np.nan, 1100.0],
        "weight": [1.0, 0.5, 2.0],
        "output": ["a", "a", "b"],
    }
    path = write_biodynamic_csv(table, tmp_path / "sub" / "d.csv", comments=["first", "second line"])
    assert biodynamic_csv_comments(path) == ["first", "second line"]
    back = read_biodynamic_csv(path)
    ref = validate_biodynamic_table(table)
    for k, v in ref.items():
        if v.dtype.kind == "f":
            np.testing.assert_array_equal(back[k], v, err_msg=k)
        else:
            assert list(back[k]) == list(v), k
    assert np.isnan(back["phase_deg"]).all() and list(back["axis"]) == ["z"] * 3
    assert list(tmp_path.joinpath("sub").iterdir()) == [path]  # no temporary file left
    only = read_biodynamic_data(path, quantity="impedance")
    assert list(only["modulus"]) == [900.0]


def _csv(tmp_path, header, *rows):
    path = tmp_path / "bad.csv"
    path.write_text("# a comment\n" + "\n".join([header, *rows]) + "\n")
    return path


@pytest.mark.parametrize(
    ("header", "row", "words"),
    [
        ("freq_hz,quantity,modulsu", "1,sth,1.0", ["modulsu"]),
        ("freq_hz,quantity,modulus", "1,mass,1.0", ["'quantity'", "line 3"]),
        ("freq_hz,quantity,modulus", "1,sth,-1.0", ["'modulus'", "line 3"]),
        ("freq_hz,quantity,modulus", "0,sth,1.0", ["'freq_hz'", "line 3"]),
        ("freq_hz,quantity,modulus,axis", "1,sth,1.0,y", ["'axis'", "line 3"]),
        ("freq_hz,quantity,modulus,weight", "1,sth,1.0,-2", ["'weight'", "line 3"]),
        ("freq_hz,quantity,modulus,lower,upper", "1,sth,1.0,2.0,1.5", ["'lower'", "line 3"]),
        ("freq_hz,quantity,modulus", "1,sth,abc", ["'modulus'", "line 3"]),
        ("freq_hz,quantity,modulus", "1,sth,", ["'modulus'", "line 3"]),
    ],
)
def test_bad_csv_names_file_column_and_line(tmp_path, header, row, words):
    path = _csv(tmp_path, header, row)
    with pytest.raises(ConfigError) as err:
        read_biodynamic_data(path)
    for w in ["bad.csv", *words]:
        assert w in str(err.value), (w, str(err.value))


def test_missing_file_and_wrong_suffix(tmp_path):
    with pytest.raises(ConfigError, match="nothere.csv"):
        read_biodynamic_data(tmp_path / "nothere.csv")
    with pytest.raises(ConfigError, match="nothere.uff"):
        read_biodynamic_data(tmp_path / "nothere.uff")
    with pytest.raises(ConfigError, match=r"data\.xlsx.*\.csv.*\.uff"):
        read_biodynamic_data(tmp_path / "data.xlsx")


def test_validate_fills_defaults_and_reports_rows():
    t = validate_biodynamic_table({"freq_hz": [1, 2], "quantity": ["STH", "sth"], "modulus": [1, 2]})
    assert list(t["quantity"]) == ["sth", "sth"] and list(t["axis"]) == ["z", "z"]
    assert list(t["weight"]) == [1.0, 1.0] and list(t["output"]) == ["", ""]
    assert set(BIODYNAMIC_QUANTITIES) >= set(t["quantity"])
    with pytest.raises(ConfigError, match="mine: column .modulus.*row 1"):
        validate_biodynamic_table({"freq_hz": [1, 2], "quantity": ["sth"] * 2, "modulus": [1, 0]}, "mine")


# --- UFF dataset 58 -------------------------------------------------------------------------

X_EVEN = 0.5 + 0.25 * np.arange(12)
X_UNEVEN = np.array([0.5, 0.63, 0.8, 1.0, 1.25, 1.6, 2.0, 2.5, 3.15, 4.0, 5.0, 6.3])


def _frf(seed=0, n=12):
    """Complex values with 5 significant digits, written exactly in single and double precision."""
    rng = np.random.default_rng(seed)
    return np.round(rng.uniform(-9.0, 9.0, n), 4) + 1j * np.round(rng.uniform(-9.0, 9.0, n), 4)


def _prepare(pyuff, x, h, even, name, func_type=4, rsp_dir=3, **kw):
    return pyuff.prepare_58(
        func_type=func_type, rsp_node=1, rsp_dir=rsp_dir, ref_node=1, ref_dir=3, data=h, x=x, id1=name,
        abscissa_spacing=int(even), abscissa_spec_data_type=18, ordinate_spec_data_type=13,
        orddenom_spec_data_type=12, **kw,
    )  # fmt: skip


@pytest.mark.parametrize("even", [True, False])
@pytest.mark.parametrize("double", [True, False])
def test_read_uff58_reads_what_pyuff_writes(tmp_path, even, double):
    pyuff = pytest.importorskip("pyuff")
    x = X_EVEN if even else X_UNEVEN
    h1, h2 = _frf(1), _frf(2)
    kw = {} if double else {"ord_data_type": 5}
    sets = [_prepare(pyuff, x, h1, even, "seat 1", **kw), _prepare(pyuff, x, h2, even, "seat 2", **kw)]
    path = tmp_path / "frf.uff"
    pyuff.UFF(str(path)).write_sets(sets, mode="overwrite", force_double=double)
    t = read_uff58(path, quantity="apparent_mass")
    rtol = 1e-12 if double else 1e-6
    h = np.concatenate([h1, h2])
    np.testing.assert_allclose(t["freq_hz"], np.concatenate([x, x]), rtol=rtol)
    np.testing.assert_allclose(t["modulus"], np.abs(h), rtol=rtol)
    np.testing.assert_allclose(t["phase_deg"], np.degrees(np.angle(h)), rtol=rtol, atol=180 * rtol)
    assert list(t["output"]) == ["seat 1"] * 12 + ["seat 2"] * 12
    assert set(t["quantity"]) == {"apparent_mass"} and set(t["axis"]) == {"z"}
    assert set(read_uff58(path)["quantity"]) == {"transmissibility"}  # an FRF without quantity=


def test_read_uff58_reads_pyuff_binary_58b(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    path = tmp_path / "frf.unv"
    h = _frf(3)
    for name, x, even in (("even", X_EVEN, True), ("uneven", X_UNEVEN, False)):
        pyuff.UFF(str(path)).write_sets([_prepare(pyuff, x, h, even, name, rsp_dir=1, binary=1)], mode="add")
    t = read_biodynamic_data(path, quantity="apparent_mass")
    np.testing.assert_allclose(t["freq_hz"], np.concatenate([X_EVEN, X_UNEVEN]), rtol=1e-12)
    np.testing.assert_allclose(t["modulus"], np.abs(np.concatenate([h, h])), rtol=1e-12)
    assert set(t["axis"]) == {"x"} and list(t["output"][[0, -1]]) == ["even", "uneven"]


def test_read_uff58_asks_for_the_quantity_and_refuses_odd_directions(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    path = tmp_path / "general.uff"
    pyuff.UFF(str(path)).write_sets([_prepare(pyuff, X_EVEN, _frf(), True, "g", func_type=0)], "overwrite")
    with pytest.raises(ConfigError, match=r"general\.uff.*pass quantity="):
        read_uff58(path)
    assert set(read_uff58(path, quantity="impedance")["quantity"]) == {"impedance"}
    path = tmp_path / "lateral.uff"
    pyuff.UFF(str(path)).write_sets([_prepare(pyuff, X_EVEN, _frf(), True, "y", rsp_dir=2)], "overwrite")
    with pytest.raises(ConfigError, match=r"lateral\.uff.*direction 2"):
        read_uff58(path, quantity="apparent_mass")


@pytest.mark.parametrize("even", [None, False])
def test_write_uff58_is_read_back_by_pyuff_and_by_read_uff58(tmp_path, even):
    pyuff = pytest.importorskip("pyuff")
    t = read_biodynamic_csv(reference_data_path(ISO))
    path = write_uff58(t, tmp_path / "sth.uff", even=even)
    d = pyuff.UFF(str(path)).read_sets()
    assert d["abscissa_spacing"] == (1 if even is None else 0) and d["ord_data_type"] == 6
    h = t["modulus"] * np.exp(1j * np.radians(t["phase_deg"]))
    np.testing.assert_allclose(d["x"], t["freq_hz"], rtol=1e-12)
    np.testing.assert_allclose(d["data"], h, rtol=1e-11)
    back = read_uff58(path)  # the ordinate label gives the quantity back
    assert set(back["quantity"]) == {"sth"} and set(back["axis"]) == {"z"}
    np.testing.assert_allclose(back["modulus"], t["modulus"], rtol=1e-11)
    np.testing.assert_allclose(back["phase_deg"], t["phase_deg"], rtol=1e-11, atol=1e-9)


def test_write_uff58_real_data_several_outputs(tmp_path):
    pyuff = pytest.importorskip("pyuff")
    table = {
        "freq_hz": np.concatenate([X_UNEVEN, X_EVEN]),
        "quantity": "apparent_mass",
        "axis": "x",
        "modulus": np.linspace(40.0, 80.0, 24),
        "output": ["s1"] * 12 + ["s2"] * 12,
    }
    table = {k: np.broadcast_to(v, (24,)) for k, v in table.items()}
    path = write_uff58(table, tmp_path / "am.58")
    sets = pyuff.UFF(str(path)).read_sets()
    assert [s["id1"].strip() for s in sets] == ["s1", "s2"] and [s["ord_data_type"] for s in sets] == [4, 4]
    np.testing.assert_allclose(sets[1]["data"], table["modulus"][12:], rtol=1e-12)
    back = read_biodynamic_data(path)
    assert set(back["axis"]) == {"x"} and np.isnan(back["phase_deg"]).all()
    np.testing.assert_allclose(back["modulus"], table["modulus"], rtol=1e-12)
    with pytest.raises(ConfigError, match="one at a time"):
        write_uff58({**table, "quantity": ["apparent_mass"] * 12 + ["impedance"] * 12}, tmp_path / "x.uff")
