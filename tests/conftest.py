"""Shared fixtures: models, their generated, symbolic and compiled functions, the logs of every
shipped scenario (helpers that are not fixtures: tests/helpers.py)."""

from __future__ import annotations

import pytest

import fixture_models
from codegen.emit.compiled import load_compiled
from codegen.emit.derived import derived_functions
from codegen.emit.generate import generate
from codegen.paths import REPO_ROOT, generated_dir
from helpers import ALL_MODELS, SHIPPED_MODELS, NumericReference, model_named, require_built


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
def logs(scenario_out):
    """``logs(ref)``: the log of shipped scenario ``ref`` (a :class:`codegen.logs.Run`), read once
    per session."""
    from codegen.logs import load_run

    cache = {}

    def get(ref):
        if ref not in cache:
            cache[ref] = load_run(ref, scenario_out)
        return cache[ref]
    return get


@pytest.fixture(scope="session")
def build_outside(tmp_path_factory):
    """``build(name)``: model ``name`` of ``fixture_models.OUTSIDE`` written, generated and compiled
    in a temporary folder, once per session; returns (model file, generated folder, library)."""
    built = {}

    def build(name):
        if name not in built:
            root = tmp_path_factory.mktemp(name)
            model_file = fixture_models.write(name, root / name)  # the folder is the model's name
            folder = generate(model_file, destination=root / "generated")
            built[name] = (model_file, folder, fixture_models.compile_shared(folder, root / "lib" / f"lib{name}.so"))
        return built[name]
    return build


@pytest.fixture(scope="session")
def fixture_build(build_outside):
    """The fixture model written, generated and compiled in a temporary folder."""
    return build_outside(fixture_models.NAME)


@pytest.fixture(scope="session", params=ALL_MODELS)
def model(request):
    return model_named(request.param, request)


@pytest.fixture(scope="session")
def per_model():
    """``per_model(kind, model, make)``: ``make()`` computed once per session for each model name.

    The fixtures below depend on ``model``, which a test module may override with more models
    (tests/test_control.py); pytest caches a session fixture by the parameter of the ``model``
    definition it first used, so they are function-scoped and keep their values here instead."""
    cache = {}

    def get(kind, model, make):
        if (kind, model.name) not in cache:
            cache[kind, model.name] = make()
        return cache[kind, model.name]
    return get


@pytest.fixture
def generated_files(model, request):
    """(folder of the generated C, built shared library) of the model under test."""
    if model.name in fixture_models.OUTSIDE:
        return request.getfixturevalue("build_outside")(model.name)[1:]
    return generated_dir(model.name), REPO_ROOT / "build" / model.name / f"lib{model.name}.so"


@pytest.fixture
def symbolic(model, generated_files, per_model):
    """Every generated function of the model, as CasADi SX functions (before code generation):
    the ones its generated C came from (derived once, codegen/emit/derived.py)."""
    return per_model("symbolic", model, lambda: derived_functions(model, generated_files[0]))


@pytest.fixture
def compiled(model, generated_files, per_model):
    require_built(generated_files[1], "make runtime")
    return per_model("compiled", model, lambda: load_compiled(model.name, *generated_files))


@pytest.fixture
def numeric(model, per_model):
    return per_model("numeric", model, lambda: NumericReference(model))
