"""``TrayCollab-v0``: a Kinova Gen3 and a simulated human fill a tray together, safety-stopped."""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from ttc_gym.envs.task import (
    INTERACTIONS,
    STEAL_PROBABILITY,
    EpisodeMetrics,
    RewardWeights,
    check_max_episode_s,
    owners,
)
from ttc_gym.humans import CoWorker, CoWorkerConfig, HumanModel, Replay, ResumePolicy, ScriptedCase
from ttc_gym.humans.base import OWNER_HUMAN, TaskLayout, WorldView
from ttc_gym.safety import SHIELD_NAMES, _checks, make_shield
from ttc_gym.sim.cell import HAND_REST, Cell, SimConfig
from ttc_gym.sim.controller import ControllerConfig
from ttc_gym.sim.scene import CellConfig
from ttc_gym.sim.viewer import open_viewer

__all__ = ["TrayCollabEnv"]

ABOVE_Z = 0.12  # TCP height for travelling above the tray and the feeder, m
RELEASE_Z = 0.045  # TCP height at which a token is let go over a compartment, m
GRASP_DZ = 0.004  # TCP above a token's centre when the gripper closes on it, m
READY = (0.32, -0.22, 0.22)  # the safe pose: beside the robot's feeder, clear of the tray, m
SETTLE_TOL_M = 0.003  # a move is done when the TCP is this close to its goal, at rest
DWELL_S = 0.2  # time for the gripper to close or open, s
_READY_Q: dict[CellConfig, NDArray[np.float64]] = {}


def _ready_pose(cell_cfg: CellConfig) -> NDArray[np.float64]:
    """Joint angles with the TCP at READY, gripper down (solved once per tray)."""
    if cell_cfg not in _READY_Q:
        cell = Cell("none", cell=cell_cfg)
        _READY_Q[cell_cfg] = cell.settle_at(READY)
    return _READY_Q[cell_cfg]


def _make_human(human: str | HumanModel, params: dict, interaction: str) -> HumanModel:
    if isinstance(human, HumanModel):
        if params:
            raise ValueError(f"human_params {sorted(params)} given with a built human model")
        return human
    params = dict(params)
    resume_keys = {"withdraw_m", "reaction_time_s"}
    resume = ResumePolicy(**{k: params.pop(k) for k in list(params) if k in resume_keys})
    try:
        if human == "coworker":
            params.setdefault("steal_probability", STEAL_PROBABILITY[interaction])
            if "peak_speed_range_mps" in params:
                params["peak_speed_range_mps"] = tuple(params["peak_speed_range_mps"])
            return CoWorker(CoWorkerConfig(**params), resume)
        if isinstance(human, str) and human.startswith("scripted:"):
            return ScriptedCase(human.split(":", 1)[1], resume=resume, **params)
        if human == "replay" or (isinstance(human, str) and human.startswith("replay:")):
            path = human.split(":", 1)[1] if ":" in human else params.pop("path", None)
            return (
                Replay(path, resume=resume, **params) if path else Replay(resume=resume, **params)
            )
    except TypeError as exc:
        raise ValueError(
            f"human_params {sorted(params)} do not fit human={human!r}: {exc}"
        ) from None
    raise ValueError(
        "human must be 'coworker', 'scripted:<A-G>', 'replay' or 'replay:<csv path>', "
        f"or a HumanModel, got {human!r}"
    )


def _visit(point: NDArray, low_z: float, act: tuple) -> list[tuple]:
    """Above ``point``, down to ``low_z`` over it, ``act`` (grasp or release), wait for the
    gripper, back up."""
    above, low = point + (0, 0, ABOVE_Z), point + (0, 0, low_z)
    return [("move", above), ("move", low), act, ("dwell", DWELL_S), ("move", above.copy())]


MAX_SENSOR_LATENCY_S = 1.0
"""The largest ``sensor_latency_s``, s: hand trackers lag 10-300 ms; a second is a broken one."""


