"""The running cell: physics, the Gen3 controller, the human's arm, sensing and the shield.

One :meth:`Cell.tick` is one 100 Hz control period of Algorithm 1 on the simulated robot:

1. the human's hand is placed where its motion model says (a mocap body; the arm behind it,
   which touches nothing, is placed when a picture is taken);
2. sensing reads the kinematics and velocities of the current state (the previous tick ended
   by computing them, so there is no one-substep lag) and builds the sphere sets;
3. the :class:`~ttc_gym.safety.SafetyMonitor` consults the shield and publishes the speed
   (nominal, or 0 once a stop latched); the lamp takes its colour;
4. the controller advances the TCP's straight segment at that speed and writes the servos;
5. ``mj_step`` runs the physics substeps in one call, and ``mj_kinematics``, ``mj_comPos`` and
   ``mj_comVel`` bring the kinematics to the new state for the next tick.

The shield sits inside the tick: whatever a caller (a planner, an RL agent) asks of the robot
goes through :meth:`move_to` and is carried out only at the speed the monitor publishes.
Physics is deterministic: the same calls from the same reset give bit-identical states.
"""

from __future__ import annotations

__all__ = ["LAMP_COLOURS", "Cell", "SimConfig", "Tick"]

import math
from dataclasses import dataclass
from typing import NamedTuple

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import SafetyMonitor, Shield, ShieldDecision, _checks
from ttc_gym.safety.monitor import MonitorEvent
from ttc_gym.sim.controller import ControllerConfig, Gen3Controller
from ttc_gym.sim.human_body import HumanBody, elbow_position
from ttc_gym.sim.scene import HOME, CellConfig, build_model
from ttc_gym.sim.sensing import HUMAN_SPHERE_RADII, Sensing

LAMP_COLOURS = {
    "clear": (0.1, 0.8, 0.2, 1.0),
    "warning": (1.0, 0.6, 0.0, 1.0),
    "stopped": (0.9, 0.1, 0.1, 1.0),
}
"""The lamp on the robot's base shows the shield's state in these colours (RGBA)."""

HAND_REST = (0.85, 0.22, 0.12)
"""Where the human's hand rests after a reset (near the human's side of the table), m."""


@dataclass(frozen=True)
class SimConfig:
    """Timing and sensing of the cell."""

    control_hz: float = 100.0
    """Rate of Algorithm 1 and the controller, Hz (chapter: 100)."""
    substeps: int = 5
    """Physics steps per control period; the model's timestep is 1 / (control_hz * substeps)."""
    sphere_set: str = "effector"
    """``"effector"``: the chapter's TCP-and-hand pair; ``"whole_body"``: robot links against
    the human's arm (module :mod:`ttc_gym.sim.sensing`)."""
    warning_factor: float = 2.0
    """The lamp warns (amber) while the criterion is below this many times its threshold
    (TTC below 2 tt_stop, or distance below 2 S), >= 1."""
    grasp_tolerance_m: float = 0.02
    """A grasp succeeds when a token's centre is this close to the TCP, m."""

    def __post_init__(self) -> None:
        _checks.positive("control_hz", self.control_hz)
        if int(self.substeps) != self.substeps or self.substeps < 1:
            raise ValueError(f"substeps must be an integer >= 1, got {self.substeps!r}")
        _checks.choice("sphere_set", self.sphere_set, ("effector", "whole_body"))
        if not self.warning_factor >= 1.0:
            raise ValueError(f"warning_factor must be >= 1, got {self.warning_factor!r}")
        _checks.positive("grasp_tolerance_m", self.grasp_tolerance_m)

    @property
    def dt_s(self) -> float:
        return 1.0 / self.control_hz

    @property
    def timestep_s(self) -> float:
        return self.dt_s / self.substeps


