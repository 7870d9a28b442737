"""Shared fixtures: models, their generated, symbolic and compiled functions, the logs of every
shipped scenario (helpers that are not fixtures: tests/helpers.py)."""

from __future__ import annotations

import pytest

import fixture_models
from codegen.emit.compiled import load_compiled
from codegen.emit.derived import derived_functions
from codegen.emit.generate import generate
from codegen.model import load_model
from codegen.paths import REPO_ROOT, generated_dir
from helpers import ALL_MODELS, SHIPPED_MODELS, NumericReference, require_built


@pytest.fixture(scope="session")
def scenario_out(tmp_path_factory):
    """Every shipped scenario run once by the C runtime; the folder of their logs."""
    from codegen.scenario import list_scenarios
    from codegen.sim.simulate import run_scenario

    from codegen.sim.simulate import sil_executable

    out = tmp_path_factory.mktemp("out")
    for name in SHIPPED_MODELS:
        require_built(sil_executable(name), "make runtime")
        for ref in list_scenarios(name):
            run_scenario(ref, out_dir=out, progress=False)
    return out


@pytest.fixture(scope="session")
def fixture_build(tmp_path_factory):
    """The fixture model written, generated and compiled in a temporary folder."""
    root = tmp_path_factory.mktemp(fixture_models.NAME)
    model_file = fixture_models.write_fixture(root / fixture_models.NAME)
    folder = generate(model_file, destination=root / "generated")
    library = fixture_models.compile_shared(folder, root / "lib" / f"lib{fixture_models.NAME}.so")
    return model_file, folder, library


@pytest.fixture(scope="session", params=ALL_MODELS)
def model(request):
    if request.param == fixture_models.NAME:
        return load_model(request.getfixturevalue("fixture_build")[0])
    return load_model(request.param)


@pytest.fixture(scope="session")
def generated_files(model, request):
    """(folder of the generated C, built shared library) of the model under test."""
    if model.name == fixture_models.NAME:
        return request.getfixturevalue("fixture_build")[1:]
    return generated_dir(model.name), REPO_ROOT / "build" / model.name / f"lib{model.name}.so"


@pytest.fixture(scope="session")
def symbolic(model, generated_files):
    """Every generated function of the model, as CasADi SX functions (before code generation):
    the ones its generated C came from (derived once, codegen/emit/derived.py)."""
    return derived_functions(model, generated_files[0])


@pytest.fixture(scope="session")
def compiled(model, generated_files):
    require_built(generated_files[1], "make runtime")
    return load_compiled(model.name, *generated_files)


@pytest.fixture(scope="session")
def numeric(model):
    return NumericReference(model)
