"""The tokens of the cell: the robot's grasp (a weld at the current relative pose, a documented
simplification of a friction grasp), the human's hand carrying or placing tokens."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.sim.controller import GRIPPER_ON_TOKEN_M, GRIPPER_OPEN_M, Gen3Controller

__all__ = ["Tokens"]


@dataclass
class _Held:
    token: str = ""
    eq_id: int = -1


class Tokens:
    """Grasping, releasing and placing the cell's token bodies.

    Args:
        model, data: the cell.
        controller: the arm's controller (it commands the gripper).
        grasp_tolerance_m: a grasp succeeds when a token's centre is this close to the TCP, m.
        sync: called before the data's kinematics are read, to bring them to the current state
            (the cell's :class:`~ttc_gym.sim.tick.KinematicsSync`).
    """

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, controller: Gen3Controller,
        grasp_tolerance_m: float, sync: Callable[[], None],
    ):  # fmt: skip
        self.model, self.data, self.controller = model, data, controller
        self._sync = sync
        self.grasp_tolerance_m = grasp_tolerance_m
        self._tcp_site = model.site("tcp").id
        self.reset()

    def reset(self) -> None:
        """Nothing held, no weld active (the tokens lie where the reset put them)."""
        self.model.eq_active0[:] = 0
        self.data.eq_active[:] = 0
        self._held = _Held()

    @property
    def holding(self) -> str:
        """The name of the token in the gripper, or ``""``."""
        return self._held.token

    def grasp(self, token: str) -> bool:
        """Close the gripper on ``token`` (a body name like ``"token_robot_3"``) if its centre is
        within ``grasp_tolerance_m`` of the TCP; the token is then carried by a weld (a
        documented simplification of a friction grasp). Returns whether it was grasped."""
        if self._held.token:
            return False
        m, d = self.model, self.data
        try:
            body = m.body(token).id
            eq = m.equality(f"grasp_{token}").id
        except KeyError:
            raise ValueError(f"token must name a token body of the cell, got {token!r}") from None
        if m.eq_obj1id[eq] != m.body("gripper_base").id:
            raise ValueError(f"token {token!r} is not one of the robot's tokens")
        self._sync()
        if np.linalg.norm(d.xpos[body] - d.site_xpos[self._tcp_site]) > self.grasp_tolerance_m:
            return False
        self._weld(eq, m.eq_obj1id[eq], body)
        self.controller.set_gripper(GRIPPER_ON_TOKEN_M)
        self._held = _Held(token, eq)
        return True

    def release(self) -> str:
        """Open the gripper and let the held token go; returns its name (``""`` if none)."""
        token = self._held.token
        if token:
            self.data.eq_active[self._held.eq_id] = 0
            self._held = _Held()
        self.controller.set_gripper(GRIPPER_OPEN_M)
        return token

    def token_position(self, token: str) -> NDArray[np.float64]:
        """Where a token's centre is now, m (a view of the simulation's state)."""
        self._sync()
        return self.data.xpos[self.model.body(token).id]

    def place_token(self, token: str, position_m: ArrayLike) -> None:
        """Put a free token upright and at rest at ``position_m`` (m): the human placed it."""
        m, d = self.model, self.data
        jnt = m.body_jntadr[m.body(token).id]
        qa, da = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
        d.qpos[qa : qa + 3] = position_m
        d.qpos[qa + 3 : qa + 7] = (1.0, 0.0, 0.0, 0.0)
        d.qvel[da : da + 6] = 0.0

    def attach(self, token: str, carrier_offset_m: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Put ``token`` in the human's hand (human tokens) and carry it there; for scripted
        humans that fill compartments."""
        m, d = self.model, self.data
        eq = m.equality(f"grasp_{token}").id
        body = m.body(token).id
        carrier = m.eq_obj1id[eq]
        qadr = m.jnt_qposadr[m.body_jntadr[body]]
        self._sync()
        d.qpos[qadr : qadr + 3] = d.xpos[carrier] + np.asarray(carrier_offset_m, dtype=float)
        d.qvel[m.jnt_dofadr[m.body_jntadr[body]] : m.jnt_dofadr[m.body_jntadr[body]] + 6] = 0.0
        mujoco.mj_kinematics(m, d)
        self._weld(eq, carrier, body)

    def detach(self, token: str) -> None:
        """Let a token :meth:`attach` put in the hand go."""
        self.data.eq_active[self.model.equality(f"grasp_{token}").id] = 0

    def _weld(self, eq: int, b1: int, b2: int) -> None:
        """Activate weld ``eq`` at the bodies' current relative pose (so nothing jumps)."""
        m, d = self.model, self.data
        r1 = d.xmat[b1].reshape(3, 3)
        relpos = r1.T @ (d.xpos[b2] - d.xpos[b1])
        q1inv = np.empty(4)
        mujoco.mju_negQuat(q1inv, d.xquat[b1])
        relquat = np.empty(4)
        mujoco.mju_mulQuat(relquat, q1inv, d.xquat[b2])
        m.eq_data[eq, 0:3] = 0.0  # anchor at body2's origin
        m.eq_data[eq, 3:6] = relpos
        m.eq_data[eq, 6:10] = relquat
        m.eq_data[eq, 10] = 1.0  # torquescale
        d.eq_active[eq] = 1
