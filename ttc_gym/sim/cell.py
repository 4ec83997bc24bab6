"""The running cell: physics, the Gen3 controller, the human's arm, sensing and the shield.

One :meth:`Cell.tick` is one 100 Hz control period of Algorithm 1 on the simulated robot:

1. the human's hand is placed where its motion model says (a mocap body; the arm behind it,
   which touches nothing, is placed when a picture is taken);
2. ``mj_step1``, the first half of MuJoCo's step, computes the kinematics and velocities of
   the current state, and sensing reads them (so there is no one-substep lag) and builds the
   sphere sets;
3. the :class:`~ttc_gym.safety.SafetyMonitor` consults the shield and publishes the speed
   (nominal, or 0 once a stop latched); the lamp takes its colour;
4. the controller advances the TCP's straight segment at that speed and writes the servos;
5. ``mj_step2`` finishes the step from there (forces, constraints, integration), and further
   substeps, if any, are whole ``mj_step`` calls.

Where MuJoCo's C library loads for Numba (:mod:`ttc_gym.sim.mjc`), the whole tick is one
compiled call, the built-in stop shields' decisions and Algorithm 1 included; other shields
decide in Python between two compiled halves (:mod:`ttc_gym.sim.compiled_tick`; the same
states and decisions as the Python path, bit for bit; :attr:`Cell.compiled`,
:attr:`Cell.compiled_shield`).

The step leaves the data's kinematics as ``mj_step`` does, of the state it started from: the
cell's readers between ticks (:meth:`Cell.tcp`, :meth:`Cell.robot_spheres`, the tokens'
grasp, a picture) bring them to the current state first, once
(:class:`~ttc_gym.sim.tick.KinematicsSync`), and code that reads ``cell.data`` itself calls
:meth:`Cell.sync_kinematics`. The next tick's ``mj_step1`` computes them anyway, so nothing is
computed twice in a tick nobody reads.

The shield sits inside the tick: whatever a caller (a planner, an RL agent) asks of the robot
goes through :meth:`move_to` and is carried out only at the speed the monitor publishes.
Physics is deterministic: the same calls from the same reset give bit-identical states.
"""

from __future__ import annotations

__all__ = ["LAMP_COLOURS", "Cell", "SimConfig", "Tick"]

import math
from functools import partial

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ttc_gym.safety import (
    MonitorEvent,
    SafetyMonitor,
    Shield,
    ShieldDecision,
    _checks,
    make_shield,
)
from ttc_gym.safety.base import DISABLED, verdict
from ttc_gym.sim import compiled_tick, mjc
from ttc_gym.sim.controller import (
    GRIPPER_OPEN_M,
    ControllerConfig,
    Gen3Controller,
)
from ttc_gym.sim.human_body import FOREARM_M, POLE, UPPER_ARM_M, HumanBody
from ttc_gym.sim.kernels import person_separation
from ttc_gym.sim.scene import HOME, CellConfig, build_model
from ttc_gym.sim.sensing import (
    HUMAN_SPHERE_RADII,
    ROBOT_SPHERE_RADII,
    make_sensing,
    robot_sphere_sites,
)
from ttc_gym.sim.tick import HAND_REST, LAMP_COLOURS, KinematicsSync, SimConfig, Tick
from ttc_gym.sim.tokens import Tokens
from ttc_gym.sim.views import LinkedViews
from ttc_gym.utils.jit import array_table

_new_tuple = tuple.__new__
_LAMPS = ("clear", "warning", "stopped")  # by compiled_tick.WHOLE's lamp codes
_EVENTS = (
    MonitorEvent.NONE,
    MonitorEvent.STOP_ISSUED,
    MonitorEvent.RESUMED,
    MonitorEvent.RESUME_REFUSED,
)  # by compiled_tick's EVENT_* codes

JOINT_FRICTION_NM = (0.1, 0.1, 0.1, 0.1, 0.05, 0.05, 0.05)
"""The arm's joint friction with :attr:`SimConfig.joint_friction`, N m (joints 1-7)."""


def _floats3(name: str, x) -> list[float]:
    t = type(x)
    v = x.tolist() if t is np.ndarray else (x if t is list else [float(c) for c in x])
    if len(v) != 3 or isinstance(v[0], list):
        raise ValueError(f"{name} must have shape (3,), got {np.shape(x)}")
    return v


