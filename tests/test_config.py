"""Config validation: every bad input raises a ConfigError naming the key."""

import copy
import tomllib
from pathlib import Path

import pytest

import jaxseat
from jaxseat import ConfigError, load_config

BASE = {
    "model": "foam_block",
    "foam_block": {"mass": [1.0, 2.5], "damping": 10.0, "viscoelastic": False},
    "excitation": {"accel_g": [0.01, 0.1]},
    "sweep": {"freq_hz": {"start": 1.0, "stop": 2.0, "step": 0.5}, "direction": "both", "harmonics": 2},
}


def with_(path, value):
    cfg = copy.deepcopy(BASE)
    d = cfg
    keys = path.split(".")
    for k in keys[:-1]:
        d = d.setdefault(k, {})
    d[keys[-1]] = value
    return cfg


def test_valid_config_grid_and_defaults():
    spec = load_config(BASE)
    assert list(spec.grid) == ["mass", "accel_g"]
    assert spec.freqs == [1.0, 1.5, 2.0]
    assert spec.direction == "both"
    assert spec.foam["k"][0] == 2.43e4
    assert spec.steady_state["transient_cycles"] == 20.0


@pytest.mark.parametrize(
    "path,value,match",
    [
        ("foam_block.mas", 1.0, r"unknown config key 'foam_block\.mas'.*Did you mean 'mass'"),
        ("excitaton", {}, r"unknown config key 'excitaton'.*'excitation'"),
        ("sweep.freq", [1.0], r"unknown config key 'sweep\.freq'"),
        ("steady_state.tolerance", 1e-3, r"unknown config key 'steady_state\.tolerance'"),
        ("foam.beta", [1.0], r"unknown config key 'foam\.beta'"),
        ("foam_block.mass", -1.0, r"'foam_block\.mass' must be > 0 kg"),
        ("foam_block.mass", [1.0, 0.0], r"'foam_block\.mass\[1\]' must be > 0"),
        ("foam_block.mass", "heavy", r"'foam_block\.mass' must be a number"),
        ("foam_block.damping", -2.0, r"'foam_block\.damping' must be >= 0"),
        ("foam_block.viscoelastic", "yes", r"'foam_block\.viscoelastic' must be true or false"),
        ("excitation.accel_g", 0.0, r"'excitation\.accel_g' must be > 0"),
        ("sweep.freq_hz", [1.0, 0.0], r"'sweep\.freq_hz': frequencies must be > 0 Hz"),
        ("sweep.freq_hz", {"start": -1.0, "stop": 2.0, "step": 0.5}, r"frequencies must be > 0 Hz"),
        ("sweep.freq_hz", {"start": 1.0, "stop": 2.0}, r"needs start, stop and step"),
        ("sweep.freq_hz", {"start": 1.0, "stop": 2.0, "step": 0.0}, r"'sweep\.freq_hz\.step' must be > 0"),
        ("sweep.direction", "sideways", r"'sweep\.direction' must be one of"),
        ("sweep.harmonics", 0, r"'sweep\.harmonics' must be >= 1"),
        ("sweep.harmonics", 2.5, r"'sweep\.harmonics' must be an integer"),
        ("steady_state.samples_per_cycle", 4, r"samples_per_cycle' = 4 must exceed 2 x sweep\.harmonics"),
        ("steady_state.solver", "euler", r"'steady_state\.solver' must be"),
        ("foam.a", [1.0], r"'foam\.a' and 'foam\.alpha' must have equal lengths"),
        ("foam.alpha", [0.4, -0.1], r"'foam\.alpha\[1\]' must be > 0"),
        ("foam.strain_max", 1.5, r"'foam\.strain_max' must be in \(0, 1\)"),
        ("foam.file", "/nonexistent/foam.toml", r"'foam\.file': no such file"),
        ("analysis.kind", "fft", r"'analysis\.kind' must be one of"),
        ("model", "car", r"'model' = 'car' is unknown"),
        ("run.chunk_size", 0, r"'run\.chunk_size' must be >= 1"),
    ],
)
def test_bad_input_names_key(path, value, match):
    with pytest.raises(ConfigError, match=match):
        load_config(with_(path, value))


def test_missing_model_and_frequency():
    cfg = copy.deepcopy(BASE)
    del cfg["model"]
    with pytest.raises(ConfigError, match=r"'model' is missing"):
        load_config(cfg)
    cfg = copy.deepcopy(BASE)
    del cfg["sweep"]["freq_hz"]
    with pytest.raises(ConfigError, match=r"'sweep\.freq_hz' is missing"):
        load_config(cfg)


def test_duplicate_grid_value_rejected():
    with pytest.raises(ConfigError, match="lists a value twice"):
        load_config(with_("foam_block.mass", [1.0, 1.0]))


def test_foam_from_file_and_name_relative_to_config(tmp_path):
    (tmp_path / "soft.toml").write_text("[foam]\nk = [1.0e4]\na = [0.0]\nalpha = [1.0]\nstrain_max = 0.6\n")
    (tmp_path / "run.toml").write_text(
        'model = "foam_block"\nfoam = "soft.toml"\n[foam_block]\nmass = 1.0\n[sweep]\nfreq_hz = [1.0, 2.0]\n'
    )
    spec = load_config(tmp_path / "run.toml")
    assert spec.foam["k"] == [1.0e4] and spec.foam["strain_max"] == 0.6
    # Keys given next to `file` override the file's values.
    spec = load_config(with_("foam", {"file": str(tmp_path / "soft.toml"), "strain_max": 0.5}))
    assert spec.foam["strain_max"] == 0.5 and spec.foam["k"] == [1.0e4]