class TrayCollabEnv(gym.Env):
    """A Kinova Gen3 and a simulated human fill the compartments of a tray together; the robot's
    safety stop (TTC, ISO/TS 15066 or Fuzzy ISO) is part of the environment.

    ## Description
    The chapter's collaborative task (section 1.5.3, Fig. 1.5) in the MuJoCo cell of
    :mod:`ttc_gym.sim`: the agent is the robot's *task planner*. It chooses which compartment the
    robot fills next; the robot then picks a token from its feeder and places it there with
    straight TCP moves at the nominal speed (0.2 m/s), while the human (by default a stochastic
    co-worker) fills compartments too. Algorithm 1 runs at 100 Hz inside the environment: the
    chosen shield watches the robot and the human, and its safety-rated monitored stop latches
    until the human gives the resume command. No action can bypass it.

    ## Semi-MDP
    One ``step`` is one *decision*, simulated at 100 Hz until the first of:
    the token is placed (``info["outcome"] == "placed"``); the human filled the robot's target
    first (``"taken"``: the move is abandoned, the robot keeps the token); a safety stop issued
    during the step was resolved by the human's resume command (``"resumed"``); a wait ended
    (``"waited"``); the tray is full (``"tray_full"``); the time limit (``"time_limit"``).
    ``info["sim_time_s"]`` is the simulated time the step took; rewards and costs are per step.

    ## Action Space
    ``Discrete(n + 1)`` for ``n`` compartments: ``i < n`` fills compartment ``i`` (row by row
    from the robot's side), ``n`` waits (the robot goes to a safe pose beside its feeder for
    ``wait_s``). :meth:`action_masks` (True = allowed; for sb3-contrib's MaskablePPO) allows the
    free compartments the robot may fill, and always the wait. A masked action is carried out as a
    wait, flagged in ``info["masked_action"]`` and weighted by ``reward_weights.masked_action``.

    ## Observation Space
    ``Box(float32)`` of ``18 + 4 n`` elements (all positions in m in the cell's frame, velocities
    in m/s; see :attr:`obs_names`):

    | index | element |
    |---|---|
    | 0-2 | TCP position |
    | 3-5 | TCP velocity |
    | 6 | gripper opening, 0 closed .. 1 open |
    | 7 | holding a token (0/1) |
    | 8-10 | human hand position as sensed (noise and latency included) |
    | 11-13 | human hand velocity as sensed |
    | 14 .. 14+n-1 | compartment filled (0/1) |
    | 14+n .. 14+2n-1 | compartment the robot may fill (0/1) |
    | 14+2n .. 14+3n-1 | robot's current target (one-hot, all 0 when none) |
    | 14+3n .. 14+4n-1 | human's current target (one-hot, all 0 when none) |
    | 14+4n | safety stop latched (0/1) |
    | 15+4n | the shield's criterion, scaled to [0, 1]: TTC / 10 s, or distance / 2 m, capped |
    | 16+4n | the margin to the threshold, same scale, in [-1, 1] |
    | 17+4n | fraction of the episode's time left |

    ## Rewards
    ``robot_fill`` per token the robot placed + ``completion`` once when the tray is full +
    ``time_per_s`` per simulated second + ``safety_stop`` per stop issued + ``masked_action`` +
    ``contact`` per contact while moving (weights: :class:`~ttc_gym.envs.task.RewardWeights`;
    the terms are in ``info["reward_terms"]``). **Cost** (Safety-Gymnasium convention):
    ``info["cost"]`` counts the contacts while the robot moved during the step, and
    ``info["episode_cost"]`` their running sum. A contact is the hand sphere touching any robot
    sphere (between surfaces, :data:`~ttc_gym.sim.sensing.ROBOT_SPHERES`); it counts as "while
    moving" when the TCP is faster than ``moving_threshold_mps`` at its onset.

    ## Starting State
    The robot at rest at its safe pose, gripper open and pointing down, tokens in the feeders,
    the tray empty, the human's hand at rest on its side; the human model draws its first moves
    from the seed.

    ## Episode End
    Terminated when every compartment is filled (``info["completion_time_s"]`` then gives the
    simulated time); truncated at ``max_episode_s`` of simulated time. A ``step()`` after either
    raises ``gymnasium.error.ResetNeeded`` (it would pay and count the end again): ``reset()``.
    A hand reading that is not finite stops the robot (``invalid_input``); the observation then
    holds the last finite reading, a criterion of 0 and a margin of -1 (stopped), and stays
    inside ``observation_space``.

    ## Arguments
    ``gym.make("TrayCollab-v0", **kwargs)`` with: ``shield`` ("ttc", "iso", "fuzzy_iso", "none";
    or a :class:`~ttc_gym.safety.Shield`), ``shield_params`` (for :func:`make_shield`, e.g.
    ``{"ttstop_s": 0.5}``), ``human`` ("coworker", "scripted:A".."scripted:G", "replay",
    "replay:<csv>", or a :class:`~ttc_gym.humans.HumanModel`), ``human_params`` (for the model,
    e.g. ``{"peak_speed_range_mps": (0.3, 0.6), "reaction_time_s": 1.0}``), ``interaction``
    ("low", "medium", "high"), ``tray_rows``, ``tray_cols``, ``nominal_speed_mps``,
    ``stopping_time_s``, ``sphere_set`` ("effector", "whole_body"), ``sensor_noise_std_m``,
    ``sensor_latency_s`` (whole 0.01 s ticks, at most :data:`MAX_SENSOR_LATENCY_S`),
    ``reward_weights`` (dict or RewardWeights), ``max_episode_s`` (0.01 s to a day),
    ``wait_s``, ``moving_threshold_mps``, ``render_mode`` ("rgb_array", "human"), ``width``,
    ``height``, ``camera``. A bad value raises ``ValueError`` naming it. The attribute
    ``on_tick`` (default None) takes a callable run with the env after every 100 Hz tick, for
    videos and logs (``ttc-gym render --out episode.mp4`` records its frames so).

    ## Version History
    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": ["rgb_array", "human"], "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        shield: Any = "ttc",
        shield_params: dict | None = None,
        human: str | HumanModel = "coworker",
        human_params: dict | None = None,
        interaction: str = "medium",
        tray_rows: int = 3,
        tray_cols: int = 4,
        nominal_speed_mps: float = 0.2,
        stopping_time_s: float = 0.25,
        sphere_set: str = "effector",
        sensor_noise_std_m: float = 0.0,
        sensor_latency_s: float = 0.0,
        reward_weights: RewardWeights | dict | None = None,
        max_episode_s: float = 180.0,
        wait_s: float = 1.0,
        moving_threshold_mps: float = 0.01,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "overview",
    ):
        _checks.choice("interaction", interaction, INTERACTIONS)
        _checks.choice("sphere_set", sphere_set, ("effector", "whole_body"))
        if render_mode is not None:
            _checks.choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        _checks.choice("camera", camera, ("overview", "top"))
        for name, value in (("tray_rows", tray_rows), ("tray_cols", tray_cols)):
            if _checks.integer(name, value, 1) > 8:
                raise ValueError(f"{name} must be an integer from 1 to 8, got {value!r}")
        for name, value in (
            ("nominal_speed_mps", nominal_speed_mps),
            ("stopping_time_s", stopping_time_s),
            ("max_episode_s", max_episode_s),
            ("wait_s", wait_s),
        ):
            _checks.positive(name, value)
        for name, value in (
            ("sensor_noise_std_m", sensor_noise_std_m),
            ("sensor_latency_s", sensor_latency_s),
            ("moving_threshold_mps", moving_threshold_mps),
        ):
            _checks.non_negative(name, value)
        check_max_episode_s(max_episode_s)
        tick_s = 1.0 / SimConfig().control_hz
        ticks = sensor_latency_s / tick_s
        if sensor_latency_s > MAX_SENSOR_LATENCY_S or abs(ticks - round(ticks)) > 1e-6:
            raise ValueError(
                f"sensor_latency_s must be a whole number of {tick_s} s control ticks from 0 to "
                f"{MAX_SENSOR_LATENCY_S} s, got {sensor_latency_s!r}"
            )
        if not (
            isinstance(width, int | np.integer)
            and not isinstance(width, bool)
            and 16 <= width <= 1280
            and isinstance(height, int | np.integer)
            and not isinstance(height, bool)
            and 16 <= height <= 960
        ):
            raise ValueError(
                "width and height must be integers, 16..1280 and 16..960, "
                f"got {width!r}, {height!r}"
            )
        if isinstance(shield, str) and shield not in SHIELD_NAMES:
            raise ValueError(f"shield must be one of {SHIELD_NAMES} or a Shield, got {shield!r}")
        try:
            shield_obj = (
                make_shield(shield, **(shield_params or {})) if isinstance(shield, str) else shield
            )
        except (TypeError, ValueError) as exc:
            raise ValueError(
                f"shield_params {shield_params!r} do not fit shield={shield!r}: {exc}"
            ) from None
        self.reward_weights = RewardWeights.from_any(reward_weights)
        self.interaction = interaction
        self.human_model = _make_human(human, human_params or {}, interaction)
        n = tray_rows * tray_cols
        self.cell_cfg = CellConfig(tray_rows=tray_rows, tray_cols=tray_cols, tokens_per_feeder=n)
        self.cell = Cell(
            shield_obj,
            cell=self.cell_cfg,
            controller=ControllerConfig(
                nominal_speed_mps=nominal_speed_mps, stopping_time_s=stopping_time_s
            ),
            sim=SimConfig(sphere_set=sphere_set),
        )
        self.model, self.data = self.cell.model, self.cell.data
        self.dt_s = self.cell.sim_cfg.dt_s
        self.n = n
        self.owner = owners(tray_rows, tray_cols, interaction)
        self.compartments = self.cell_cfg.compartment_centers()
        m = self.model
        self.layout = TaskLayout(
            compartments=self.compartments,
            owner=self.owner,
            feeder=m.site("human_feeder").pos.copy(),
            rest=np.array(HAND_REST),
        )
        self.sensor_noise_std_m = float(sensor_noise_std_m)
        self.latency_ticks = round(sensor_latency_s / self.dt_s)
        self.max_episode_s, self.wait_s = float(max_episode_s), float(wait_s)
        self.moving_threshold_mps = float(moving_threshold_mps)
        self.render_mode, self.width, self.height, self.camera = render_mode, width, height, camera
        self._viewer = None
        self.on_tick = None
        """A callable run with the env after every 100 Hz tick (videos, logging), or None."""
        self._robot_tokens = [m.body(f"token_robot_{k}").id for k in range(n)]
        self._human_tokens = [m.body(f"token_human_{k}").id for k in range(n)]
        self._ready_q = _ready_pose(self.cell_cfg)
        self.action_space = spaces.Discrete(n + 1)
        self.wait_action = n
        low, high = self._bounds()
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.obs_names = self._names()
        self._unit = 10.0 if self.cell.shield.name == "ttc" else 2.0

    # ------------------------------------------------------------------ spaces
    def _bounds(self):
        n = self.n
        low = np.concatenate(
            (
                [-2, -2, -2],
                [-5, -5, -5],
                [0, 0],
                [-2, -2, -2],
                [-5, -5, -5],
                np.zeros(4 * n),
                [0, 0, -1, 0],
            )
        ).astype(np.float32)
        high = np.concatenate(
            ([2, 2, 2], [5, 5, 5], [1, 1], [2, 2, 2], [5, 5, 5], np.ones(4 * n), [1, 1, 1, 1])
        ).astype(np.float32)
        return low, high

    def _names(self) -> tuple[str, ...]:
        xyz = ("x", "y", "z")
        names = (
            [f"tcp_{a}" for a in xyz] + [f"tcp_v{a}" for a in xyz] + ["gripper_opening", "holding"]
        )
        names += [f"hand_{a}" for a in xyz] + [f"hand_v{a}" for a in xyz]
        for group in ("filled", "robot_may_fill", "robot_target", "human_target"):
            names += [f"{group}_{k}" for k in range(self.n)]
        return (*names, "stopped", "criterion", "margin", "time_left")

    def action_masks(self) -> NDArray[np.bool_]:
        """Allowed actions (True): free compartments the robot may fill, and the wait."""
        mask = np.ones(self.n + 1, dtype=bool)
        mask[: self.n] = ~self.occupancy & (self.owner != OWNER_HUMAN)
        return mask

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        hand = self.human_model.reset(self.np_random, self.layout, self.dt_s)
        self.cell.reset(arm_q=self._ready_q, hand=hand)
        self.occupancy = np.zeros(self.n, dtype=bool)
        self.n_filled = 0  # = occupancy.sum(), kept as a count for the per-tick checks
        self.metrics = EpisodeMetrics()
        self.robot_target = -1
        self.human_target = -1
        self.next_token = 0
        self.next_human_token = 0
        self.segment_index = 0
        self._hand = (hand.copy(), np.zeros(3))
        self._history: deque = deque(
            [self._hand] * (self.latency_ticks + 1), maxlen=self.latency_ticks + 1
        )
        self._sensed = self._hand
        self._last_tick = None
        self._separation = math.inf
        self._completion_time = None
        self._ended = None  # "terminated" or "been truncated" once the episode is over
        self._last_finite_reading = (hand.copy(), np.zeros(3))
        obs = self._obs()
        return obs, {"action_mask": self.action_masks()}

    # ------------------------------------------------------------------ the tick
    def _tick(self, step: dict) -> None:
        cell, met = self.cell, self.metrics
        tcp = self._last_tick.tcp_m if self._last_tick else cell.tcp()[0]
        ctl = cell.controller
        world = WorldView(
            float(self.data.time),
            tcp,
            cell.monitor.stopped,
            self._separation,
            self.occupancy,
            self.robot_target,
            self.segment_index,
            ctl._dir,
            ctl.length,
        )
        hs = self.human_model.step(world)
        self.human_target = hs.target
        if hs.filled >= 0 and not self.occupancy[hs.filled]:
            self._human_fill(hs.filled)
            step["filled_human"] += 1
        if hs.resume:
            cell.request_resume()
        self._hand = (hs.position, hs.velocity)
        if self.latency_ticks:
            self._history.append(self._hand)
            p, v = self._history[0]
        else:
            p, v = self._hand
        if self.sensor_noise_std_m:
            p = p + self.np_random.normal(0.0, self.sensor_noise_std_m, 3)
        self._sensed = (p, v)
        t = cell.tick(hs.position, hs.velocity, p, v)
        self._last_tick = t
        dt = self.dt_s
        moving = t.tcp_speed_mps > self.moving_threshold_mps
        if t.stopped:
            met.time_stopped_s += dt
        if moving:
            met.time_moving_s += dt
        if t.event == "stop_issued":
            met.n_stops += 1
            step["stops"] += 1
        elif t.event == "resumed":
            step["resumed"] = True
        sep = t.separation_m
        self._separation = sep
        if moving and sep < met.min_separation_moving_m:
            met.min_separation_moving_m = sep
        if sep < step["min_separation_m"]:
            step["min_separation_m"] = sep
        if sep <= 0.0:
            if not met.in_contact:
                if moving:
                    met.contacts_moving += 1
                    step["contacts_moving"] += 1
                else:
                    met.contacts_stopped += 1
            met.in_contact = True
        else:
            met.in_contact = False
        if self.on_tick is not None:
            self.on_tick(self)

    def _human_fill(self, k: int) -> None:
        """The human placed a token in compartment k: it appears there."""
        self.occupancy[k] = True
        self.n_filled += 1
        self.metrics.targets_filled_human += 1
        if self.next_human_token < self.n:
            body = self._human_tokens[self.next_human_token]
            self.next_human_token += 1
            jnt = self.model.body_jntadr[body]
            qa, da = self.model.jnt_qposadr[jnt], self.model.jnt_dofadr[jnt]
            self.data.qpos[qa : qa + 3] = self.compartments[k] + (0.0, 0.0, 0.012)
            self.data.qpos[qa + 3 : qa + 7] = (1.0, 0.0, 0.0, 0.0)
            self.data.qvel[da : da + 6] = 0.0

    # ------------------------------------------------------------------ the step
    def step(self, action):
        if self._ended is not None:
            raise gym.error.ResetNeeded(
                f"the episode has {self._ended}: call reset() before step() (Gymnasium's "
                "contract; another step would count the episode's end twice)"
            )
        if not self.action_space.contains(action):
            raise ValueError(
                f"action must be an integer in [0, {self.n}] (Discrete({self.n + 1})), "
                f"got {action!r}"
            )
        a = int(action)
        masked = not self.action_masks()[a]
        if masked:
            a = self.wait_action
        met = self.metrics
        t0 = float(self.data.time)
        before = (met.targets_filled_robot, met.episode_cost)
        step = {
            "stops": 0,
            "resumed": False,
            "filled_human": 0,
            "min_separation_m": math.inf,
            "contacts_moving": 0,
        }
        self.robot_target = a if a < self.n else -1
        outcome = self._execute(a, step, t0)
        self.robot_target = -1 if outcome in ("placed", "taken") else self.robot_target
        sim_time = float(self.data.time) - t0
        full = bool(self.occupancy.all())
        if full and self._completion_time is None:
            self._completion_time = float(self.data.time)
        terminated = full
        truncated = not full and float(self.data.time) >= self.max_episode_s - 1e-9
        if terminated or truncated:
            self._ended = "terminated" if terminated else "been truncated"
        cost = float(step["contacts_moving"])
        met.episode_cost += cost
        if step["min_separation_m"] < met.episode_min_separation_m:
            met.episode_min_separation_m = step["min_separation_m"]
        w = self.reward_weights
        terms = {
            "robot_fill": w.robot_fill * (met.targets_filled_robot - before[0]),
            "completion": w.completion * float(full),
            "time": w.time_per_s * sim_time,
            "safety_stop": w.safety_stop * step["stops"],
            "masked_action": w.masked_action * float(masked),
            "contact": w.contact * step["contacts_moving"],
        }
        info = {
            "sim_time_s": sim_time,
            **met.as_info(),
            "min_separation_m": step["min_separation_m"],
            "cost": cost,
            "outcome": outcome,
            "masked_action": masked,
            "action_executed": a,
            "reward_terms": terms,
            "action_mask": self.action_masks(),
        }
        if full:
            info["completion_time_s"] = self._completion_time
        if self.render_mode == "human":
            self.render()
        return self._obs(), float(sum(terms.values())), terminated, truncated, info

    def _execute(self, a: int, step: dict, t0: float) -> str:
        """Run the decision's plan tick by tick; returns the outcome (class docstring)."""
        if a == self.wait_action:
            self.cell.move_to(READY)  # toward the safe pose, for wait_s
            self.segment_index += 1
            plan = [("until", t0 + self.wait_s)]
        else:
            plan = []
            if not self.cell.holding:
                token = self.data.xpos[self._robot_tokens[min(self.next_token, self.n - 1)]]
                plan += _visit(token, GRASP_DZ, ("grasp", None))
            plan += _visit(self.compartments[a], RELEASE_Z, ("release", a))
        placed = False
        for kind, arg in plan:
            if kind == "move":
                self.cell.move_to(arg)
                self.segment_index += 1
            elif kind == "grasp":
                ok = self.cell.grasp(f"token_robot_{min(self.next_token, self.n - 1)}")
                self.next_token += 1  # a token that could not be grasped is skipped next time
                if not ok:
                    return "grasp_failed"
                continue
            elif kind == "release":
                if self.occupancy[arg]:
                    return "taken"
                self.cell.release()
                self.occupancy[arg] = True
                self.n_filled += 1
                self.metrics.targets_filled_robot += 1
                self.robot_target = -1
                placed = True
                continue
            end = (
                float(self.data.time) + arg
                if kind == "dwell"
                else (arg if kind == "until" else math.inf)
            )
            moved_since = 0.0
            while True:
                if self.n_filled == self.n:
                    return "tray_full"
                if self.data.time >= self.max_episode_s - 1e-9:
                    return "time_limit"
                if a < self.n and not placed and self.occupancy[a]:
                    self.cell.move_to(self.cell.controller.point())  # hold where it is
                    return "taken"
                self._tick(step)
                if step["resumed"]:
                    return "resumed"
                if self.cell.monitor.stopped:
                    continue
                now = float(self.data.time)
                if kind == "move":
                    ctl = self.cell.controller
                    if ctl.arrived:
                        moved_since += self.dt_s
                        err = self._last_tick.tcp_m - arg
                        if float(err @ err) < SETTLE_TOL_M**2 or moved_since > 0.5:
                            break
                elif now >= end - 1e-9:
                    break
        if a == self.wait_action:
            return "waited"
        return "placed" if placed else "taken"

    # ------------------------------------------------------------------ observation
    def _obs(self) -> NDArray[np.float32]:
        n = self.n
        obs = np.empty(18 + 4 * n, dtype=np.float64)
        if self._last_tick is None:
            tcp, tcp_v = self.cell.tcp()
        else:
            tcp, tcp_v = self._last_tick.tcp_m, self._last_tick.tcp_velocity_mps
        obs[0:3], obs[3:6] = tcp, tcp_v
        obs[6] = self.data.ctrl[self.cell.controller.gripper_act] / 0.0425
        obs[7] = float(bool(self.cell.holding))
        obs[8:11], obs[11:14] = self._finite_reading()
        obs[14 : 14 + n] = self.occupancy
        obs[14 + n : 14 + 2 * n] = self.owner != OWNER_HUMAN
        obs[14 + 2 * n : 14 + 4 * n] = 0.0
        if self.robot_target >= 0:
            obs[14 + 2 * n + self.robot_target] = 1.0
        if self.human_target >= 0:
            obs[14 + 3 * n + self.human_target] = 1.0
        obs[14 + 4 * n] = float(self.cell.monitor.stopped)
        dec = self._last_tick.decision if self._last_tick is not None else None
        value, margin = (self._unit, self._unit) if dec is None else (dec.value, dec.margin)
        if math.isnan(value) or math.isnan(margin):  # invalid input: the shield stopped
            value, margin = 0.0, -self._unit
        obs[15 + 4 * n] = min(max(value, 0.0), self._unit) / self._unit
        obs[16 + 4 * n] = min(max(margin, -self._unit), self._unit) / self._unit
        obs[17 + 4 * n] = max(0.0, 1.0 - float(self.data.time) / self.max_episode_s)
        low, high = self.observation_space.low, self.observation_space.high
        return np.clip(obs, low, high).astype(np.float32)

    def _finite_reading(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The tracked hand for the observation: a reading that is not finite (which stops the
        robot) is shown as the last finite one, so the observation stays inside its space."""
        p, v = self._sensed
        if np.isfinite(p).all() and np.isfinite(v).all():
            self._last_finite_reading = (p, v)
            return p, v
        last_p, last_v = self._last_finite_reading
        return np.where(np.isfinite(p), p, last_p), np.where(np.isfinite(v), v, last_v)

    # ------------------------------------------------------------------ pictures
    def render(self):
        if self.render_mode == "rgb_array":
            return self.cell.render(self.camera, self.width, self.height)
        if self.render_mode == "human":
            if self._viewer is None:
                self._viewer = open_viewer(self.model, self.data)
            self._viewer.sync()
        return None

    def close(self):
        self.cell.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