class Cell(LinkedViews):
    """The collaborative cell, ready to tick.

    Args:
        shield: a :class:`~ttc_gym.safety.Shield`, or a name for one with its default
            parameters (``"ttc"``, ``"iso"``, ``"fuzzy_iso"``, ``"none"``, or a speed-scaling
            one, ``"ttc_scaled"``, ``"iso_scaled"``, ``"fuzzy_iso_scaled"``, which is fed the
            TCP's velocity at nominal speed along its segment and needs
            ``sphere_set="effector"``); a shield with other parameters is built by the caller
            (:func:`~ttc_gym.safety.make_shield`).
        cell: the scene's :class:`~ttc_gym.sim.scene.CellConfig` (tray, tokens).
        controller: the arm's :class:`~ttc_gym.sim.controller.ControllerConfig`; its nominal
            speed is Algorithm 1's V_rn.
        sim: timing and sensing.
    """

    def __init__(
        self,
        shield: Shield | str = "ttc",
        *,
        cell: CellConfig | None = None,
        controller: ControllerConfig | None = None,
        sim: SimConfig | None = None,
    ):
        cell, controller, sim = (
            cell or CellConfig(),
            controller or ControllerConfig(),
            sim or SimConfig(),
        )
        self.cell_cfg, self.controller_cfg, self.sim_cfg = cell, controller, sim
        self.model = build_model(cell)
        self.model.opt.timestep = sim.timestep_s
        if sim.sleep:
            self.model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
        shield = make_shield(shield) if isinstance(shield, str) else shield
        self._scales = bool(getattr(shield, "scales", False))
        if self._scales and sim.sphere_set != "effector":
            raise ValueError(
                f"shield {shield.name!r} scales the robot's speed, which the cell supports on the "
                f"effector pair only (sphere_set='effector'), got sphere_set={sim.sphere_set!r}: "
                "the whole body's velocities at nominal speed are not modelled yet"
            )
        self.data = mujoco.MjData(self.model)
        self._sync = KinematicsSync(self.model, self.data)
        self.monitor = SafetyMonitor(shield, controller.nominal_speed_mps)
        self.controller = Gen3Controller(self.model, self.data, controller, sim.dt_s)
        if sim.joint_friction:  # a model value the steps read, not the data's size
            self.model.dof_frictionloss[self.controller.dadr] = JOINT_FRICTION_NM
        self.human = HumanBody(self.model, self.data)
        self.sensing = make_sensing(
            sim.sphere_set, self.model, self.data, self.human, sim.dt_s, self._sync
        )
        m = self.model
        self._lamp = m.geom("lamp").id
        self._hand_mocap = self.human.mocap["hand"]
        self._qadr = self.controller.qadr
        self.tokens = Tokens(
            self.model, self.data, self.controller, sim.grasp_tolerance_m, self._sync
        )
        self._enforcing, self._warning_factor = shield.enforcing, sim.warning_factor
        self._renderer: mujoco.Renderer | None = None
        self._radius_sum = float(self.sensing.robot_radii[0] + self.sensing.human_radii[0])
        # every robot sphere, for the separation of the hand from the robot (metrics, contacts)
        self._body_sites = robot_sphere_sites(m)
        # the hand's and the arm's spheres against every robot sphere (radii summed, (5, 12))
        self._person_radii = HUMAN_SPHERE_RADII[:, None] + ROBOT_SPHERE_RADII[None, :]
        # no arm sphere is farther from the hand than the arm is long: beyond this hand
        # separation the arm cannot touch the robot
        self._arm_reach = UPPER_ARM_M + FOREARM_M + float(HUMAN_SPHERE_RADII.max())
        self._shoulder = np.array(self.human.shoulder, dtype=np.float64)
        self._pole = np.array(POLE)
        self._hand_arr = np.zeros(3)
        self._separations = np.zeros(2)  # written by the compiled kernel each tick
        se, ctl = self.sensing, self.controller
        tcp_ids = [se.site_ids[0], se.body_ids[0], se.root_ids[0]]
        self._tick_ids = np.array(tcp_ids + self._body_sites.tolist(), dtype=np.int64)
        self._tcp_out = np.zeros(6)
        nominal = controller.nominal_speed_mps
        self._tick_params = np.array(
            [nominal, ctl._accel, ctl.dt_s, *ctl._gains, UPPER_ARM_M, FOREARM_M]
        )
        # the compiled tick (module ttc_gym.sim.compiled_tick), chosen once
        self._compiled = compiled_tick.enabled()
        # the shield's decision and Algorithm 1 inside the compiled tick, for the shields
        # compiled_tick decides for (bound in _whole_tick for the shield and the parameters it
        # read, and bound again when they change)
        self._effector = sim.sphere_set == "effector"
        self._compiled_shield = True
        self._pair = np.zeros((4, 3))  # the TCP and the sensed hand, written by the kernel
        self._link()
        self.reset()

    def _link(self) -> None:
        """The tick's two physics halves, bound once (LinkedViews: a copy binds its own): with
        :attr:`compiled`, the kernels of :mod:`ttc_gym.sim.compiled_tick` with every argument
        that stays the same for the life of the cell (the data's addresses and arrays, the
        controller's state, which it writes in place) in one array table
        (:func:`~ttc_gym.utils.jit.array_table`: one argument instead of forty); otherwise
        :meth:`_physics_begin` and :meth:`_physics_finish`, the same steps through MuJoCo's
        bindings."""
        d, ctl = self.data, self.controller
        self._hand_view = d.mocap_pos[self._hand_mocap]
        # bound at the first tick (_whole_tick)
        self._whole, self._whole_keep = None, None
        self._whole_seen, self._whole_state = None, None
        if not self._compiled:
            self._begin, self._finish = self._physics_begin, self._physics_finish
            self._arrays, self._ints = (), ()
            return
        # the table holds addresses only: these tuples keep the arrays alive (they are the
        # data's, the controller's and the cell's own, written in place, never replaced)
        self._arrays = (
            d.mocap_pos, d.site_xpos, d.cvel, d.subtree_com, self._tick_ids, self._tcp_out,
            ctl._path, self._tick_params, ctl._jac_full, ctl._tcp_pos, ctl._tcp_mat,
            ctl._orientation_flat, ctl._line, ctl._joints, ctl._q, ctl._qdot, ctl._ctrl,
            self._shoulder, self._pole, self._person_radii, self._separations, self._pair,
            self._hand_arr,
        )  # fmt: skip
        assert len(self._arrays) == len(compiled_tick.CELL_ARRAYS)
        self._ints = (
            *mjc.addresses(self.model, d), self._hand_mocap, self.sim_cfg.substeps, ctl.site,
            ctl._dof0,
        )  # fmt: skip
        table = array_table(*self._arrays)
        ints = np.array(self._ints, dtype=np.int64)
        self._begin = partial(compiled_tick.begin, table, ints)
        self._finish = partial(compiled_tick.finish, table, ints)

    _VIEWS = ("_hand_view", "_begin", "_finish", "_arrays", "_ints", "_whole", "_whole_keep")

    def _whole_tick(self, monitor: SafetyMonitor):
        """The whole tick's entry (:data:`~ttc_gym.sim.compiled_tick.WHOLE`) bound for the
        monitor's shield and its parameters as they are now (bound again when they change: a
        shield is a plain object a user may change between ticks), or None where the tick's
        decision stays in Python (the Python tick, a shield the kernel does not decide for,
        :attr:`compiled_shield` off, whole-body sets decided by the shield's own NumPy
        path)."""
        shield, se = monitor.shield, self.sensing
        # what the binding read: the cheap test first (this runs every tick)
        twin = self._effector or se.compiled  # whole-body sets the shield decides in NumPy
        seen = (shield, monitor, monitor.nominal_speed_mps, monitor._automatic, twin)
        if seen == self._whole_seen and shield.__dict__ == self._whole_state:
            return self._whole
        self._whole_seen, self._whole_state = seen, dict(shield.__dict__)
        self._whole, self._whole_keep = None, None
        if not (self._compiled and self._compiled_shield and twin):
            return None
        radii = () if self._effector else (se.robot_radii, se.human_radii)
        tail = compiled_tick.shield_args(shield, *radii)
        if tail is None:
            return None
        kind, arrays = tail[0], tail[1:]
        arrays[0][11:14] = (
            monitor.nominal_speed_mps,
            1.0 if self._enforcing else 0.0,
            self._warning_factor,
        )
        if not self._effector:  # the sets' arrays: the sensing's, written in place
            wb = np.array([UPPER_ARM_M, FOREARM_M, se.dt_s])
            arrays = (*arrays, *se._ids, *se._arm, se._arm_prev, se._sets, wb)
        table = array_table(*self._arrays, *arrays)
        ints = [*self._ints, monitor._automatic, not self._effector]
        entry = compiled_tick.WHOLE[kind, not self._effector]
        self._whole = partial(entry, table, np.array(ints, dtype=np.int64))
        self._whole_keep = arrays  # the table's addresses are theirs
        self._whole_disabled = kind == compiled_tick.KIND_NONE
        return self._whole

    @property
    def compiled_shield(self) -> bool:
        """Whether, on the compiled path, the shield's decision and Algorithm 1 run inside the
        tick's one compiled call for the stop shields the kernel decides for (``ttc``,
        ``iso``, ``fuzzy_iso``, and ``none`` on the effector pair:
        :data:`~ttc_gym.sim.compiled_tick.CRITERIA`; the same decisions to the bit);
        False: the shield decides in Python between the two compiled halves (for benchmarks
        and tests). Settable."""
        return self._compiled_shield

    @compiled_shield.setter
    def compiled_shield(self, value: bool) -> None:
        self._compiled_shield = _checks.boolean("compiled_shield", value)
        self._whole_seen = None  # bound again at the next tick

    @property
    def compiled(self) -> bool:
        """Whether the tick runs compiled (by default where MuJoCo's C library loads for
        Numba; the Python path gives the same states bit for bit). Settable."""
        return self._compiled

    @compiled.setter
    def compiled(self, value: bool) -> None:
        _checks.boolean("compiled", value)
        if value and not mjc.AVAILABLE:
            raise ValueError(
                f"compiled=True needs MuJoCo's C library for Numba: {mjc.UNAVAILABLE_REASON}"
            )
        self._compiled = value
        self._link()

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
        self.tokens.reset()
        d.qpos[self._qadr] = q
        d.ctrl[self.controller.act] = q
        self.controller.set_gripper(GRIPPER_OPEN_M)
        self.human.place(hand)
        self._hand_list, self._arm_stale = hand.tolist(), False
        mujoco.mj_forward(m, d)
        self._sync.stale = False
        self.controller.reset()
        self.monitor.reset()
        self.sensing.reset()
        self._set_lamp("clear")

    def robot_spheres(self) -> NDArray[np.float64]:
        """Centres of all the robot's spheres now, (12, 3), m."""
        self._sync()
        return self.data.site_xpos[self._body_sites]

    def tcp(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The effector sphere's centre (m) and velocity (m/s) now."""
        return self.sensing.tcp()

    def sync_kinematics(self) -> None:
        """Bring ``data``'s kinematics and velocities (``xpos``, ``site_xpos``, ``cvel``, ...)
        to the current state, for code that reads them itself between ticks: a tick leaves
        them as ``mj_step`` does, of the state it started from (module docstring). Costs
        nothing when they are current."""
        self._sync()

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

    # the tokens (:class:`~ttc_gym.sim.tokens.Tokens`)
    @property
    def holding(self) -> str:
        """The name of the token in the gripper, or ``""``."""
        return self.tokens.holding

    def grasp(self, token: str) -> bool:
        """:meth:`Tokens.grasp <ttc_gym.sim.tokens.Tokens.grasp>`: close on ``token`` if it is
        under the TCP; returns whether it was grasped."""
        return self.tokens.grasp(token)

    def release(self) -> str:
        """Open the gripper and let the held token go; returns its name (``""`` if none)."""
        return self.tokens.release()

    def token_position(self, token: str) -> NDArray[np.float64]:
        return self.tokens.token_position(token)

    def place_token(self, token: str, position_m: ArrayLike) -> None:
        self.tokens.place_token(token, position_m)

    def attach(self, token: str, carrier_offset_m: ArrayLike = (0.0, 0.0, 0.0)) -> None:
        self.tokens.attach(token, carrier_offset_m)

    def detach(self, token: str) -> None:
        self.tokens.detach(token)

    def feeder_position(self, who: str) -> NDArray[np.float64]:
        """The centre of the ``"robot"``'s or the ``"human"``'s feeder on the table, m."""
        _checks.choice("who", who, ("robot", "human"))
        return self.model.site(f"{who}_feeder").pos.copy()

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
        # 3-vectors as lists of floats: at a few floats each, plain Python arithmetic is several
        # times faster than NumPy's per-call overhead on this 100 Hz path
        hand = _floats3("hand_m", hand_m)
        hand_v = _floats3("hand_velocity_mps", hand_velocity_mps)
        # a tracker without noise or latency hands back the very arrays it was given
        seen = (
            hand
            if sensed_hand_m is None or sensed_hand_m is hand_m
            else _floats3("sensed_hand_m", sensed_hand_m)
        )
        seen_v = (
            hand_v
            if sensed_hand_velocity_mps is None or sensed_hand_velocity_mps is hand_velocity_mps
            else _floats3("sensed_hand_velocity_mps", sensed_hand_velocity_mps)
        )
        valid = math.isfinite(hand[0] + hand[1] + hand[2])
        if valid:  # an invalid reading moves nothing; the shield sees it and stops
            # the hand's mocap body every tick (a token may be welded to it, and the first
            # physics half writes it; the separations read it there); the arm, which touches
            # nothing, only when a picture is taken (sync_human)
            self._hand_list = hand
            self._arm_stale = True
        else:
            self._hand_arr[:] = hand  # the separations read the bad reading here
        t = float(self.data.time)  # the first half (mj_step1) does not advance the time
        arm_reach = self._arm_reach if valid else -math.inf
        mon = self.monitor
        whole = self._whole_tick(mon)
        r = None
        if whole is not None:  # the whole tick in one call (its steps are those below)
            r = whole(
                hand[0], hand[1], hand[2], valid, seen[0], seen[1], seen[2], seen_v[0],
                seen_v[1], seen_v[2], mon.stopped, mon._resume_pending,
                self._effector or self.sensing._have_prev, arm_reach,
            )  # fmt: skip
        return self._tick_rest(r, t, hand, seen, seen_v, valid, arm_reach)

    def _tick_rest(self, r, t, hand, seen, seen_v, valid, arm_reach) -> Tick:
        """The tick after the whole tick's call (its result ``r``; None: the tick without it),
        from the time ``t`` at its start, the hand and its sensed reading as lists of floats."""
        mon = self.monitor
        done = False
        if r is not None:
            outcome, body_xpos, px, py, pz, vx, vy, vz = r[:8]
            done = outcome == compiled_tick.DONE
            if outcome != compiled_tick.BEGUN and not self._effector:
                self.sensing._have_prev = True  # the kernel made this tick's sets
        else:
            # the hand placed, then the kinematics and velocities of the current state (the
            # mocap hand's included), the first half of the physics step (mj_step1; mj_step2
            # goes on from them); the TCP as sensed and a copy of the robot's spheres, as of now
            body_xpos, px, py, pz, vx, vy, vz = self._begin(hand[0], hand[1], hand[2], valid)
        tp, tv = [px, py, pz], [vx, vy, vz]
        if done:
            value, threshold, ri, hi, stopped, pending, code, speed, lamp = r[8:]
            mon.stopped, mon._resume_pending = stopped, pending
            mon.n_stops += code == compiled_tick.EVENT_STOP_ISSUED
            event = _EVENTS[code]
            decision = self._whole_decision(value, threshold, ri, hi)
            if _LAMPS[lamp] != self.lamp:  # _lamp_state's, computed in the kernel
                self._set_lamp(_LAMPS[lamp])
        else:
            self._sync.stale = False  # a read within the tick (a bad hand's sets) computes nothing
            if r is not None and outcome == compiled_tick.SETS_MADE:
                out = self.sensing.decide_on_sets(mon)
            else:
                # a speed-scaling shield scales the TCP's velocity at nominal speed, not the
                # slowed one
                v_shield = self.controller.nominal_velocity() if self._scales else tv
                out = self.sensing.decide(mon, (tp, v_shield), seen, seen_v, valid)
            speed, stopped, event, decision = out
            self._set_lamp(self._lamp_state(stopped, decision))
            # the controller at the published speed, the rest of the physics, and the hand's
            # and the arm's five spheres against the robot's twelve (a hand that is not finite
            # has a separation of NaN or inf, and no arm is placed)
            self._finish(speed, body_xpos, valid, arm_reach)
        return self._ticked(t, speed, stopped, event, decision, tp, tv, hand, body_xpos)

    def _whole_decision(self, value, threshold, ri, hi) -> ShieldDecision:
        """The decision the whole tick's call made (its value, threshold and deciding pair)."""
        if self._whole_disabled:
            return _new_tuple(
                ShieldDecision, (False, value, threshold, math.inf, DISABLED, 0, 0, 1.0)
            )
        return verdict(value, threshold, 1.0, ri, hi)

    def _ticked(self, t, speed, stopped, event, decision, tp, tv, hand, body_xpos) -> Tick:
        """What a tick reports, its physics done (the TCP's ``tp``, ``tv`` and the ``hand`` as
        lists of floats)."""
        # the data's kinematics are of the tick's start now, as after mj_step
        self._sync.stale = True
        dx, dy, dz = tp[0] - hand[0], tp[1] - hand[1], tp[2] - hand[2]
        separation, arm_sep = self._separations.tolist()
        # the fields in Tick's order, built with tuple.__new__: a NamedTuple's own constructor
        # is Python code that takes four times as long with these fourteen keywords
        return _new_tuple(
            Tick,
            (
                t,  # time_s
                speed,  # speed_mps
                stopped,  # stopped
                event,  # event
                decision,  # decision
                self.lamp,  # lamp
                np.array(tp),  # tcp_m
                np.array(tv),  # tcp_velocity_mps
                np.array(hand),  # hand_m
                math.sqrt(dx * dx + dy * dy + dz * dz) - self._radius_sum,  # surface_distance_m
                separation,  # separation_m
                math.sqrt(tv[0] * tv[0] + tv[1] * tv[1] + tv[2] * tv[2]),  # tcp_speed_mps
                body_xpos,  # robot_spheres_m
                arm_sep,  # arm_separation_m
            ),
        )

    def _physics_begin(self, hx: float, hy: float, hz: float, valid: bool) -> tuple:
        """:func:`~ttc_gym.sim.compiled_tick.tick_begin` through MuJoCo's bindings (the Python
        tick): the same steps, the same numbers."""
        d = self.data
        if valid:
            self._hand_view[:] = (hx, hy, hz)
        mujoco.mj_step1(self.model, d)
        tp, tv = self.sensing.tcp_floats()
        # a copy, as of now (take: a quarter of a fancy index's time, the same numbers)
        body = d.site_xpos.take(self._body_sites, axis=0)
        return body, tp[0], tp[1], tp[2], tv[0], tv[1], tv[2]

    def _physics_finish(self, speed, body, valid: bool, arm_reach: float) -> None:
        """:func:`~ttc_gym.sim.compiled_tick.tick_finish` through MuJoCo's bindings (the Python
        tick): the same steps, the same numbers."""
        m, d, substeps = self.model, self.data, self.sim_cfg.substeps
        self.controller.tick(speed)
        mujoco.mj_step2(m, d)
        if substeps > 1:
            mujoco.mj_step(m, d, nstep=substeps - 1)
        hand = self._hand_view if valid else self._hand_arr
        person_separation(
            body, hand, self._shoulder, self._pole, UPPER_ARM_M, FOREARM_M, self._person_radii,
            arm_reach, self._separations,
        )  # fmt: skip

    def _lamp_state(self, stopped: bool, decision: ShieldDecision) -> str:
        """Red while stopped; amber while an enforcing shield's criterion is within
        ``warning_factor`` of its threshold, or while a speed-scaling shield slows the robot;
        green otherwise."""
        if stopped:
            return "stopped"
        if self._scales:
            return "warning" if decision.speed_scale < 1.0 else "clear"
        if self._enforcing and decision.value < self._warning_factor * decision.threshold:
            return "warning"
        return "clear"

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
        self._sync()
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def sync_human(self) -> None:
        """Place the human's arm behind the hand's last position (the tick only moves the hand:
        the arm touches nothing, so it is placed when a picture or a viewer needs it)."""
        if self._arm_stale:
            self.human.place(self._hand_list)
            self._arm_stale = False
            self._sync.stale = True  # the arm's bodies moved: their kinematics are old

    def close(self) -> None:
        """Free the renderer's OpenGL context, if one was made."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __repr__(self) -> str:
        return f"Cell(shield={self.shield!r}, sphere_set={self.sensing.name!r})"