def test_toml_syntax_error_and_missing_file(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("model = \n")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load_config(bad)
    with pytest.raises(ConfigError, match="does not exist"):
        load_config(tmp_path / "nope.toml")


def test_mass_beyond_foam_capacity_is_a_clear_error():
    cfg = with_("foam_block.mass", [2.5, 20.0])
    cfg["analysis"] = {"kind": "equilibrium"}
    with pytest.raises(ConfigError, match=r"'foam_block\.mass' = 20 kg.*exceeds.*strain_max"):
        jaxseat.run(cfg)


def test_strain_max_beyond_monotone_range_is_rejected():
    cfg = with_("foam.strain_max", 0.8)  # Table 1's polynomial stops rising at 0.765
    cfg["analysis"] = {"kind": "equilibrium"}
    with pytest.raises(ConfigError, match=r"foam\.strain_max = 0\.8.*stops rising"):
        jaxseat.run(cfg)


EXAMPLES = sorted(str(p) for p in (Path(__file__).parents[1] / "configs" / "examples").glob("*.toml"))


@pytest.mark.parametrize("path", EXAMPLES)
def test_every_example_config_validates(path):
    """The shipped examples stay valid as the schema grows, and round-trip through their TOML."""
    spec = load_config(path)
    again = load_config(tomllib.loads(spec.toml()))
    assert again.raw == spec.raw


def test_harmonic_balance_table_reaches_the_settings():
    """Every [harmonic_balance] key is validated and arrives in the HarmonicBalance solver; each
    sweep.method gives its solver object."""
    from jaxseat.analyses import steady_solver

    table = {
        "harmonics": 12,
        "samples": 48,
        "tol": 1e-8,
        "max_iterations": 20,
        "verify": False,
        "floquet": "hill",
        "defect_tol": 5e-4,
        "verify_max_steps": 2000,
        "line_search": 4,
        "retry": False,
        "homotopy": 0,
        "first_pass_iterations": 6,
        "refine": False,
    }
    cfg = with_("sweep.method", "harmonic_balance")
    cfg["harmonic_balance"] = table
    hb = steady_solver(load_config(cfg))
    assert isinstance(hb, jaxseat.HarmonicBalance) and {k: getattr(hb, k) for k in table} == table
    default = steady_solver(load_config(with_("sweep.method", "harmonic_balance")))
    assert default == jaxseat.HarmonicBalance()
    assert steady_solver(load_config(with_("sweep.method", "shooting"))) == jaxseat.Shooting()
    assert steady_solver(load_config(with_("sweep.method", "transient"))) == jaxseat.Transient()


def test_shooting_table_reaches_the_solver_and_belongs_to_its_method():
    """[shooting] sets the Shooting solver's fields; it is refused with another method, and for a
    continuation branch (whose corrector is set in [continuation])."""
    from jaxseat.analyses import steady_solver

    cfg = with_("sweep.method", "shooting")
    cfg["shooting"] = {"tol": 1e-9, "update": "newton"}
    assert steady_solver(load_config(cfg)) == jaxseat.Shooting(tol=1e-9, update="newton")
    cfg["shooting"] = {"update": "secant"}
    with pytest.raises(ConfigError, match=r"'shooting\.update' must be one of"):
        load_config(cfg)
    cfg = with_("sweep.method", "transient")
    cfg["shooting"] = {"tol": 1e-9}
    with pytest.raises(ConfigError, match="section 'shooting' applies only with sweep.method = 'shooting'"):
        load_config(cfg)
    cfg = with_("sweep.direction", "continuation")
    cfg["shooting"] = {"tol": 1e-9}
    with pytest.raises(ConfigError, match=r"corrector is set in \[continuation\]"):
        load_config(cfg)


@pytest.mark.parametrize(
    "key,value,match",
    [
        ("floquet", "eig", r"'harmonic_balance\.floquet' must be one of"),
        ("defect_tol", 0.0, r"'harmonic_balance\.defect_tol' must be > 0"),
        ("verify_max_steps", 0, r"'harmonic_balance\.verify_max_steps' must be >= 1"),
        ("homotopy", -1, r"'harmonic_balance\.homotopy' must be >= 0"),
        ("first_pass_iterations", 0, r"'harmonic_balance\.first_pass_iterations' must be >= 1"),
        ("refine", "yes", r"'harmonic_balance\.refine' must be true or false"),
        ("samples", 16, r"'harmonic_balance\.samples' = 16 must exceed 2 x"),
        ("harmon", 8, r"unknown config key 'harmonic_balance\.harmon'"),
    ],
)
def test_harmonic_balance_table_bad_values(key, value, match):
    cfg = with_("sweep.method", "harmonic_balance")
    cfg["harmonic_balance"] = {key: value}
    with pytest.raises(ConfigError, match=match):
        load_config(cfg)


def test_a_wrong_analysis_kind_lists_the_models_own_kinds_and_keys_shows_them():
    from jaxseat.cli import format_keys

    with pytest.raises(jaxseat.ConfigError, match=r"analysis\.kind") as err:
        load_config({"model": "foam_block", "analysis": {"kind": "foo"}})
    assert "natural_frequency" in str(err.value) and "modes" not in str(err.value)  # not the seat's
    listing = format_keys("seat_occupant", "analysis")
    assert "seated_person" in listing and "transient" in listing
