"""The generation-time choices no shipped model uses, generated on copies of planar3
(tests/fixture_models.py): each copy really generates other code, and gravity reaches the
generated dynamics. Their laws are checked against the reference and the closed-loop identities
in tests/test_control.py; their validation errors in tests/test_model.py."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import fixture_models
from codegen.emit.compiled import load_compiled, load_manifest
from codegen.emit.derived import derived_functions
from codegen.model import load_model

from helpers import OPTION_MODELS, NumericReference, assert_rel, random_states


def _law_sizes(manifest):
    return {f["name"].rsplit("_ctrl_", 1)[-1]: f["n_instructions"] for f in manifest["functions"]
            if "_ctrl_" in f["name"]}


@pytest.mark.parametrize("name", OPTION_MODELS)
def test_each_copy_generates_its_choice(build_outside, name):
    # the copy is planar3 with one choice changed: the model, the manifest and the laws say so
    model_file, folder, _ = build_outside(name)
    key, value = fixture_models.PLANAR3_VARIANTS[name]
    model, manifest, shipped = load_model(model_file), load_manifest(name, folder), load_manifest("planar3")
    if key == "gravity":
        assert model.gravity.tolist() == manifest["parameters"]["gravity"] == value
    else:
        assert getattr(model.control, key) == manifest["control"][key] == value != shipped["control"][key]
    assert manifest["code_digest"] != shipped["code_digest"]
    changed = {law for law, size in _law_sizes(manifest).items() if size != _law_sizes(shipped)[law]}
    assert "vs" in changed  # every choice reaches the VS law (gravity through c_m and c_b)


def test_gravity_reaches_the_generated_dynamics(build_outside):
    # The bridge's gravity path: the generalised gravity force is -m_total J_com^T g (the centre
    # of mass Jacobian of numeric Pinocchio, not its RNEA); the generated bias at rest must be
    # exactly that, in the symbolic functions and in the compiled C, and the forward dynamics
    # Pinocchio's ABA with the model's gravity.
    model_file, folder, library = build_outside("planar3_gravity")
    model = load_model(model_file)
    assert np.linalg.norm(model.gravity) > 9.0
    symbolic, compiled = derived_functions(model, folder), load_compiled(model.name, folder, library)
    numeric = NumericReference(model)
    pm, data = model.pin_model, numeric.data
    mass = pin.computeTotalMass(pm)
    for q, v, tau in random_states(model, 32):
        gravity_force = -mass * pin.jacobianCenterOfMass(pm, data, q).T @ model.gravity
        assert np.linalg.norm(gravity_force) > 1.0
        for functions in (symbolic, compiled):
            assert_rel(np.array(functions["bias"](q, np.zeros(model.nv))).ravel(), gravity_force, 1e-12, "g(q)")
            assert_rel(np.array(functions["fd"](q, v, tau)).ravel(), numeric.fd(q, v, tau), 1e-12, "fd")
