"""Reference dynamics from Pinocchio (PyPI `pin`), for comparison with `hodyn dynamics`.

Everything here is in the joint order the caller gives (hodyn's `--joints`), never Pinocchio's
internal order. Joints of the URDF that are not listed are locked at 0 (as hodyn does), with
`buildReducedModel`, which merges the locked bodies' inertia into their parents.

Time derivatives of the joint torques along the polynomial path
    q(t) = q + q' t + q'' t²/2 + q''' t³/6 + q'''' t⁴/24:
  Q   = rnea(q, q', q'')
  Q'  = ∂Q/∂q·q' + ∂Q/∂v·q'' + ∂Q/∂a·q'''   (computeRNEADerivatives, exact)
  Q'' = d/dt Q'(t) at t = 0, by Richardson extrapolation of central differences of the exact Q'(t).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class JointState:
    """q and its first four time derivatives, in the caller's joint order."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    qddd: np.ndarray
    qdddd: np.ndarray

    def along_path(self, t: float) -> JointState:
        """The state at time t on the quartic path through (q, ..., q'''') at t = 0."""
        return JointState(
            q=self.q + self.qd * t + self.qdd * t**2 / 2 + self.qddd * t**3 / 6 + self.qdddd * t**4 / 24,
            qd=self.qd + self.qdd * t + self.qddd * t**2 / 2 + self.qdddd * t**3 / 6,
            qdd=self.qdd + self.qddd * t + self.qdddd * t**2 / 2,
            qddd=self.qddd + self.qdddd * t,
            qdddd=self.qdddd,
        )

    def to_json(self, names: list[str]) -> dict:
        """The `hodyn dynamics --state` document (docs/interfaces.md)."""
        return {
            "name": list(names),
            "q": self.q.tolist(),
            "qd": self.qd.tolist(),
            "qdd": self.qdd.tolist(),
            "qddd": self.qddd.tolist(),
            "qdddd": self.qdddd.tolist(),
        }