class Tick(NamedTuple):
    """What one control period did.

    Attributes:
        time_s: simulation time at the start of the tick, s.
        speed_mps: the speed Algorithm 1 published (nominal or 0), m/s.
        stopped: the safety stop is latched.
        event: :class:`~ttc_gym.safety.monitor.MonitorEvent` of the tick.
        decision: the shield's :class:`~ttc_gym.safety.ShieldDecision`.
        lamp: ``"clear"``, ``"warning"`` or ``"stopped"``.
        tcp_m, tcp_velocity_mps: the effector sphere as sensed, (3,).
        hand_m: the hand's centre, (3,).
        surface_distance_m: between the effector and hand spheres (< 0: they overlap), m.
        separation_m: between the hand sphere and the nearest of all the robot's spheres
            (:data:`~ttc_gym.sim.sensing.ROBOT_SPHERES`), whatever set the shield watches, m.
        tcp_speed_mps: the TCP's speed, m/s.
    """

    time_s: float
    speed_mps: float
    stopped: bool
    event: MonitorEvent
    decision: ShieldDecision
    lamp: str
    tcp_m: NDArray[np.float64]
    tcp_velocity_mps: NDArray[np.float64]
    hand_m: NDArray[np.float64]
    surface_distance_m: float
    separation_m: float
    tcp_speed_mps: float


def _floats3(name: str, x) -> list[float]:
    t = type(x)
    v = x.tolist() if t is np.ndarray else (x if t is list else [float(c) for c in x])
    if len(v) != 3 or isinstance(v[0], list):
        raise ValueError(f"{name} must have shape (3,), got {np.shape(x)}")
    return v


@dataclass
class _Grasp:
    token: str = ""
    eq_id: int = -1


