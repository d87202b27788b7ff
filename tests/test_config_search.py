"""Property-based search over the whole config schema (docs/config-search.md), and the
minimal configs it found, kept as named regression cases in tests/config_cases/."""

from pathlib import Path

import pytest
from hypothesis import given, note
from hypothesis import strategies as st

from config_search import BUDGET, SEARCH_SETTINGS, check_config
from config_strategies import configs, to_toml
from dodgeshade.sim.keys import TAP_C, TAP_F, TAP_P, TAP_SPACE

CASES = Path(__file__).parent / "config_cases"
TOGGLES = st.sampled_from([TAP_C, TAP_C, TAP_F, TAP_P, TAP_SPACE, TAP_C | TAP_P])


def taps_of(ticks: int):
    return st.dictionaries(st.integers(0, ticks - 1), TOGGLES, max_size=4)


@SEARCH_SETTINGS
@given(configs(), taps_of(BUDGET.ticks), st.sampled_from(BUDGET.samples))
def test_every_config_the_schema_accepts_renders_and_meets_the_target(tree, taps, samples):
    text = to_toml(tree)
    note(f"config:\n{text}\ntaps: {taps}, samples: {samples}")
    check_config(text, "drawn.toml", taps, BUDGET, samples)


def test_the_strategy_draws_both_valid_and_refused_configs():
    """A search that only ever drew refused configs would check nothing."""
    from dodgeshade.config import parse_config
    from dodgeshade.errors import UserError

    valid = refused = 0
    for tree in (configs().example() for _ in range(60)):
        try:
            parse_config(to_toml(tree).encode(), "drawn.toml")
            valid += 1
        except UserError:
            refused += 1
    assert valid >= 10 and refused >= 1, (valid, refused)


def case_taps(text: str) -> dict[int, int]:
    """A case's toggles, from its '# taps: TICK=MASK ...' comment line."""
    for line in text.splitlines():
        if line.startswith("# taps:"):
            return {int(t): int(m) for t, m in (item.split("=") for item in line[7:].split())}
    return {}


@pytest.mark.parametrize("path", sorted(CASES.glob("*.toml")), ids=lambda p: p.stem)
def test_config_case(path):
    text = path.read_text()
    outcome = check_config(text, str(path), case_taps(text), BUDGET)
    assert outcome.refused is None, outcome.refused
    assert outcome.frames > 0 and outcome.compared > 0
