"""Tests of fictload.mechanics.loads and fictload.mechanics.dynamics.

Oracles are kept independent of the code under test: central finite differences for the
derivatives, frame Jacobians translated to the application point for the external-load
torque, hand-computed force balances for Pinocchio's ``data.f``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fictload import InverseDynamics, JointTerms
from fictload.mechanics.loads import ExternalLoad, resolve_loads
from fictload.robot.loading import example_robots_dir

FD_STEP = 1e-6
FD_TOLERANCE = 1e-6  # relative, per sample, Frobenius norm


# --------------------------------------------------------------------------------------------
# Models
# --------------------------------------------------------------------------------------------


def _robots_directory() -> Path:
    try:
        return example_robots_dir()
    except FileNotFoundError:
        pytest.skip("example-robot-data URDFs not found")


ROBOT_URDFS = {
    "ur5": "ur_description/urdf/ur5_robot.urdf",
    "panda": "panda_description/urdf/panda.urdf",
}
# A link near the tip and one in the middle of each robot, to carry loads.
ROBOT_LOAD_FRAMES = {
    "ur5": ("wrist_3_link", "forearm_link"),
    "panda": ("panda_hand", "panda_link4"),
}


def robot_model(name: str) -> pin.Model:
    return pin.buildModelFromUrdf(str(_robots_directory() / ROBOT_URDFS[name]))


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    return pin.exp3(rng.normal(size=3) * 2.0)


def _random_unit(rng: np.random.Generator) -> np.ndarray:
    direction = rng.normal(size=3)
    return direction / np.linalg.norm(direction)


def _random_inertia(rng: np.random.Generator, massless: bool) -> pin.Inertia:
    if massless:
        return pin.Inertia.Zero()
    mass = rng.uniform(0.5, 5.0)
    sides = rng.uniform(0.05, 0.6, size=3)
    # Box inertia about its centre, rotated: physically consistent principal moments.
    principal = mass / 12.0 * (np.sum(sides**2) - sides**2)
    rotation = _random_rotation(rng)
    return pin.Inertia(mass, rng.uniform(-0.3, 0.3, 3), rotation @ np.diag(principal) @ rotation.T)


def random_chain(
    rng: np.random.Generator, dof: int, massless_probability: float = 0.2
) -> pin.Model:
    """A serial chain of revolute and prismatic joints with random placements and inertias.

    Frames: ``link{i}`` (body frame at joint i's origin) and ``tip`` (offset from the last
    joint, so that a frame placement differs from the identity).
    """
    joint_types = [
        lambda: pin.JointModelRX(),
        lambda: pin.JointModelRY(),
        lambda: pin.JointModelRZ(),
        lambda: pin.JointModelPX(),
        lambda: pin.JointModelPZ(),
        lambda: pin.JointModelRevoluteUnaligned(_random_unit(rng)),
        lambda: pin.JointModelPrismaticUnaligned(_random_unit(rng)),
    ]
    model = pin.Model()
    model.name = f"random{dof}"
    parent = 0
    for i in range(dof):
        placement = pin.SE3(_random_rotation(rng), rng.uniform(-0.5, 0.5, 3))
        joint_model = joint_types[rng.integers(len(joint_types))]()
        joint = model.addJoint(parent, joint_model, placement, f"joint{i}")
        model.appendBodyToJoint(
            joint, _random_inertia(rng, rng.random() < massless_probability), pin.SE3.Identity()
        )
        joint_frame = model.addJointFrame(joint, -1)
        link_frame = model.addBodyFrame(f"link{i}", joint, pin.SE3.Identity(), joint_frame)
        parent = joint
    tip = pin.SE3(_random_rotation(rng), rng.uniform(-0.3, 0.3, 3))
    model.addBodyFrame("tip", parent, tip, link_frame)
    model.gravity = pin.Motion(np.concatenate([rng.normal(size=3) * 5.0, np.zeros(3)]))
    return model


def random_loads(
    rng: np.random.Generator, frames: list[str], expressed_in: str, count: int = 2
) -> list[ExternalLoad]:
    return [
        ExternalLoad(
            frame=frames[rng.integers(len(frames))],
            point=rng.uniform(-0.4, 0.4, 3),
            force=rng.normal(size=3) * 20.0,
            moment=rng.normal(size=3) * 5.0,
            expressed_in=expressed_in,
        )
        for _ in range(count)
    ]


def random_joint_terms(rng: np.random.Generator, nv: int) -> JointTerms:
    return JointTerms(
        nv,
        damping=rng.uniform(0.0, 2.0, nv),
        stiffness=rng.uniform(0.0, 5.0, nv),
        q_rest=rng.uniform(-1.0, 1.0, nv),
        coulomb=rng.uniform(0.0, 3.0, nv),
        coulomb_velocity=rng.uniform(0.1, 0.5, nv),
    )


def random_batch(
    rng: np.random.Generator, model: pin.Model, count: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    # Plain uniform draws: every test model has revolute/prismatic joints only (nq == nv).
    q = rng.uniform(-np.pi, np.pi, size=(count, model.nq))
    v = rng.normal(size=(count, model.nv))
    a = rng.normal(size=(count, model.nv))
    return q, v, a


# --------------------------------------------------------------------------------------------
# Finite differences
# --------------------------------------------------------------------------------------------


def finite_difference_jacobians(
    dynamics: InverseDynamics, q: np.ndarray, v: np.ndarray, a: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Central differences of dynamics.torques in q, v and a; each (N, nv, nv)."""
    model = dynamics.model
    assert model.nq == model.nv, "plain differences need nq == nv"
    count, nv = v.shape
    jacobians = [np.empty((count, nv, nv)) for _ in range(3)]
    for j in range(nv):
        step = np.zeros(nv)
        step[j] = FD_STEP
        for which, jacobian in enumerate(jacobians):
            args_plus = [q.copy(), v.copy(), a.copy()]
            args_minus = [q.copy(), v.copy(), a.copy()]
            args_plus[which] += step
            args_minus[which] -= step
            plus = dynamics.torques(*args_plus)
            minus = dynamics.torques(*args_minus)
            jacobian[:, :, j] = (plus - minus) / (2.0 * FD_STEP)
    return jacobians[0], jacobians[1], jacobians[2]


