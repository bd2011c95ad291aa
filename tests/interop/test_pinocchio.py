"""`hodyn dynamics` against Pinocchio (an independent rigid-body dynamics library) on real URDFs
that nobody in this project wrote: Franka Panda (7-DOF arm, fingers locked at 0) and UR5, from the
PyPI package example-robot-data, loaded from the venv (not copied into the repo).

Per robot, 20 random states (fixed seed) of (q, q', q'', q''', q''''):
  Q            vs pin.rnea                                        ≤ 1e-9 relative
  Q'           vs computeRNEADerivatives and the chain rule       ≤ 1e-9 relative
  Q''          vs Richardson extrapolation of the exact Q'(t)     ≤ 1e-7 relative
  E^(0)        vs computeKineticEnergy (and per body)             ≤ 1e-10 relative
and beyond those, the acceleration energies from Pinocchio's body kinematics:
  E^(1)        exact, from c̈ and R̈ of every body (and per body)  ≤ 1e-10 relative
  E^(2), E^(3) Richardson derivatives of the exact c̈(t), R̈(t)     ≤ 1e-7 relative
Tolerances of Q, Q', Q'', E^(0) are the agreement bounds of docs/validation.md; E^(1) takes
E^(0)'s (both are exact sums of squares of exact kinematics), E^(2) and E^(3) take the one of Q''
(all three are Richardson references). "Relative" is against the largest magnitude of the reference vector
(see assert_close) with a floor of 1 unit.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import example_robot_data_dir, hodyn_json
from pin_reference import JointState, PinocchioArm

SEED = 20261214
STATES_PER_ROBOT = 20

ROBOTS = {
    # Panda: 9 movable joints; the two fingers (panda_finger_joint2 mimics joint1) are not listed,
    # so hodyn locks them at 0, and the reference model locks them at 0 with buildReducedModel.
    "panda": ("panda_description/urdf/panda.urdf", [f"panda_joint{i}" for i in range(1, 8)]),
    "ur5": (
        "ur_description/urdf/ur5_robot.urdf",
        ["shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint", "wrist_1_joint", "wrist_2_joint", "wrist_3_joint"],
    ),
}

# Ranges of the random states: positions within the joint limits (clipped to ±π), and
# derivatives a fast arm motion reaches (Panda's velocity limits are 2.2–2.6 rad/s).
QD_MAX, QDD_MAX, QDDD_MAX, QDDDD_MAX = 2.0, 5.0, 20.0, 100.0

# Richardson step for Q'' (s). Its error estimate is checked per state (≤ 1 % of the tolerance);
# at 1e-3 s it was ~4e-10 relative on these robots in the ranges above, rounding ~1e-12.
RICHARDSON_STEP = 1e-3

TOL_Q = 1e-9  # the Pinocchio agreement bound (docs/validation.md)
TOL_QD = 1e-9  # the Pinocchio agreement bound (docs/validation.md)
TOL_QDD = 1e-7  # the Pinocchio agreement bound (docs/validation.md)
TOL_E0 = 1e-10  # the Pinocchio agreement bound (docs/validation.md)
TOL_E1 = 1e-10  # exact reference, like E^(0)
TOL_E23 = 1e-7  # Richardson references, like Q''
# Richardson steps of the E^(2) (first difference) and E^(3) (second difference) references;
# error estimates measured ≤ 3e-11 and ≤ 4e-10 relative (E^(3) is rounding-limited at 1e-3).
ENERGY_STEP = {2: 5e-4, 3: 1e-3}


def assert_close(actual, expected, rel: float, what: str, floor: float = 1.0, names=None) -> None:
    """max_i |actual_i − expected_i| ≤ rel · max(max_i |expected_i|, floor).

    Why relative to the vector's largest element and not per element: a floating-point RNEA's
    rounding error scales with the largest terms it sums (the big joint torques), not with each
    output element, so a joint whose torque happens to nearly cancel (a wrist torque near 0)
    would otherwise demand an accuracy no implementation has. The floor (1 N·m, 1 N·m/s, 1 J, …)
    only matters when the whole vector is tiny, which these ranges never produce.
    """
    actual = np.atleast_1d(np.asarray(actual, dtype=float))
    expected = np.atleast_1d(np.asarray(expected, dtype=float))
    assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != reference {expected.shape}"
    assert np.all(np.isfinite(actual)), f"{what}: non-finite values {actual}"
    scale = max(float(np.max(np.abs(expected))), floor)
    error = np.abs(actual - expected)
    worst = int(np.argmax(error))
    label = names[worst] if names is not None else worst
    assert error[worst] <= rel * scale, (
        f"{what}: |Δ| = {error[worst]:.3e} at {label} (hodyn {float(actual[worst])!r}, reference {float(expected[worst])!r}) "
        f"> {rel:g} × scale {scale:.4g}"
    )


def random_states(arm: PinocchioArm, count: int, seed: int) -> list[JointState]:
    rng = np.random.default_rng(seed)
    lower = np.clip(arm.from_tangent_limits("lower"), -np.pi, np.pi)
    upper = np.clip(arm.from_tangent_limits("upper"), -np.pi, np.pi)
    n = len(arm.joint_names)
    return [
        JointState(
            q=rng.uniform(lower, upper),
            qd=rng.uniform(-QD_MAX, QD_MAX, n),
            qdd=rng.uniform(-QDD_MAX, QDD_MAX, n),
            qddd=rng.uniform(-QDDD_MAX, QDDD_MAX, n),
            qdddd=rng.uniform(-QDDDD_MAX, QDDDD_MAX, n),
        )
        for _ in range(count)
    ]


class Case:
    """One robot: the URDF, its reference model and the random states."""

    def __init__(self, key: str):
        relative, joints = ROBOTS[key]
        self.key = key
        self.urdf = example_robot_data_dir() / relative
        self.joints = joints
        self.arm = PinocchioArm(self.urdf, joints)
        self.states = random_states(self.arm, STATES_PER_ROBOT, SEED + sum(map(ord, key)))


@pytest.fixture(scope="module", params=sorted(ROBOTS))
def case(request) -> Case:
    return Case(request.param)


@pytest.fixture(scope="module")
def hodyn_outputs(case: Case, hodyn_bin: Path, tmp_path_factory) -> list[dict]:
    """`hodyn dynamics` on every state of the case (default gravity, like Pinocchio's)."""
    folder = tmp_path_factory.mktemp(f"states-{case.key}")
    outputs = []
    for index, state in enumerate(case.states):
        state_file = folder / f"state{index:02}.json"
        state_file.write_text(json.dumps(state.to_json(case.joints)))
        out = hodyn_json(
            hodyn_bin, "dynamics", "--urdf", str(case.urdf), "--state", str(state_file), "--joints", ",".join(case.joints)
        )
        assert out.get("name") == case.joints, f"{case.key} state {index}: name {out.get('name')} != {case.joints}"
        outputs.append(out)
    return outputs


# --- the reference on its own (runs without hodyn) ---


def test_reference_gravity_matches_hodyn_default(case: Case):
    """hodyn's default gravity is (0, 0, −9.81) (docs/interfaces.md); so must the reference's be."""
    np.testing.assert_array_equal(case.arm.model.gravity.linear, [0.0, 0.0, -9.81])


def test_reference_first_derivative_is_consistent(case: Case):
    """The chain-rule Q' equals a Richardson difference of Q along the path (checks the path
    conventions, the view copies and the upper-triangular dtau_da of the reference itself).
    Tolerance: the numeric derivative's own error (~1e-11 relative here) with margin."""
    for index, state in enumerate(case.states):
        numeric, estimate = case.arm.torque_first_derivative_numeric(state, RICHARDSON_STEP)
        exact = case.arm.torque_first_derivative(state)
        scale = max(np.max(np.abs(exact)), 1.0)
        assert np.max(estimate) <= 1e-9 * scale, f"{case.key} state {index}: numeric Q' not converged"
        assert_close(numeric, exact, 1e-9, f"{case.key} state {index}: reference Q' chain rule", names=case.joints)


def test_reference_second_derivative_converged(case: Case):
    """The Richardson Q'' reference is accurate to ≤ 1 % of the Q'' tolerance."""
    for index, state in enumerate(case.states):
        value, estimate = case.arm.torque_second_derivative(state, RICHARDSON_STEP)
        scale = max(np.max(np.abs(value)), 1.0)
        assert np.max(estimate) <= 0.01 * TOL_QDD * scale, (
            f"{case.key} state {index}: Richardson Q'' error estimate {np.max(estimate):.3e} too large"
        )


def test_reference_energies_converged(case: Case):
    """The Richardson E^(2), E^(3) references are accurate to ≤ 1 % of their tolerance."""
    for index, state in enumerate(case.states):
        first_order, _ = case.arm.acceleration_energy_per_body(state, 1, 0.0)
        assert all(value >= 0.0 for value in first_order.values())
        for order, step in ENERGY_STEP.items():
            per_body, estimate = case.arm.acceleration_energy_per_body(state, order, step)
            total = sum(per_body.values())
            assert estimate <= 0.01 * TOL_E23 * total, (
                f"{case.key} state {index}: E^({order}) reference error estimate {estimate:.3e} of {total:.4g}"
            )


# --- hodyn against the reference ---


def test_torque(case: Case, hodyn_outputs):
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        assert_close(out["effort"], case.arm.torque(state), TOL_Q, f"{case.key} state {index}: Q", names=case.joints)


def test_torque_first_derivative(case: Case, hodyn_outputs):
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        assert_close(
            out["effort_first_derivative"],
            case.arm.torque_first_derivative(state),
            TOL_QD,
            f"{case.key} state {index}: Q'",
            names=case.joints,
        )


def test_torque_second_derivative(case: Case, hodyn_outputs):
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        reference, _ = case.arm.torque_second_derivative(state, RICHARDSON_STEP)
        assert_close(
            out["effort_second_derivative"], reference, TOL_QDD, f"{case.key} state {index}: Q''", names=case.joints
        )


def test_kinetic_energy(case: Case, hodyn_outputs):
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        energy = out["energy"]
        assert len(energy) == 4 and all(np.isfinite(energy)), f"{case.key} state {index}: energy {energy}"
        assert min(energy) >= 0.0, f"{case.key} state {index}: negative energy {energy}"
        assert_close(energy[0], case.arm.kinetic_energy(state), TOL_E0, f"{case.key} state {index}: E^(0)")


def assert_per_body(case: Case, index: int, out: dict, order: int, reference: dict[int, float], rel: float) -> None:
    """hodyn's per-link E^(order), summed over the links rigidly attached to each moving body (so
    it holds whether hodyn lists merged fixed links separately or not), against the reference per
    body; links fixed to the world must have exactly 0."""
    per_link = out["energy_per_link"]
    assert per_link, f"{case.key} state {index}: empty energy_per_link"
    summed = {body: 0.0 for body in reference}
    for link, energies in per_link.items():
        assert len(energies) == 4, f"{case.key} state {index}: energy_per_link[{link}] = {energies}"
        body = case.arm.body_of_link(link)
        if body == 0:
            assert energies[order] == 0.0, f"{case.key} state {index}: fixed link {link} has E{order} {energies[order]}"
        else:
            summed[body] += energies[order]
    bodies = sorted(reference)
    assert_close(
        [summed[b] for b in bodies],
        [reference[b] for b in bodies],
        rel,
        f"{case.key} state {index}: E^({order}) per body",
        names=[case.arm.model.names[b] for b in bodies],
    )
    # The total is the sum of the parts (to rounding: 1e-12 relative for a ≤ 20-term sum).
    total = sum(energies[order] for energies in per_link.values())
    assert_close(total, out["energy"][order], 1e-12, f"{case.key} state {index}: sum of per-link E{order}")


def test_kinetic_energy_per_body(case: Case, hodyn_outputs):
    """Per-link E^(0) against ½ vᵀ I v per body."""
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        assert_per_body(case, index, out, 0, case.arm.kinetic_energy_per_body(state), TOL_E0)


def test_acceleration_energies(case: Case, hodyn_outputs):
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        first_order, _ = case.arm.acceleration_energy_per_body(state, 1, 0.0)
        assert_close(out["energy"][1], sum(first_order.values()), TOL_E1, f"{case.key} state {index}: E^(1)")
        for order, step in ENERGY_STEP.items():
            per_body, _ = case.arm.acceleration_energy_per_body(state, order, step)
            assert_close(
                out["energy"][order], sum(per_body.values()), TOL_E23, f"{case.key} state {index}: E^({order})"
            )


def test_first_order_energy_per_body(case: Case, hodyn_outputs):
    """Per-link E^(1) against the exact reference per body."""
    for index, (state, out) in enumerate(zip(case.states, hodyn_outputs)):
        reference, _ = case.arm.acceleration_energy_per_body(state, 1, 0.0)
        assert_per_body(case, index, out, 1, reference, TOL_E1)


def test_torque_with_explicit_gravity(case: Case, hodyn_bin: Path, tmp_path: Path):
    """`--gravity gx,gy,gz` (world = root link coordinates) against Pinocchio with that gravity,
    on 3 states; a tilted vector so that a mix-up of axes or signs shows. Tolerances as above."""
    import pinocchio as pin

    gravity = np.array([1.5, -2.0, -9.0])
    arm = PinocchioArm(case.urdf, case.joints)
    arm.model.gravity = pin.Motion(np.concatenate([gravity, np.zeros(3)]))
    for index, state in enumerate(case.states[:3]):
        state_file = tmp_path / f"state{index}.json"
        state_file.write_text(json.dumps(state.to_json(case.joints)))
        out = hodyn_json(
            hodyn_bin, "dynamics", "--urdf", str(case.urdf), "--state", str(state_file),
            "--joints", ",".join(case.joints), "--gravity", ",".join(map(str, gravity)),
        )
        what = f"{case.key} state {index}, gravity {gravity.tolist()}"
        assert_close(out["effort"], arm.torque(state), TOL_Q, f"{what}: Q", names=case.joints)
        assert_close(out["effort_first_derivative"], arm.torque_first_derivative(state), TOL_QD, f"{what}: Q'",
                     names=case.joints)
