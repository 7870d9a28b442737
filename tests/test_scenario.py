"""Scenario files: bad ones raise the documented errors (the bounds shared with C are in
tests/test_limits.py)."""

from __future__ import annotations

import copy
import shutil
import tomllib

import pytest

import codegen.paths
from codegen.errors import ModelError, ModelFileError
from codegen.scenario import ScenarioError, expand_refs, list_scenarios, load_scenario, validate_scenario

WRONG_TYPES = [["x"], [["x"]], {"a": 1}, True, "text", 1, [], 10**400, float("nan")]


def test_every_entry_with_every_wrong_type_gives_a_model_error():
    # a wrongly typed value anywhere: a ModelError naming the problem, never a TypeError or
    # OverflowError; what is accepted is a value of the right type (a number, a flag, a text)
    scenario = load_scenario("planar3/fast_mc")
    doc = tomllib.loads(scenario.path.read_text())
    accepted = []
    for section, table in doc.items():
        for key in table if isinstance(table, dict) else [None]:
            for wrong in WRONG_TYPES:
                changed = copy.deepcopy(doc)
                if key is None:
                    changed[section] = wrong
                else:
                    changed[section][key] = wrong
                try:
                    validate_scenario(scenario.model, scenario.path, changed)
                    accepted.append((section, key, wrong))
                except ModelError:
                    pass
    assert all(wrong == 1 or section == "description" for section, key, wrong in accepted), accepted


@pytest.fixture
def models_dir(tmp_path, monkeypatch):
    """An empty models folder in place of the repository's."""
    folder = tmp_path / "models"
    folder.mkdir()
    monkeypatch.setattr(codegen.paths, "MODELS_DIR", folder)
    return folder


def test_a_scenario_that_is_not_utf8_is_refused(models_dir):
    shutil.copytree(codegen.paths.REPO_ROOT / "models" / "planar3", models_dir / "planar3")
    path = models_dir / "planar3" / "scenarios" / "slow_vs.toml"
    path.write_bytes(path.read_bytes().replace(b"slow motion", b"slow \xe9 motion", 1))
    with pytest.raises(ScenarioError, match=r"not UTF-8 text \(byte 0xe9 at offset"):
        load_scenario("planar3/slow_vs")


def test_an_unknown_model_or_one_without_scenarios_is_an_error(models_dir):
    # `fbm simulate nomodel` did nothing and reported success
    with pytest.raises(ScenarioError, match="no model 'nomodel'"):
        list_scenarios("nomodel")
    (models_dir / "empty").mkdir()
    with pytest.raises(ScenarioError, match="model 'empty' has no scenario"):
        expand_refs(["empty"])
    assert issubclass(ScenarioError, ModelFileError)


def test_expand_refs_keeps_scenarios_and_expands_models():
    assert expand_refs(["planar3/slow_vs"]) == ["planar3/slow_vs"]
    files = sorted((codegen.paths.MODELS_DIR / "planar3" / "scenarios").glob("*.toml"))
    assert expand_refs(["planar3"]) == [f"planar3/{p.stem}" for p in files] and files
