"""Shared fixtures: models, their generated, symbolic and compiled functions, the logs of every
shipped scenario (helpers that are not fixtures: tests/helpers.py)."""

from __future__ import annotations

import os
import signal
import subprocess
from types import SimpleNamespace

import pytest

import fixture_models
from codegen.emit.compiled import load_compiled
from codegen.emit.derived import derived_functions
from codegen.emit.generate import generate
from codegen.model import load_model
from codegen.paths import REPO_ROOT, generated_dir
from helpers import ALL_MODELS, SHIPPED_MODELS, NumericReference, model_named, require_built


def pytest_configure(config):
    """SIGINT acts as at a terminal, also when the suite was started with it ignored (a
    background job of a shell without job control, `nohup`): the tests of Ctrl-C send it to this
    process and to the commands it starts, which inherit an ignored SIGINT through exec."""
    if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)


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


def make(*targets, **variables):
    """Run the project's Makefile as a user would (outside any make running this test)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    command = ["make", "-C", str(REPO_ROOT), "--no-print-directory",
               *(f"{key}={value}" for key, value in variables.items()), *map(str, targets)]
    result = subprocess.run(command, capture_output=True, text=True, env=env, timeout=900)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result.stdout


@pytest.fixture(scope="session")
def vendor(tmp_path_factory):
    """The own-robot walk in a temporary folder, as a user runs it: ``fbm new-model`` on the
    vendor-style URDF of fixture_models, make (generate, build), one SIL run of the first scenario."""
    from codegen.cli import main
    from codegen.sim.simulate import run_scenario

    root = tmp_path_factory.mktemp("own_robot")
    name = fixture_models.VENDOR_NAME
    urdf = fixture_models.write_vendor_urdf(root / "vendor")
    assert main(["new-model", name, "--urdf", str(urdf), "--into", str(root / "models")]) == 0
    folder = root / "models" / name
    build, generated = root / "build" / name, root / "generated" / name
    make(build / "fbm_sil", build / f"lib{name}.so", MODEL_DIRS=folder, GEN_DIR=root / "generated",
         BUILD_DIR=root / "build")
    scenario = folder / "scenarios" / "first.toml"
    metrics = run_scenario(scenario, out_dir=root / "out", progress=False, executable=build / "fbm_sil",
                           generated=generated)
    model = load_model(folder)
    reference = fixture_models.pinocchio_reference(urdf, ("x", "y"), dict(model.locked), model.gravity)
    return SimpleNamespace(root=root, urdf=urdf, folder=folder, generated=generated, build=build,
                           scenario=scenario, metrics=metrics, model=model, reference=reference,
                           compiled=load_compiled(name, generated, build / f"lib{name}.so"))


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
    if model.name == fixture_models.NAME:
        return request.getfixturevalue("fixture_build")[1:]
    if model.name == fixture_models.VENDOR_NAME:
        vendor = request.getfixturevalue("vendor")
        return vendor.generated, vendor.build / f"lib{model.name}.so"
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