class Cell:
    """The collaborative cell, ready to tick.

    Args:
        shield: a shield or its name (``"ttc"``, ``"iso"``, ``"fuzzy_iso"``, ``"none"``).
        cell: the scene's :class:`~ttc_gym.sim.scene.CellConfig` (tray, tokens).
        controller: the arm's :class:`~ttc_gym.sim.controller.ControllerConfig`; its nominal
            speed is Algorithm 1's V_rn.
        sim: timing and sensing.
        **shield_params: parameters for :func:`~ttc_gym.safety.make_shield` with a name.
    """

    def __init__(
        self,
        shield: Shield | str = "ttc",
        *,
        cell: CellConfig | None = None,
        controller: ControllerConfig | None = None,
        sim: SimConfig | None = None,
        **shield_params,
    ):
        cell, controller, sim = (
            cell or CellConfig(),
            controller or ControllerConfig(),
            sim or SimConfig(),
        )
        self.cell_cfg, self.controller_cfg, self.sim_cfg = cell, controller, sim
        self.model = build_model(cell)
        self.model.opt.timestep = sim.timestep_s
        self.data = mujoco.MjData(self.model)
        self.monitor = SafetyMonitor(shield, controller.nominal_speed_mps, **shield_params)
        self.controller = Gen3Controller(self.model, self.data, controller, sim.dt_s)
        self.human = HumanBody(self.model, self.data)
        self.sensing = Sensing(self.model, self.data, sim.sphere_set)
        m = self.model
        self._lamp = m.geom("lamp").id
        self._hand_mocap = self.human.mocap["hand"]
        self._qadr = self.controller.qadr
        self._tcp_site = m.site("tcp").id
        self._grasp = _Grasp()
        self._renderer: mujoco.Renderer | None = None
        self._radius_sum = float(self.sensing.robot_radii[0] + self.sensing.human_radii[0])
        # every robot sphere, for the separation of the hand from the robot (metrics, contacts)
        body = Sensing(self.model, self.data, "whole_body")
        self._body_sites = body.site_ids
        self._body_radii = body.robot_radii + HUMAN_SPHERE_RADII[0]
        self.reset()

    # ------------------------------------------------------------------ state
    @property
    def shield(self) -> Shield:
        return self.monitor.shield

    @property
    def time_s(self) -> float:
        return float(self.data.time)

    def reset(self, arm_q: ArrayLike = HOME, hand: ArrayLike = HAND_REST) -> None:
        """Tokens back in their feeders, the arm at rest at ``arm_q`` (7 joint angles, rad;
        default the home pose), the gripper open, the hand at ``hand`` (m), no stop latched."""
        q = np.asarray(arm_q, dtype=np.float64)
        if q.shape != (7,) or not np.all(np.isfinite(q)):
            raise ValueError(f"arm_q must be 7 finite joint angles in rad, got {arm_q!r}")
        hand = np.asarray(hand, dtype=np.float64)
        if hand.shape != (3,) or not np.all(np.isfinite(hand)):
            raise ValueError(f"hand must be a finite (x, y, z) in m, got {hand!r}")
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        m.eq_active0[:] = 0
        d.eq_active[:] = 0
        self._grasp = _Grasp()
        d.qpos[self._qadr] = q
        d.ctrl[self.controller.act] = q
        self.controller.set_gripper(0.0425)
        self.human.place(hand)
        self._hand_list, self._arm_stale = hand.tolist(), False
        mujoco.mj_forward(m, d)
        self.controller.reset()
        self.monitor.reset()
        self.sensing.reset()
        self._set_lamp("clear")

    def tcp(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The effector sphere's centre (m) and velocity (m/s) as of the last kinematics."""
        return self.sensing.tcp()

    def settle_at(
        self, tcp_m: ArrayLike, max_s: float = 10.0, tol_m: float = 5e-4
    ) -> NDArray[np.float64]:
        """Drive the TCP from the current state to ``tcp_m`` (gripper down) with the hand at
        rest, until it is within ``tol_m`` and at rest; returns the arm's 7 joint angles (rad),
        for :meth:`reset` to start a run there. Raises if the pose is not reached in ``max_s``."""
        target = np.asarray(tcp_m, dtype=np.float64)
        self.move_to(target)
        for _ in range(round(max_s * self.sim_cfg.control_hz)):
            self.tick(self._hand_list, [0.0, 0.0, 0.0])
            p, v = self.tcp()
            if (
                self.controller.arrived
                and np.linalg.norm(p - target) < tol_m
                and np.linalg.norm(v) < 1e-3
            ):
                return self.data.qpos[self._qadr].copy()
        raise RuntimeError(
            f"the TCP did not settle at {target.tolist()} within {max_s} s (unreachable?)"
        )

    # ------------------------------------------------------------------ commands
    def move_to(self, goal: ArrayLike) -> None:
        """Move the TCP along a straight line to ``goal`` (m), gripper down, at the speed the
        shield allows (see :class:`~ttc_gym.sim.controller.Gen3Controller`)."""
        self.controller.move_to(goal)

    def request_resume(self) -> None:
        """The human's resume command (Algorithm 1): honoured next tick if the shield is clear."""
        self.monitor.request_resume()

    @property
    def holding(self) -> str:
        """The name of the token in the gripper, or ``""``."""
        return self._grasp.token

    def grasp(self, token: str) -> bool:
        """Close the gripper on ``token`` (a body name like ``"token_robot_3"``) if its centre is
        within ``grasp_tolerance_m`` of the TCP; the token is then carried by a weld (a
        documented simplification of a friction grasp). Returns whether it was grasped."""
        if self._grasp.token:
            return False
        m, d = self.model, self.data
        try:
            body = m.body(token).id
            eq = m.equality(f"grasp_{token}").id
        except KeyError:
            raise ValueError(f"token must name a token body of the cell, got {token!r}") from None
        if m.eq_obj1id[eq] != m.body("gripper_base").id:
            raise ValueError(f"token {token!r} is not one of the robot's tokens")
        if (
            np.linalg.norm(d.xpos[body] - d.site_xpos[self._tcp_site])
            > self.sim_cfg.grasp_tolerance_m
        ):
            return False
        self._weld(eq, m.eq_obj1id[eq], body)
        self.controller.set_gripper(0.006)  # the pads close onto the token's sides
        self._grasp = _Grasp(token, eq)
        return True

    def release(self) -> str:
        """Open the gripper and let the held token go; returns its name (``""`` if none)."""
        token = self._grasp.token
        if token:
            self.data.eq_active[self._grasp.eq_id] = 0
            self._grasp = _Grasp()
        self.controller.set_gripper(0.0425)
        return token

    def attach(self, token: str, carrier_offset_m: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        """Put ``token`` in the human's hand (human tokens) and carry it there; for scripted
        humans that fill compartments."""
        m, d = self.model, self.data
        eq = m.equality(f"grasp_{token}").id
        body = m.body(token).id
        carrier = m.eq_obj1id[eq]
        qadr = m.jnt_qposadr[m.body_jntadr[body]]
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

    # ------------------------------------------------------------------ the tick
    def tick(
        self,
        hand_m: ArrayLike,
        hand_velocity_mps: ArrayLike,
        sensed_hand_m: ArrayLike | None = None,
        sensed_hand_velocity_mps: ArrayLike | None = None,
    ) -> Tick:
        """One control period with the human's hand at ``hand_m`` moving at
        ``hand_velocity_mps`` (its motion model's values; non-finite values stop the robot).

        ``sensed_hand_m`` / ``sensed_hand_velocity_mps``, when given, are what the shield sees
        instead (a tracker's noise and latency); the arm is drawn, and contacts measured, at the
        true hand."""
        m, d, sim = self.model, self.data, self.sim_cfg
        # 3-vectors as float lists: the per-tick path runs on plain floats (module docstring)
        hand = _floats3("hand_m", hand_m)
        hand_v = _floats3("hand_velocity_mps", hand_velocity_mps)
        seen = hand if sensed_hand_m is None else _floats3("sensed_hand_m", sensed_hand_m)
        seen_v = (
            hand_v
            if sensed_hand_velocity_mps is None
            else _floats3("sensed_hand_velocity_mps", sensed_hand_velocity_mps)
        )
        valid = math.isfinite(hand[0] + hand[1] + hand[2])
        if valid:  # an invalid reading moves nothing; the shield sees it and stops
            # the hand's mocap body every tick (a token may be welded to it); the arm, which
            # touches nothing, only when a picture is taken (sync_human)
            d.mocap_pos[self._hand_mocap] = hand
            self._hand_list = hand
            self._arm_stale = True
        t = float(d.time)
        tp, tv = self.sensing.tcp_floats()
        body_xpos = d.site_xpos[self._body_sites]  # a copy (fancy index), as of now
        if sim.sphere_set == "effector":
            out = self.monitor.step(tp, tv, seen, seen_v)
        else:
            ok = valid and math.isfinite(seen[0] + seen[1] + seen[2])
            arm = (
                self.human.spheres(seen, elbow_position(self.human.shoulder, seen))
                if ok
                else np.full((5, 3), np.nan)
            )
            out = self.monitor.step_sets(
                self.sensing.robot_set(), self.sensing.human_set(arm, seen_v, sim.dt_s)
            )
        dec = out.decision
        if out.stopped:
            lamp = "stopped"
        elif dec.threshold > -math.inf and dec.value < sim.warning_factor * dec.threshold:
            lamp = "warning"
        else:
            lamp = "clear"
        self._set_lamp(lamp)
        self.controller.tick(out.speed_mps)
        mujoco.mj_step(m, d, nstep=sim.substeps)
        # kinematics and velocities of the new state, for the next tick's sensing and IK
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_comVel(m, d)
        dx, dy, dz = tp[0] - hand[0], tp[1] - hand[1], tp[2] - hand[2]
        dist = math.sqrt(dx * dx + dy * dy + dz * dz) - self._radius_sum
        rel = body_xpos - hand
        sep = float((np.sqrt(np.einsum("ij,ij->i", rel, rel)) - self._body_radii).min())
        return Tick(
            t,
            out.speed_mps,
            out.stopped,
            out.event,
            dec,
            lamp,
            np.array(tp),
            np.array(tv),
            np.array(hand),
            dist,
            sep,
            math.sqrt(tv[0] * tv[0] + tv[1] * tv[1] + tv[2] * tv[2]),
        )

    def _set_lamp(self, state: str) -> None:
        if state != getattr(self, "lamp", None):
            self.model.geom_rgba[self._lamp] = LAMP_COLOURS[state]
            self.lamp = state

    # ------------------------------------------------------------------ pictures
    def render(
        self, camera: str = "overview", width: int = 640, height: int = 480
    ) -> NDArray[np.uint8]:
        """An RGB image (height, width, 3) of the cell from a named camera. Needs an OpenGL
        context: headless, set ``MUJOCO_GL=egl`` (or ``osmesa``) before importing mujoco."""
        if self._renderer is None or (self._renderer.width, self._renderer.height) != (
            width,
            height,
        ):
            self.close()
            self._renderer = mujoco.Renderer(self.model, height=height, width=width)
        self.sync_human()
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def sync_human(self) -> None:
        """Place the human's arm behind the hand's last position (the tick only moves the hand:
        the arm touches nothing, so it is placed when a picture or a viewer needs it)."""
        if self._arm_stale:
            self.human.place(self._hand_list)
            self._arm_stale = False

    def close(self) -> None:
        """Free the renderer's OpenGL context, if one was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __repr__(self) -> str:
        return f"Cell(shield={self.shield!r}, sphere_set={self.sim_cfg.sphere_set!r})"
