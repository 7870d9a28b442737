"""Generated C against the CasADi functions it came from; the manifest; reproducibility."""

from __future__ import annotations

import ctypes
import re

import numpy as np
import pytest

from codegen.emit.compiled import load_manifest
from codegen.emit.generate import generate
from codegen.paths import REPO_ROOT

from helpers import assert_rel, random_control_inputs

REQUIRED_KEYS = {"library", "urdf", "model_file", "flexible_joints", "actuated_joints",
                 "end_effector_frame", "je_frame", "input_hash", "casadi", "pinocchio", "functions"}
REQUIRED_FUNCTIONS = {"mass", "bias", "Hbm", "Je", "detA", "fd", "A", "Jedot_qdot", "Hbmdot_qdot",
                      "Jcom", "Lbm", "Hb", "Hm", "tip", "ctrl_vs", "ctrl_vs_off", "ctrl_mc", "fd_param"}


def test_compiled_c_matches_casadi(model, symbolic, compiled):
    assert set(compiled) == set(symbolic)
    rng = np.random.default_rng(7)
    for inputs in random_control_inputs(model, 100):
        inputs["tau"] = rng.normal(0.0, 1.0, model.n)
        for term, f in symbolic.items():
            args = [inputs[f.name_in(i)] for i in range(f.n_in())]
            expected, actual = f.call(args), compiled[term].call(args)
            for i, (a, e) in enumerate(zip(actual, expected)):
                assert_rel(np.array(a), np.array(e), 1e-14, f"{term} output {i}")


def test_manifest_describes_the_functions(model, symbolic, generated_files):
    manifest = load_manifest(model.name, generated_files[0])
    assert REQUIRED_KEYS <= set(manifest)
    names = {f["name"] for f in manifest["functions"]}
    assert {f"{model.name}_{t}" for t in REQUIRED_FUNCTIONS} <= names
    assert manifest["flexible_joints"] == list(model.flexible_joints)
    assert manifest["actuated_joints"] == list(model.actuated_joints)
    assert manifest["library"] == f"build/{model.name}/lib{model.name}.so"
    for entry in manifest["functions"]:
        f = symbolic[entry["name"][len(model.name) + 1:]]
        assert [i["shape"] for i in entry["inputs"]] == [[f.size1_in(i), f.size2_in(i)] for i in range(f.n_in())]
        assert [o["shape"] for o in entry["outputs"]] == [[f.size1_out(i), f.size2_out(i)] for i in range(f.n_out())]


def test_work_sizes_are_those_the_compiled_functions_report(model, generated_files):
    """The header's and the manifest's work sizes are what the compiled ``<name>_work()``
    reports (what the runtime checks at init), not CasADi's virtual-machine work."""
    manifest = load_manifest(model.name, generated_files[0])
    header = (generated_files[0] / f"{model.name}_model.h").read_text()
    library = ctypes.CDLL(str(generated_files[1]))
    for entry in manifest["functions"]:
        sizes = [ctypes.c_longlong(-1) for _ in range(4)]       # casadi_int: long long
        assert getattr(library, entry["name"] + "_work")(*map(ctypes.byref, sizes)) == 0
        reported = dict(zip(("sz_arg", "sz_res", "sz_iw", "sz_w"), (x.value for x in sizes)))
        assert entry["work"] == reported, entry["name"]
        for key, size in reported.items():
            assert f"#define {entry['name'].upper()}_{key.upper()} {size}\n" in header


def test_outputs_are_dense(symbolic):
    for f in symbolic.values():
        for i in range(f.n_out()):
            assert f.sparsity_out(i).is_dense(), f"{f.name()} output {i} is sparse"


@pytest.mark.slow  # 10 to 25 s
def test_regeneration_is_byte_identical_to_the_committed_files(model, generated_files, tmp_path):
    committed = generated_files[0]
    fresh = generate(model.model_file, destination=tmp_path / model.name)
    names = sorted(p.name for p in committed.iterdir())
    assert names == sorted(p.name for p in fresh.iterdir())
    for name in names:
        assert (fresh / name).read_bytes() == (committed / name).read_bytes(), \
            f"generated/{model.name}/{name} differs from a fresh generation: run `make generate` and commit"


def test_generated_files_have_no_timestamp_or_absolute_path(model, generated_files):
    stamp = re.compile(rb"(19|20)\d\d-\d\d-\d\d[ T]\d\d:\d\d")
    for path in generated_files[0].iterdir():
        data = path.read_bytes()
        assert str(REPO_ROOT).encode() not in data, f"{path.name} holds an absolute path"
        assert str(model.model_file.parent).encode() not in data, f"{path.name} holds an absolute path"
        assert not stamp.search(data), f"{path.name} holds a timestamp"


def test_dimension_macros_match_the_model(model, generated_files):
    text = (generated_files[0] / f"{model.name}_model.h").read_text()
    up = model.name.upper()
    for macro, value in ((f"{up}_NV", model.nv), (f"{up}_NB", model.k), (f"{up}_NA", model.n),
                         (f"{up}_NT", model.m)):
        assert re.search(rf"#define {macro} {value}\b", text), macro
