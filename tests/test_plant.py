"""The parametric plant ``<model>_fd_param``: at the nominal parameters it is ``<model>_fd`` and
numeric Pinocchio's ABA; at other masses, centres of mass, inertias, payloads, stiffness and
damping it is numeric Pinocchio's ABA on a model rebuilt with them."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from codegen.contract import plant_nominal, plant_slices

from helpers import assert_rel, random_plants, random_states

#: As the generated terms against numeric Pinocchio (docs/design.md, "Tests and tolerances").
RTOL = 1e-12


def test_nominal_fd_param_is_fd_and_numeric_pinocchio(model, compiled, numeric):
    nominal = plant_nominal(model)
    for q, v, tau in random_states(model, 64, seed=11):
        fd = np.array(compiled["fd"](q, v, tau)).ravel()
        param = np.array(compiled["fd_param"](q, v, tau, nominal)).ravel()
        assert_rel(param, fd, RTOL, "fd_param at the nominal plant against fd")
        assert_rel(param, numeric.fd(q, v, tau), RTOL, "fd_param at the nominal plant against Pinocchio")


def test_fd_param_is_numeric_pinocchio_on_the_changed_model(model, compiled, numeric):
    states = random_states(model, 64, seed=12)
    for (q, v, tau), plant in zip(states, random_plants(model, len(states), seed=13)):
        param = np.array(compiled["fd_param"](q, v, tau, plant)).ravel()
        assert_rel(param, numeric.fd_param(q, v, tau, plant), RTOL, "fd_param against Pinocchio")
        # a plant that differs from the model does change the dynamics (by more than rounding)
        assert np.linalg.norm(param - numeric.fd(q, v, tau)) > 1e-6 * np.linalg.norm(param)


def test_payload_is_a_point_mass_at_the_tip(model, compiled, numeric):
    """A closed form: at rest a point mass m_p at the end-effector frame adds m_p J^T J to the mass
    matrix and - m_p J^T g to the gravity force (J the frame's linear Jacobian), so
    a = (M + m_p J^T J)^-1 (f - G + m_p J^T g) with the nominal M, G and generalised force f."""
    pm, data = model.pin_model, model.pin_model.createData()
    frame = pm.getFrameId(model.ee_frame)
    total = sum(i.mass for i in pm.inertias)
    for (q, _, tau), m_p in zip(random_states(model, 16, seed=14), np.linspace(0.05, 1.0, 16) * total):
        v = np.zeros(model.nv)
        plant = plant_nominal(model)
        plant[plant_slices(model)["payload"]] = m_p
        pin.computeJointJacobians(pm, data, q)
        pin.updateFramePlacements(pm, data)
        J = pin.getFrameJacobian(pm, data, frame, pin.LOCAL_WORLD_ALIGNED)[:3]
        g = pm.gravity.linear
        expected = np.linalg.solve(numeric.mass(q) + m_p * J.T @ J,
                                   numeric.generalised_force(q, v, tau) - numeric.bias(q, v) + m_p * J.T @ g)
        actual = np.array(compiled["fd_param"](q, v, tau, plant)).ravel()
        assert_rel(actual, expected, 1e-10, f"payload {m_p:.3g} kg against the closed form")
