"""Scenario files: the schema refuses bad input with one line naming the field."""

import pytest
from hypothesis import given
from hypothesis import strategies as st

from hil.scenario import load_scenario, paper_bench, parse_scenario, schema_docs
from hil.schema import ScenarioError


def load_text(tmp_path, text):
    path = tmp_path / "s.toml"
    path.write_text(text)
    return load_scenario(path)


def test_paper_bench_has_the_papers_phases():
    bench = paper_bench()
    assert [p.name for p in bench.phases] == ["static", "vibration", "turntable-pitch",
                                              "turntable-roll", "turntable-yaw", "turntable-all"]
    assert bench.phases[0].frames(100.0) == 11_793
    assert bench.distances_m == [100.0, 200.0] and bench.radio["packets"] >= 20_000


@pytest.mark.parametrize("text, expected", [
    ("[radio]\ndistance_m = -5\n", r"\[radio\]: distance_m = -5 is not allowed"),
    ("[radio\n", r"malformed TOML: .*line 1"),
    ("[radio]\ndistanc_m = 5\n", r"unknown key 'distanc_m'"),
    ("seed = 'x'\n", r"seed = 'x' has the wrong type"),
    ("[[phase]]\nname = 'a'\nkind = 'spin'\nsamples = 3\n", r"\[phase 1\]: kind = 'spin'"),
    ("[[phase]]\nname = 'a'\nkind = 'static'\n", r"set samples or duration_s"),
    ("[[phase]]\nname = 'a'\nkind = 'turntable'\nsamples = 5\naxes = ['pich']\n",
     r"item 'pich' is not allowed"),
    ("[rig]\nhard_iron_gauss = [0.1, 0.2]\n", r"three numbers"),
    ("[radio]\npackets = 1.5\n", r"packets = 1.5 has the wrong type"),
    ("[radio]\ndistance_m = nan\n", r"a finite number"),
])
def test_bad_scenarios_are_one_line_errors(tmp_path, text, expected):
    with pytest.raises(ScenarioError, match=expected) as info:
        load_text(tmp_path, text)
    message = str(info.value)
    assert "\n" not in message and message.startswith(str(tmp_path / "s.toml"))


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_scenario(tmp_path / "absent.toml")


def test_a_valid_file_fills_defaults(tmp_path):
    scenario = load_text(tmp_path, "seed = 4\n[radio]\ndistance_m = 150\n"
                                   "[[phase]]\nname = 'still'\nkind = 'static'\nsamples = 10\n")
    assert scenario.seed == 4 and scenario.distances_m == [150.0]
    assert scenario.phases[0].axes == ("pitch", "roll", "yaw")
    assert scenario.calibration["accel"] is True


values = st.one_of(st.integers(-10**6, 10**6), st.floats(allow_nan=True), st.text(max_size=5),
                   st.booleans(), st.lists(st.integers(), max_size=3))


@given(st.dictionaries(st.sampled_from(["seed", "radio", "rig", "phase", "extra"]),
                       st.one_of(values, st.dictionaries(st.text(max_size=8), values,
                                                         max_size=3)), max_size=4))
def test_any_document_is_accepted_or_refused_with_a_scenario_error(data):
    try:
        parse_scenario(data, "fuzz.toml")
    except ScenarioError as exc:
        assert str(exc).startswith("fuzz.toml") and "\n" not in str(exc)


def test_schema_docs_list_every_table():
    docs = schema_docs()
    for table in ("[rig]", "[calibration]", "[radio]", "[[phase]]", "distance_m"):
        assert table in docs


def test_scenario_docs_carry_the_current_schema():
    from pathlib import Path

    docs = (Path(__file__).parents[2] / "docs" / "scenarios.md").read_text()
    assert schema_docs() in docs, "docs/scenarios.md is stale: regenerate its Keys section"


def test_example_scenarios_load():
    from pathlib import Path

    examples = sorted((Path(__file__).parents[2] / "docs" / "examples").glob("*.toml"))
    assert examples
    for path in examples:
        assert load_scenario(path).phases
