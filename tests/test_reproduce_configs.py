"""The shipped run configs of ``jaxseat reproduce`` (``jaxseat/reproduce/configs``): each one
loads as a ``jaxseat run`` config, and the figures' constants come from them."""

from pathlib import Path

import pytest

import jaxseat
from jaxseat.reproduce import _foam_block, _seat

CONFIGS = sorted((Path(jaxseat.__file__).parent / "reproduce" / "configs").glob("*.toml"))


def test_the_configs_are_shipped():
    names = {p.stem for p in CONFIGS}
    assert {"foam_frf_elastic", "foam_frf_viscoelastic", "seat_frf", "seat_spot_check"} <= names


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_each_config_loads(path):
    spec = jaxseat.load_config(path)
    assert spec.model in ("foam", "foam_block", "seat_occupant")


def test_the_figure_constants_follow_the_configs():
    assert _foam_block.MASSES == (1.0, 1.5, 1.83, 2.5) and _foam_block.LEVELS == (0.01, 0.1, 0.2)
    assert (_foam_block.DAMPING, _foam_block.DAMPING_ALT) == (15.0, 10.0)
    assert _seat.SEAT_LEVELS == (0.02, 0.05, 0.1) and _seat.SPOT_FREQ_HZ == (3.0, 5.75, 8.0, 12.0)
    visco = jaxseat.load_config(_foam_block.config_path("foam_frf_viscoelastic"))
    elastic = jaxseat.load_config(_foam_block.config_path("foam_frf_elastic"))
    assert list(visco.freqs) == list(elastic.freqs)  # both foam modes on one grid