def relative_error(exact: np.ndarray, approximate: np.ndarray) -> float:
    """Largest per-sample relative Frobenius error.

    The scale is floored at 1 (in the SI units of the derivative) so that an exactly zero
    derivative (e.g. dtau_dv of a single joint) is compared with FD round-off, not divided
    by it.
    """
    axes = tuple(range(1, exact.ndim))
    error = np.linalg.norm(exact - approximate, axis=axes)
    scale = np.maximum(np.linalg.norm(approximate, axis=axes), 1.0)
    return float(np.max(error / scale))


def assert_derivatives_match(dynamics: InverseDynamics, q, v, a) -> dict[str, float]:
    tau, dq, dv, da = dynamics.derivatives(q, v, a)
    np.testing.assert_allclose(tau, dynamics.torques(q, v, a), rtol=1e-12, atol=1e-10)
    fd_q, fd_v, fd_a = finite_difference_jacobians(dynamics, q, v, a)
    errors = {
        "q": relative_error(dq, fd_q),
        "v": relative_error(dv, fd_v),
        "a": relative_error(da, fd_a),
    }
    assert max(errors.values()) <= FD_TOLERANCE, errors
    return errors


# --------------------------------------------------------------------------------------------
# Derivatives
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("expressed_in", ["world", "local"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_derivatives_random_chain(seed: int, expressed_in: str) -> None:
    rng = np.random.default_rng(seed)
    model = random_chain(rng, dof=6)
    frames = [f"link{i}" for i in range(6)] + ["tip"]
    dynamics = InverseDynamics(
        model, random_loads(rng, frames, expressed_in, count=3), random_joint_terms(rng, model.nv)
    )
    assert_derivatives_match(dynamics, *random_batch(rng, model, 4))


@pytest.mark.parametrize("expressed_in", ["world", "local"])
@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_derivatives_robots(robot: str, expressed_in: str) -> None:
    rng = np.random.default_rng(7)
    model = robot_model(robot)
    loads = random_loads(rng, list(ROBOT_LOAD_FRAMES[robot]), expressed_in, count=3)
    dynamics = InverseDynamics(model, loads, random_joint_terms(rng, model.nv))
    assert_derivatives_match(dynamics, *random_batch(rng, model, 3))


def test_derivatives_mixed_loads_on_one_joint() -> None:
    """World and local loads on the same body, plus one elsewhere."""
    rng = np.random.default_rng(11)
    model = robot_model("ur5")
    loads = [
        *random_loads(rng, ["wrist_3_link"], "world", count=2),
        *random_loads(rng, ["wrist_3_link", "tool0"], "local", count=2),
        *random_loads(rng, ["upper_arm_link"], "world", count=1),
    ]
    dynamics = InverseDynamics(model, loads)
    assert_derivatives_match(dynamics, *random_batch(rng, model, 3))


def test_world_load_correction_is_needed() -> None:
    """Without the correction, dtau_dq of a world-fixed load would be measurably wrong."""
    rng = np.random.default_rng(3)
    model = robot_model("ur5")
    model.gravity = pin.Motion.Zero()
    (load,) = random_loads(rng, ["wrist_3_link"], "world", count=1)
    dynamics = InverseDynamics(model, [load])
    q, v, a = random_batch(rng, model, 2)
    dq = dynamics.derivatives(q, v, a).dtau_dq
    fd_q = finite_difference_jacobians(dynamics, q, v, a)[0]
    assert relative_error(dq, fd_q) <= FD_TOLERANCE
    # Pinocchio alone, with each sample's fext built by hand and frozen in the joint frame.
    frame = model.frames[model.getFrameId(load.frame)]
    point = frame.placement.act(np.asarray(load.point))
    data = model.createData()
    raw = np.empty_like(dq)
    for n in range(len(q)):
        pin.forwardKinematics(model, data, q[n])
        rotation = data.oMi[frame.parentJoint].rotation
        force, moment = rotation.T @ load.force, rotation.T @ load.moment
        fext = pin.StdVec_Force([pin.Force.Zero()] * model.njoints)
        fext[frame.parentJoint] = pin.Force(force, moment + np.cross(point, force))
        pin.computeRNEADerivatives(model, data, q[n], v[n], a[n], fext)
        raw[n] = data.dtau_dq
        np.testing.assert_allclose(
            data.tau, dynamics.torques(q[n : n + 1], v[n : n + 1], a[n : n + 1])[0]
        )
    assert relative_error(raw, fd_q) > 1e-3


def test_dtau_da_is_the_symmetric_mass_matrix() -> None:
    rng = np.random.default_rng(4)
    model = robot_model("panda")
    dynamics = InverseDynamics(model)
    q, v, a = random_batch(rng, model, 3)
    dtau_da = dynamics.derivatives(q, v, a).dtau_da
    data = model.createData()
    for n in range(len(q)):
        mass = pin.crba(model, data, q[n])
        mass = np.triu(mass) + np.triu(mass, 1).T
        np.testing.assert_allclose(dtau_da[n], mass, rtol=1e-12, atol=1e-12)
        np.testing.assert_array_equal(dtau_da[n], dtau_da[n].T)


def test_massless_fictitious_like_joints() -> None:
    """Zero-mass prismatic links (as fictitious joints) change nothing for RNEA derivatives."""
    rng = np.random.default_rng(5)
    model = random_chain(rng, dof=5, massless_probability=0.6)
    dynamics = InverseDynamics(model, random_loads(rng, ["tip", "link2"], "world"))
    assert_derivatives_match(dynamics, *random_batch(rng, model, 3))


# --------------------------------------------------------------------------------------------
# Split into the terms of eq. 7
# --------------------------------------------------------------------------------------------


def external_torque_by_frame_jacobians(model: pin.Model, loads, q: np.ndarray) -> np.ndarray:
    """-sum_k J_k^T [F_k; M_k], with J_k the point Jacobian built from getFrameJacobian."""
    data = model.createData()
    torque = np.zeros(model.nv)
    pin.computeJointJacobians(model, data, q)
    pin.updateFramePlacements(model, data)
    for load in loads:
        frame_id = model.getFrameId(load.frame)
        jacobian = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED).copy()
        rotation = data.oMf[frame_id].rotation
        offset = rotation @ np.asarray(load.point)  # frame origin -> point, world axes
        # Velocity of the point: v_o + w x r, column by column.
        for column in range(model.nv):
            jacobian[:3, column] += np.cross(jacobian[3:, column], offset)
        force, moment = np.asarray(load.force), np.asarray(load.moment)
        if load.expressed_in == "local":
            force, moment = rotation @ force, rotation @ moment
        torque -= jacobian.T @ np.concatenate([force, moment])
    return torque


@pytest.mark.parametrize("expressed_in", ["world", "local"])
def test_split(expressed_in: str) -> None:
    rng = np.random.default_rng(6)
    model = robot_model("ur5")
    loads = random_loads(rng, ["wrist_3_link", "tool0", "forearm_link"], expressed_in, count=3)
    joint_terms = random_joint_terms(rng, model.nv)
    dynamics = InverseDynamics(model, loads, joint_terms)
    q, v, a = random_batch(rng, model, 4)
    split = dynamics.split(q, v, a)
    total = dynamics.torques(q, v, a)
    np.testing.assert_allclose(
        split.gravity + split.external + split.inertial + split.joint, total, atol=1e-11
    )
    zero_gravity = pin.Model(model)
    zero_gravity.gravity = pin.Motion.Zero()
    data, data_zero = model.createData(), zero_gravity.createData()
    for n in range(len(q)):
        gravity = pin.computeGeneralizedGravity(model, data, q[n])
        np.testing.assert_allclose(split.gravity[n], gravity, atol=1e-11)
        external = external_torque_by_frame_jacobians(model, loads, q[n])
        np.testing.assert_allclose(split.external[n], external, atol=1e-11)
        inertial = pin.rnea(zero_gravity, data_zero, q[n], v[n], a[n])
        np.testing.assert_allclose(split.inertial[n], inertial, atol=1e-11)
        by_hand = (
            joint_terms.damping * v[n]
            + joint_terms.stiffness * (q[n] - joint_terms.q_rest)
            + joint_terms.coulomb * np.tanh(v[n] / joint_terms.coulomb_velocity)
        )
        np.testing.assert_allclose(split.joint[n], by_hand, atol=1e-12)


def test_split_without_loads() -> None:
    rng = np.random.default_rng(8)
    model = random_chain(rng, dof=4)
    split = InverseDynamics(model).split(*random_batch(rng, model, 2))
    np.testing.assert_array_equal(split.external, 0.0)
    np.testing.assert_array_equal(split.joint, 0.0)


# --------------------------------------------------------------------------------------------
# Batches
# --------------------------------------------------------------------------------------------


def test_batch_equals_per_sample() -> None:
    rng = np.random.default_rng(9)
    model = robot_model("panda")
    loads = random_loads(rng, ["panda_hand"], "world") + random_loads(rng, ["panda_link4"], "local")
    dynamics = InverseDynamics(model, loads, random_joint_terms(rng, model.nv))
    q, v, a = random_batch(rng, model, 5)
    batch_derivatives = dynamics.derivatives(q, v, a)
    batch_torques = dynamics.torques(q, v, a)
    batch_split = dynamics.split(q, v, a)
    batch_wrenches = dynamics.joint_wrenches(q, v, a)
    # Reverse order, so that no state left in Data or fext by a previous sample can help.
    for n in reversed(range(len(q))):
        one = (q[n : n + 1], v[n : n + 1], a[n : n + 1])
        for batch, single in zip(batch_derivatives, dynamics.derivatives(*one), strict=True):
            np.testing.assert_allclose(batch[n], single[0], rtol=1e-13, atol=1e-12)
        np.testing.assert_allclose(batch_torques[n], dynamics.torques(*one)[0], atol=1e-12)
        for batch, single in zip(batch_split, dynamics.split(*one), strict=True):
            np.testing.assert_allclose(batch[n], single[0], atol=1e-12)
        np.testing.assert_allclose(batch_wrenches[n], dynamics.joint_wrenches(*one)[0], atol=1e-12)


def test_empty_batch() -> None:
    model = robot_model("ur5")
    dynamics = InverseDynamics(model, [ExternalLoad("tool0", force=(0, 0, 1))])
    empty = np.zeros((0, model.nv))
    result = dynamics.derivatives(empty, empty, empty)
    assert result.tau.shape == (0, model.nv)
    assert result.dtau_dq.shape == (0, model.nv, model.nv)


def test_batch_shape_errors() -> None:
    model = robot_model("ur5")
    dynamics = InverseDynamics(model)
    good = np.zeros((2, model.nv))
    with pytest.raises(ValueError, match=r"q must have shape \(N, 6\)"):
        dynamics.torques(np.zeros(model.nq), good, good)
    with pytest.raises(ValueError, match="same number of samples"):
        dynamics.torques(good, good, np.zeros((3, model.nv)))


# --------------------------------------------------------------------------------------------
# Joint wrenches (data.f)
# --------------------------------------------------------------------------------------------


def pendulum(mass: float, com: np.ndarray) -> pin.Model:
    model = pin.Model()
    joint = model.addJoint(0, pin.JointModelRX(), pin.SE3.Identity(), "joint")
    model.appendBodyToJoint(joint, pin.Inertia(mass, com, np.eye(3) * 1e-3), pin.SE3.Identity())
    model.addBodyFrame("link", joint, pin.SE3.Identity(), model.addJointFrame(joint, 0))
    model.gravity = pin.Motion(np.array([0.0, 0.0, -9.81, 0.0, 0.0, 0.0]))
    return model


def test_joint_wrench_sign_hanging_pendulum() -> None:
    """The parent holds the hanging mass up: data.f linear z = +m g with gravity -z."""
    mass, length = 2.0, 0.7
    model = pendulum(mass, np.array([0.0, 0.0, -length]))
    zero = np.zeros((1, 1))
    wrench = InverseDynamics(model).joint_wrenches(zero, zero, zero)[0, 0]
    np.testing.assert_allclose(wrench, [0, 0, mass * 9.81, 0, 0, 0], atol=1e-12)
    # Horizontal arm along y, hinge about x: the parent also holds the moment, which is the
    # joint torque tau = G = d(m g z)/dq = +m g L.
    model = pendulum(mass, np.array([0.0, length, 0.0]))
    dynamics = InverseDynamics(model)
    wrench = dynamics.joint_wrenches(zero, zero, zero)[0, 0]
    np.testing.assert_allclose(wrench, [0, 0, mass * 9.81, mass * 9.81 * length, 0, 0], atol=1e-12)
    np.testing.assert_allclose(dynamics.torques(zero, zero, zero)[0, 0], mass * 9.81 * length)


def test_joint_wrench_pendulum_with_world_load() -> None:
    """An upward push of half the weight halves what the parent has to hold."""
    mass = 3.0
    model = pendulum(mass, np.array([0.0, 0.0, -0.5]))
    push = ExternalLoad("link", point=(0, 0, -0.5), force=(0, 0, mass * 9.81 / 2))
    zero = np.zeros((1, 1))
    wrench = InverseDynamics(model, [push]).joint_wrenches(zero, zero, zero)[0, 0]
    np.testing.assert_allclose(wrench, [0, 0, mass * 9.81 / 2, 0, 0, 0], atol=1e-12)


@pytest.mark.parametrize("expressed_in", ["world", "local"])
def test_last_joint_wrench_balances_last_body(expressed_in: str) -> None:
    """At rest, data.f of the last joint = -(weight + external loads on the last body)."""
    rng = np.random.default_rng(10)
    dof = 5
    model = random_chain(rng, dof=dof, massless_probability=0.0)
    loads = random_loads(rng, [f"link{dof - 1}", "tip"], expressed_in, count=3)
    dynamics = InverseDynamics(model, loads)
    q = random_batch(rng, model, 3)[0]
    zero = np.zeros_like(q)
    wrenches = dynamics.joint_wrenches(q, zero, zero)
    data = model.createData()
    last = model.njoints - 1
    inertia = model.inertias[last]
    for n in range(len(q)):
        pin.framesForwardKinematics(model, data, q[n])
        rotation = data.oMi[last].rotation
        # Weight m g at the centre of mass, in the joint frame, moment about the joint origin.
        weight = rotation.T @ (inertia.mass * model.gravity.linear)
        applied_force = weight.copy()
        applied_moment = np.cross(inertia.lever, weight)
        for load in loads:
            frame = model.frames[model.getFrameId(load.frame)]
            point = frame.placement.act(np.asarray(load.point))
            if expressed_in == "world":
                force, moment = rotation.T @ load.force, rotation.T @ load.moment
            else:
                force = frame.placement.rotation @ load.force
                moment = frame.placement.rotation @ load.moment
            applied_force += force
            applied_moment += moment + np.cross(point, force)
        expected = -np.concatenate([applied_force, applied_moment])
        np.testing.assert_allclose(wrenches[n, last - 1], expected, atol=1e-10)


def test_joint_wrench_axis_component_is_rigid_body_torque() -> None:
    """S_i^T data.f[i] = tau_i - T_i for every joint."""
    rng = np.random.default_rng(12)
    model = robot_model("panda")
    joint_terms = random_joint_terms(rng, model.nv)
    dynamics = InverseDynamics(model, random_loads(rng, ["panda_hand"], "world"), joint_terms)
    q, v, a = random_batch(rng, model, 3)
    _assert_axis_components(dynamics, q, v, a)


def _assert_axis_components(dynamics: InverseDynamics, q, v, a) -> None:
    model = dynamics.model
    wrenches = dynamics.joint_wrenches(q, v, a)
    rigid = dynamics.torques(q, v, a) - dynamics.joint_terms.torque(q, v)
    data = model.createData()
    for n in range(len(q)):
        pin.computeJointJacobians(model, data, q[n])
        for joint in range(1, model.njoints):
            index, width = model.joints[joint].idx_v, model.joints[joint].nv
            # Motion subspace of the joint in its own frame = columns of its LOCAL Jacobian.
            jacobian = pin.getJointJacobian(model, data, joint, pin.LOCAL).reshape(6, model.nv)
            subspace = jacobian[:, index : index + width]
            np.testing.assert_allclose(
                subspace.T @ wrenches[n, joint - 1], rigid[n, index : index + width], atol=1e-9
            )


# --------------------------------------------------------------------------------------------
# Load description and validation
# --------------------------------------------------------------------------------------------


def test_external_load_validation() -> None:
    load = ExternalLoad("tool0", point=np.array([0.0, 0.0, 0.1]), force=[1, 2, 3])
    assert load.point == (0.0, 0.0, 0.1) and load.moment == (0.0, 0.0, 0.0)
    assert load == ExternalLoad("tool0", point=(0, 0, 0.1), force=(1, 2, 3))
    with pytest.raises(ValueError, match=r"ExternalLoad\.force"):
        ExternalLoad("tool0", force=(1, 2))
    with pytest.raises(ValueError, match=r"ExternalLoad\.point"):
        ExternalLoad("tool0", point=(0, np.nan, 0))
    with pytest.raises(ValueError, match=r"ExternalLoad\.moment"):
        ExternalLoad("tool0", moment="abc")
    with pytest.raises(ValueError, match=r"ExternalLoad\.expressed_in"):
        ExternalLoad("tool0", expressed_in="base")
    with pytest.raises(ValueError, match=r"ExternalLoad\.frame"):
        ExternalLoad("")


def test_resolve_loads() -> None:
    model = robot_model("ur5")
    (resolved,) = resolve_loads(
        model, [ExternalLoad("tool0", point=(0, 0, 0.1), force=(1, 0, 0), expressed_in="local")]
    )
    frame = model.frames[model.getFrameId("tool0")]
    assert resolved.joint_id == frame.parentJoint
    np.testing.assert_allclose(resolved.point_in_joint, frame.placement.act(np.array([0, 0, 0.1])))
    np.testing.assert_allclose(resolved.force_local, frame.placement.rotation @ [1, 0, 0])
    with pytest.raises(ValueError, match=r"ExternalLoad\.frame 'nope'"):
        resolve_loads(model, [ExternalLoad("nope")])
    with pytest.raises(ValueError, match="fixed to the base"):
        resolve_loads(model, [ExternalLoad("base_link")])


def test_joint_terms_validation() -> None:
    terms = JointTerms(3, damping=0.5, coulomb=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(terms.damping, [0.5, 0.5, 0.5])
    assert JointTerms(3).is_zero and not terms.is_zero
    with pytest.raises(ValueError, match=r"JointTerms\.coulomb must be a scalar or have shape"):
        JointTerms(3, coulomb=[1.0, 2.0])
    with pytest.raises(ValueError, match=r"JointTerms\.coulomb_velocity must be > 0"):
        JointTerms(3, coulomb_velocity=0.0)
    with pytest.raises(ValueError, match=r"JointTerms\.damping must be >= 0"):
        JointTerms(3, damping=-1.0)
    with pytest.raises(ValueError, match=r"does not match model\.nv"):
        InverseDynamics(robot_model("ur5"), joint_terms=JointTerms(5))


# --------------------------------------------------------------------------------------------
# Property tests
# --------------------------------------------------------------------------------------------


@settings(max_examples=8, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    dof=st.integers(1, 6),
    expressed_in=st.sampled_from(["world", "local"]),
    with_joint_terms=st.booleans(),
)
def test_properties_random_chains(
    seed: int, dof: int, expressed_in: str, with_joint_terms: bool
) -> None:
    rng = np.random.default_rng(seed)
    model = random_chain(rng, dof=dof)
    frames = [f"link{i}" for i in range(dof)] + ["tip"]
    joint_terms = random_joint_terms(rng, model.nv) if with_joint_terms else None
    dynamics = InverseDynamics(model, random_loads(rng, frames, expressed_in), joint_terms)
    q, v, a = random_batch(rng, model, 2)
    assert_derivatives_match(dynamics, q, v, a)
    np.testing.assert_allclose(sum(dynamics.split(q, v, a)), dynamics.torques(q, v, a), atol=1e-10)
    _assert_axis_components(dynamics, q, v, a)
