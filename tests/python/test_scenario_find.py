"""deltaquad.scenarios.find: shipped scenarios by name, user files by path (cheap)."""

from pathlib import Path

import pytest

from deltaquad import scenarios
from deltaquad.sim.scenario import ScenarioError, load_scenario

ROOT = Path(__file__).resolve().parents[2]


def test_names_are_the_repository_scenarios():
    files = sorted(str(p.relative_to(ROOT / "scenarios")) for p in (ROOT / "scenarios").rglob("*.toml"))
    assert scenarios.names() == [f for f in files if not Path(f).name.startswith("_")]  # _*.toml: base files
    assert scenarios.find("ch6/_flight").is_file()  # a base file is still found by name


@pytest.mark.parametrize("name", ["hover", "hover.toml", "scenarios/hover.toml"])
def test_a_shipped_name_with_or_without_suffix(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nowhere near the repository
    p = scenarios.find(name)
    assert p.name == "hover.toml" and p.read_text() == (ROOT / "scenarios" / "hover.toml").read_text()


def test_subdirectories_and_directories():
    assert scenarios.find("ch6_2/fig6_11").name == "fig6_11.toml"
    d = scenarios.find("ch6_2")
    assert d.is_dir() and (d / "fig6_11.toml").is_file()


def test_an_existing_path_is_taken_as_given(tmp_path, monkeypatch):
    f = tmp_path / "hover.toml"  # shadows the shipped name
    f.write_text('name = "mine"\n')
    monkeypatch.chdir(tmp_path)
    assert scenarios.find("hover.toml") == Path("hover.toml")
    assert load_scenario("hover.toml").name == "mine"


def test_an_unknown_name_is_a_clear_error():
    with pytest.raises(scenarios.ScenarioNotFound, match="'nope/missing'.*hover.toml"):
        scenarios.find("nope/missing")
    with pytest.raises(ScenarioError, match="'nope'"):
        load_scenario("nope")
