"""Property-based search over the whole config schema (docs/accuracy.md, "Every config the schema accepts"), and the
minimal configs it found, kept as named regression cases in tests/config_cases/."""

from pathlib import Path

import pytest
from config_search import BUDGET, PROFILES, SEARCH_SEED, SEARCH_SETTINGS, Budget, check_config
from config_strategies import configs, to_toml
from hypothesis import given, note, seed, settings
from hypothesis import strategies as st

from dodgeshade.sim.keys import TAP_C, TAP_F, TAP_P, TAP_SPACE, TOGGLE_KEYS

CASES = Path(__file__).parent / "config_cases"
TOGGLES = st.sampled_from([TAP_C, TAP_C, TAP_F, TAP_P, TAP_SPACE, TAP_C | TAP_P])


def taps_of(ticks: int):
    return st.dictionaries(st.integers(0, ticks - 1), TOGGLES, max_size=4)


def search_seed(test):
    """The default profile's fixed seed (the same configs in any process); the deep profile's own."""
    return seed(SEARCH_SEED)(test) if SEARCH_SEED is not None else test


@search_seed
@SEARCH_SETTINGS
@given(configs(), taps_of(BUDGET.ticks), st.sampled_from(BUDGET.samples))
def test_every_config_the_schema_accepts_renders_and_meets_the_target(tree, taps, samples):
    text = to_toml(tree)
    note(f"config:\n{text}\ntaps: {taps}, samples: {samples}")
    check_config(text, "drawn.toml", taps, BUDGET, samples)


def test_the_strategy_draws_both_valid_and_refused_configs():
    """A search that only ever drew refused configs would check nothing. A fixed seed: a count
    of draws must not depend on the luck of one run."""
    from dodgeshade.config import parse_config
    from dodgeshade.errors import UserError

    outcomes = []

    @seed(20261220)
    @settings(max_examples=60, database=None)
    @given(configs())
    def draw(tree):
        try:
            parse_config(to_toml(tree).encode(), "drawn.toml")
            outcomes.append("valid")
        except UserError:
            outcomes.append("refused")

    draw()
    assert outcomes.count("valid") >= 10 and outcomes.count("refused") >= 1, outcomes


def case_header(text: str) -> tuple[dict[int, int], Budget, int]:
    """A case's toggles, budget and sample count, from its comment lines
    '# taps: TICK=KEY[+KEY] ...' (keys f, p, c, space), '# profile: NAME' (the default's
    budget unless given) and '# samples: N' (1 unless given)."""
    taps, budget, samples = {}, PROFILES["default"], 1
    for line in text.splitlines():
        if line.startswith("# taps:"):
            for item in line[len("# taps:") :].split():
                tick, keys = item.split("=")
                taps[int(tick)] = sum(TOGGLE_KEYS[k] for k in keys.split("+"))
        elif line.startswith("# profile:"):
            budget = PROFILES[line[len("# profile:") :].strip()]
        elif line.startswith("# samples:"):
            samples = int(line[len("# samples:") :])
    return taps, budget, samples


@pytest.mark.parametrize("path", sorted(CASES.glob("*.toml")), ids=lambda p: p.stem)
def test_config_case(path):
    text = path.read_text()
    taps, budget, samples = case_header(text)
    outcome = check_config(text, str(path), taps, budget, samples)
    assert outcome.refused is None, outcome.refused
    assert outcome.frames > 0 and outcome.compared > 0


@pytest.mark.parametrize(
    "key, value, found",
    [
        ("camera.near", 1e-300, "at least 0.001"),
        ("lights.point.star_size", 1e-300, "0 or at least 0.001"),
        ("materials.wall.shininess", 0.0009, "0 or at least 0.001"),
        ("lights.point.attenuation", [1e-300, 0.0, 0.0], "at least 1e-06"),
        ("lights.party.hue_cycle_s", 5e-324, "at least 0.001"),
        ("lights.party.wobble_amplitude", 0.41, "at most 0.4"),
    ],
)
def test_ranges_narrowed_by_the_search_are_refused_with_their_reason(key, value, found):
    from dodgeshade.config import parse_config
    from dodgeshade.errors import ConfigError

    section, name = key.rsplit(".", 1)
    text = to_toml({"arena": {"map": "###\n#P#\n###\n"}, section: {name: value}})
    with pytest.raises(ConfigError, match=found) as refused:
        parse_config(text.encode(), "narrow.toml")
    assert refused.value.where == f"key {key}"


def test_the_strategy_draws_every_key_within_its_declared_range():
    """Refusals come from the checks across keys (map, spawns, items), never from a value
    outside its own range: the search spends its time on configs the schema accepts."""
    from dodgeshade.config.keys import SCENE

    @settings(max_examples=200, database=None)
    @given(configs())
    def draw(tree):
        SCENE.check(tree, "", "drawn.toml")

    draw()


def test_the_strategy_draws_reflecting_floors_and_chrome_or_glass_actors():
    """The reflection keys are drawn (not left at their defaults): some valid configs have a mirror
    floor, some a chrome or glass player or enemy (about one in ten each)."""
    from dodgeshade.config import parse_config
    from dodgeshade.errors import UserError

    drawn = {"mirror": 0, "curved": 0}

    @seed(20261220)  # derandomize's draws depend on what ran before in the process; a seed's do not
    @settings(max_examples=200, database=None)
    @given(configs())
    def draw(tree):
        try:
            config = parse_config(to_toml(tree).encode(), "drawn.toml")
        except UserError:
            return
        materials = config["materials"]
        drawn["mirror"] += materials["floor"]["reflectivity"] > 0.0
        actors = [config["player"]["material"]] + [e.material for e in config.enemies]
        drawn["curved"] += any(materials[n]["reflectivity"] > 0.0 or materials[n]["transparency"] > 0.0 for n in actors)

    draw()
    assert drawn["mirror"] >= 2 and drawn["curved"] >= 2, drawn