class PinocchioArm:
    def __init__(self, urdf: Path, joint_names: list[str]):
        full = pin.buildModelFromUrdf(str(urdf))
        movable = [full.names[j] for j in range(1, full.njoints)]
        unknown = [n for n in joint_names if n not in movable]
        if unknown:
            raise ValueError(f"{urdf}: joints {unknown} not among the movable joints {movable}")
        locked_ids = [full.getJointId(n) for n in movable if n not in joint_names]
        # Neutral = 0 for revolute/prismatic and angle 0 (cos 1, sin 0) for continuous joints.
        self.model = pin.buildReducedModel(full, locked_ids, pin.neutral(full))
        self.data = self.model.createData()
        self.joint_names = list(joint_names)
        self.joint_ids = [self.model.getJointId(n) for n in joint_names]
        for name, jid in zip(joint_names, self.joint_ids):
            if self.model.joints[jid].nv != 1:
                raise ValueError(f"{urdf}: joint {name} has nv={self.model.joints[jid].nv}, expected 1")
        if sorted(self.model.joints[j].idx_v for j in self.joint_ids) != list(range(self.model.nv)):
            raise ValueError(f"{urdf}: the listed joints do not cover the reduced model's {self.model.nv} dofs")
        self.idx_v = np.array([self.model.joints[j].idx_v for j in self.joint_ids])

    # --- conversions between the caller's joint order and Pinocchio's vectors ---

    def configuration(self, angles: np.ndarray) -> np.ndarray:
        q = pin.neutral(self.model)
        for jid, x in zip(self.joint_ids, angles):
            joint = self.model.joints[jid]
            if joint.nq == 1:
                q[joint.idx_q] = x
            elif joint.nq == 2:  # continuous joint: (cos, sin) of the angle
                q[joint.idx_q] = np.cos(x)
                q[joint.idx_q + 1] = np.sin(x)
            else:
                raise ValueError(f"joint {self.model.names[jid]} has nq={joint.nq}")
        return q

    def tangent(self, values: np.ndarray) -> np.ndarray:
        v = np.zeros(self.model.nv)
        v[self.idx_v] = values
        return v

    def from_tangent(self, v: np.ndarray) -> np.ndarray:
        return np.array(v[self.idx_v], dtype=float)

    def from_tangent_limits(self, which: str) -> np.ndarray:
        """Position limits ("lower" or "upper") per listed joint; ∓π for continuous joints."""
        limits = self.model.lowerPositionLimit if which == "lower" else self.model.upperPositionLimit
        out = []
        for jid in self.joint_ids:
            joint = self.model.joints[jid]
            out.append(limits[joint.idx_q] if joint.nq == 1 else (-np.pi if which == "lower" else np.pi))
        return np.array(out, dtype=float)

    # --- reference values ---

    def torque(self, s: JointState) -> np.ndarray:
        """Q = M(q) q'' + C(q, q') q' + g(q) with the model's gravity."""
        tau = pin.rnea(self.model, self.data, self.configuration(s.q), self.tangent(s.qd), self.tangent(s.qdd))
        return self.from_tangent(tau.copy())

    def torque_first_derivative(self, s: JointState) -> np.ndarray:
        """Q' by the chain rule through Pinocchio's analytical RNEA derivatives."""
        v, a, j = self.tangent(s.qd), self.tangent(s.qdd), self.tangent(s.qddd)
        dtau_dq, dtau_dv, dtau_da = pin.computeRNEADerivatives(
            self.model, self.data, self.configuration(s.q), v, a
        )
        # The returned arrays are views into self.data: copy before the next call overwrites them.
        dtau_dq, dtau_dv = np.array(dtau_dq, copy=True), np.array(dtau_dv, copy=True)
        # dtau_da is data.M, of which Pinocchio fills only the upper triangle: symmetrize.
        mass = np.triu(np.array(dtau_da, copy=True))
        mass = mass + np.triu(mass, 1).T
        return self.from_tangent(dtau_dq @ v + dtau_dv @ a + mass @ j)

    def torque_second_derivative(self, s: JointState, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Q'' = d/dt Q'(t) at 0, and an estimate of its error.

        Central differences D(h) = (Q'(h) − Q'(−h)) / 2h have error c₂h² + c₄h⁴ + …; Richardson
        R(h) = (4 D(h/2) − D(h)) / 3 removes the h² term, leaving O(h⁴) plus rounding
        ~ ε·|Q'|/h. The error estimate is |R(h) − R(2h)| (the O(h⁴) term shrinks 16× from 2h to h,
        so R(2h) − R(h) ≈ 15/16 of R(2h)'s error, a safe bound for R(h)'s).
        """

        def central(step: float) -> np.ndarray:
            ahead = self.torque_first_derivative(s.along_path(step))
            behind = self.torque_first_derivative(s.along_path(-step))
            return (ahead - behind) / (2 * step)

        def richardson(step: float) -> np.ndarray:
            return (4 * central(step / 2) - central(step)) / 3

        value = richardson(h)
        return value, np.abs(value - richardson(2 * h))

    def torque_first_derivative_numeric(self, s: JointState, h: float) -> tuple[np.ndarray, np.ndarray]:
        """Q' by Richardson-extrapolated central differences of Q(t) along the path (a self-check of
        the chain rule and of the path conventions above), with an error estimate as above."""

        def central(step: float) -> np.ndarray:
            return (self.torque(s.along_path(step)) - self.torque(s.along_path(-step))) / (2 * step)

        def richardson(step: float) -> np.ndarray:
            return (4 * central(step / 2) - central(step)) / 3

        value = richardson(h)
        return value, np.abs(value - richardson(2 * h))

    def kinetic_energy(self, s: JointState) -> float:
        """E^(0) = ½ q'ᵀ M(q) q'."""
        return float(pin.computeKineticEnergy(self.model, self.data, self.configuration(s.q), self.tangent(s.qd)))

    def kinetic_energy_per_body(self, s: JointState) -> dict[int, float]:
        """½ vᵀ I v of each moving body (a joint's body, with every link rigidly attached to it)."""
        pin.forwardKinematics(self.model, self.data, self.configuration(s.q), self.tangent(s.qd))
        energies = {}
        for jid in range(1, self.model.njoints):
            twist = self.data.v[jid].vector  # body frame (linear; angular)
            energies[jid] = float(0.5 * twist @ self.model.inertias[jid].matrix() @ twist)
        return energies

    def _body_second_derivatives(self, s: JointState) -> dict[int, tuple[np.ndarray, np.ndarray]]:
        """Per moving body: c̈ (world COM acceleration) and R̈ (world rotation's 2nd derivative),
        exact, from Pinocchio's body velocities and spatial accelerations (body frame)."""
        pin.forwardKinematics(
            self.model, self.data, self.configuration(s.q), self.tangent(s.qd), self.tangent(s.qdd)
        )
        out = {}
        for jid in range(1, self.model.njoints):
            rotation = self.data.oMi[jid].rotation
            twist, spatial_acc = self.data.v[jid], self.data.a[jid]
            com = self.model.inertias[jid].lever
            omega, alpha = twist.angular, spatial_acc.angular
            com_velocity = twist.linear + np.cross(omega, com)
            # Classical acceleration of the COM from the spatial acceleration at the body origin.
            com_acc = spatial_acc.linear + np.cross(alpha, com) + np.cross(omega, com_velocity)
            # R' = R ω̂ (body ω) ⇒ R'' = R (α̂ + ω̂²).
            rotation_dd = rotation @ (_hat(alpha) + _hat(omega) @ _hat(omega))
            out[jid] = (rotation @ com_acc, rotation_dd)
        return out

    def _body_energy(self, jid: int, com_derivative: np.ndarray, rotation_derivative: np.ndarray) -> float:
        """½ [M |c^(k)|² + tr(R^(k) Ip R^(k)ᵀ)], Ip = ½ tr(I) 1 − I about the COM (energies paper, eq. (81))."""
        inertia = self.model.inertias[jid]
        rotational = inertia.inertia
        planar = 0.5 * np.trace(rotational) * np.eye(3) - rotational
        return float(
            0.5 * (inertia.mass * com_derivative @ com_derivative
                   + np.trace(rotation_derivative @ planar @ rotation_derivative.T))
        )

    def acceleration_energy_per_body(self, s: JointState, order: int, h: float) -> tuple[dict[int, float], float]:
        """E^(order) per moving body for order 1, 2, 3, and an error estimate of their sum.

        Order 1 is exact (c̈, R̈ from Pinocchio; estimate 0). Orders 2 and 3 need c''', R''' and
        c'''', R'''': first and second time derivatives of the exact c̈(t), R̈(t) along the path,
        by Richardson-extrapolated central differences (error O(h⁴) + rounding; the estimate is
        |E(h) − E(2h)| as for Q'')."""
        if order == 1:
            exact = self._body_second_derivatives(s)
            return {j: self._body_energy(j, *exact[j]) for j in exact}, 0.0
        if order not in (2, 3):
            raise ValueError(f"order {order} not in 1..3")

        def central(step: float) -> dict[int, tuple[np.ndarray, np.ndarray]]:
            ahead = self._body_second_derivatives(s.along_path(step))
            behind = self._body_second_derivatives(s.along_path(-step))
            if order == 2:
                return {j: tuple((ahead[j][k] - behind[j][k]) / (2 * step) for k in (0, 1)) for j in ahead}
            middle = self._body_second_derivatives(s)
            return {
                j: tuple((ahead[j][k] - 2 * middle[j][k] + behind[j][k]) / step**2 for k in (0, 1)) for j in ahead
            }

        def richardson(step: float) -> dict[int, float]:
            coarse, fine = central(step), central(step / 2)
            derivatives = {j: tuple((4 * fine[j][k] - coarse[j][k]) / 3 for k in (0, 1)) for j in coarse}
            return {j: self._body_energy(j, *derivatives[j]) for j in derivatives}

        value = richardson(h)
        return value, abs(sum(value.values()) - sum(richardson(2 * h).values()))

    def body_of_link(self, link: str) -> int:
        """The joint (0 = fixed world) whose body carries URDF link `link` after fixed-joint merging."""
        if not self.model.existFrame(link, pin.BODY):
            raise KeyError(f"no link {link!r} in the Pinocchio model")
        return int(self.model.frames[self.model.getFrameId(link, pin.BODY)].parentJoint)


def _hat(w: np.ndarray) -> np.ndarray:
    """The cross-product matrix: _hat(w) @ x == np.cross(w, x)."""
    return np.array([[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]])
