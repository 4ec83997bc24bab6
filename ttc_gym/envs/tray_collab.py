"""``TrayCollab-v0``: a Kinova Gen3 and a simulated human fill a tray together, safety-stopped.

The env composes its parts (:mod:`~ttc_gym.envs.config` builds them from the arguments): the
cell (:class:`~ttc_gym.sim.cell.Cell`: physics, controller, sensing, the shield's Algorithm 1),
the human model, the tracker between them (:class:`~ttc_gym.sim.tracker.Tracker`), the tray
(:class:`~ttc_gym.envs.task.Tray`), the robot's plan (:class:`~ttc_gym.envs.plan.PlanExecutor`),
the metrics (:mod:`~ttc_gym.envs.metrics`) and the observation's layout
(:class:`~ttc_gym.envs.layout.ObsLayout`). One ``step`` hands the decision to the plan, which
runs :meth:`TrayCollabEnv._tick` until the decision's outcome; one tick steps the human, reads
the tracker, ticks the cell and records the metrics.
"""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from ttc_gym.envs import config
from ttc_gym.envs.layout import ObsLayout
from ttc_gym.envs.metrics import EpisodeMetrics, StepTotals
from ttc_gym.envs.observation import Observer
from ttc_gym.envs.partner import PartnerHistory
from ttc_gym.envs.plan import READY, PlanExecutor
from ttc_gym.envs.task import Tray, owners, reward_terms
from ttc_gym.envs.tick_loop import TickLoop
from ttc_gym.humans.base import TaskLayout, WorldView
from ttc_gym.sim import compiled_tick
from ttc_gym.sim.cell import HAND_REST, Cell, SimConfig, Tick
from ttc_gym.sim.scene import CellConfig
from ttc_gym.sim.sensing import HUMAN_SPHERE_RADII, ROBOT_SPHERE_RADII
from ttc_gym.sim.viewer import open_viewer

__all__ = ["TrayCollabEnv"]

_new_tuple = tuple.__new__

_READY_Q: dict[tuple[CellConfig, int, bool, bool], NDArray[np.float64]] = {}


def _ready_pose(cell_cfg: CellConfig, sim: SimConfig) -> NDArray[np.float64]:
    """Joint angles with the TCP at READY, gripper down, as the cell's own physics settles
    there (solved once per tray and physics: the substeps, sleeping islands, joint friction)."""
    key = (cell_cfg, sim.substeps, sim.sleep, sim.joint_friction)
    if key not in _READY_Q:
        physics = SimConfig(
            substeps=sim.substeps, sleep=sim.sleep, joint_friction=sim.joint_friction
        )
        cell = Cell("none", cell=cell_cfg, sim=physics)
        # on the Python tick (the compiled tick's states, bit for bit, in some 30 ms): a
        # compiled tick for this "none" shield would cost a process its compilation, about 1 s
        cell.compiled = False
        _READY_Q[key] = cell.settle_at(READY)
    return _READY_Q[key]


DEFAULT_EPISODE_S = 180.0
"""An episode's default length in simulated seconds (``max_episode_s``)."""


class TrayCollabEnv(gym.Env):
    """A Kinova Gen3 and a simulated human fill the compartments of a tray together; the robot's
    safety stop (TTC, ISO/TS 15066 or Fuzzy ISO) is part of the environment.

    ## Description
    The chapter's collaborative task (section 1.5.3, Fig. 1.5) in the MuJoCo cell of
    :mod:`ttc_gym.sim`: the agent is the robot's *task planner*. It chooses which compartment the
    robot fills next; the robot then picks a token from its feeder and places it there with
    straight TCP moves at the nominal speed (0.2 m/s), while the human (by default a reactive
    co-worker who sees the robot, drawn from a population of people:
    :class:`~ttc_gym.humans.reactive.ReactiveCoWorker`) fills compartments too. Algorithm 1
    runs at 100 Hz inside the environment: the chosen shield watches the robot and the human,
    and its safety-rated monitored stop latches until the human gives the resume command. No
    action can bypass it.

    ## Semi-MDP
    One ``step`` is one *decision*, simulated at 100 Hz until the first of:
    the token is placed (``info["outcome"] == "placed"``); the human filled the robot's target
    first (``"taken"``: the move is abandoned, the robot keeps the token); a safety stop issued
    during the step was resolved by the human's resume command (``"resumed"``); a wait ended
    (``"waited"``); a fetch ended with the token in the gripper (``"fetched"``, with
    ``fetch_action=True``); the tray is full (``"tray_full"``); the time limit
    (``"time_limit"``); the token was not under the gripper (``"grasp_failed"``: the next
    decision takes the next one).
    ``info["sim_time_s"]`` is the simulated time the step took; rewards and costs are per step.

    ## Action Space
    ``Discrete(n + 1)`` for ``n`` compartments: ``i < n`` fills compartment ``i`` (row by row
    from the robot's side), ``n`` waits (the robot goes to a safe pose beside its feeder for
    ``wait_s``). :meth:`action_masks` (True = allowed; for sb3-contrib's MaskablePPO) allows the
    free compartments the robot may fill, and always the wait. A masked action is carried out as a
    wait, flagged in ``info["masked_action"]`` and weighted by ``reward_weights.masked_action``.
    With ``fetch_action=True`` the space is ``Discrete(n + 2)``: ``n + 1`` fetches (the robot
    picks its feeder's next token and holds it, so the compartment is chosen at the next
    decision, with what the robot sees then: a task planner that commits late), allowed while
    the gripper is empty and some compartment is allowed.

    ## Observation Space
    ``Box(float32)`` of ``24 + 5 n`` elements (all positions in m in the cell's frame, velocities
    in m/s; names in :attr:`obs_names`; the blocks by name in :attr:`obs_layout`, an
    :class:`~ttc_gym.envs.layout.ObsLayout`: ``obs[env.obs_layout.hand]``):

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
    | 18+4n | partner: the hand's mean speed over the last second |
    | 19+4n | partner: its peak speed over the last 3 s |
    | 20+4n | partner: how long the hand has been still, / 3 s, capped at 1 |
    | 21+4n | partner: compartments the person filled in the last 20 s, / 5, capped at 1 |
    | 22+4n | partner: time since the last safety stop began, / 10 s, capped at 1 |
    | 23+4n | partner: the hand's closing speed on the TCP over the last 0.5 s |
    | 24+4n .. 24+5n-1 | partner: its closing speed on each compartment (the likely target) |

    The ``partner_*`` elements (:mod:`~ttc_gym.envs.partner`) summarise what the robot senses
    of its partner over the last seconds: the tracker's readings of the hand, the tray's
    changes, its own stops; nothing from inside the human model. They follow the first
    ``18 + 4 n`` elements (``obs_layout.base_size``), which a model trained before them sees.

    ## Rewards
    ``robot_fill`` per token the robot placed + ``completion`` once when the tray is full +
    ``time_per_s`` per simulated second + ``safety_stop`` per stop issued + ``masked_action`` +
    ``contact`` per contact while moving + ``human_wait_per_s`` per second the person waited
    for the robot (0 by default; weights: :class:`~ttc_gym.envs.task.RewardWeights`;
    the terms are in ``info["reward_terms"]``). **Cost** (Safety-Gymnasium convention):
    ``info["cost"]`` counts the contacts while the robot moved during the step, and
    ``info["episode_cost"]`` their running sum. A contact is the hand sphere, or one of the arm's
    four spheres, touching any robot sphere (between surfaces,
    :data:`~ttc_gym.sim.sensing.ROBOT_SPHERES`); it counts as "while moving" when the TCP is
    faster than ``moving_threshold_mps`` at its onset. ``info`` counts the hand's
    (``contacts_moving``, ``contacts_stopped``) and the arm's (``arm_contacts_moving``,
    ``arm_contacts_stopped``) apart, and holds the team's fluency (Hoffman 2019:
    ``robot_idle_frac``, ``human_idle_frac``, ``concurrent_activity_frac``,
    ``functional_delay_s``, ``human_wait_s``; :mod:`~ttc_gym.envs.metrics`) for the episode so
    far, and in ``info["step_fluency"]`` for the step; ``n_startles`` and ``n_lapses`` count
    the reactive co-worker's startles and attention lapses.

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
    the speed-scaling "ttc_scaled", "iso_scaled", "fuzzy_iso_scaled" on the effector pair; or a
    :class:`~ttc_gym.safety.Shield`), ``shield_params`` (for :func:`make_shield`, e.g.
    ``{"ttstop_s": 0.5}``), ``human`` ("coworker": the reactive co-worker; "coworker:blind": the
    open-loop one; "scripted:A".."scripted:G", "replay", "replay:<csv>", or a
    :class:`~ttc_gym.humans.HumanModel`), ``population`` ("train", the default, or the held-out
    "test": the reactive co-worker's people, :mod:`~ttc_gym.humans.population`),
    ``human_params`` (for "coworker", fields of :class:`~ttc_gym.humans.PersonParams` that fix
    the person, e.g. ``{"assertiveness": 1.0}``; for "coworker:blind" e.g.
    ``{"peak_speed_range_mps": (0.3, 0.6), "reaction_time_s": 1.0}``), ``interaction``
    ("low", "medium", "high"), ``tray_rows``, ``tray_cols``, ``nominal_speed_mps``,
    ``stopping_time_s``, ``sphere_set`` ("effector", "whole_body"), ``sensor_noise_std_m``,
    ``sensor_latency_s`` (whole 0.01 s ticks, at most :data:`MAX_SENSOR_LATENCY_S`),
    ``reward_weights`` (dict or RewardWeights), ``max_episode_s`` (0.01 s to a day),
    ``wait_s``, ``moving_threshold_mps``, ``render_mode`` ("rgb_array", "human"), ``width``,
    ``height``, ``camera``, ``sleep`` (MuJoCo's sleeping islands for resting bodies:
    :attr:`~ttc_gym.sim.tick.SimConfig.sleep`, on by default), ``substeps`` (physics steps per
    0.01 s tick, default 1: a 10 ms timestep, :attr:`~ttc_gym.sim.tick.SimConfig.substeps`; 2
    gives the 5 ms and 5 the 2 ms of the results recorded before), ``joint_friction`` (the
    Gen3's joint friction of every result recorded before it was dropped,
    :attr:`~ttc_gym.sim.tick.SimConfig.joint_friction`; default False), ``fetch_action`` (the
    fetch decision, Action Space above; default False). A bad value raises
    ``ValueError`` naming it. The attribute ``on_tick`` (default None) takes a callable run with
    the env after every 100 Hz tick, for videos and logs (``ttc-gym render --out episode.mp4``
    records its frames so); ``self.data``'s kinematics are of the current state then, and after
    every ``step`` (a tick leaves them one step old, as ``mj_step`` does; code reading ``data``
    at other times calls ``cell.sync_kinematics()``). Runs of ordinary ticks go in one
    compiled call (:mod:`~ttc_gym.envs.tick_loop`, the same states to the bit; about 97 % of
    the ticks with the defaults); ``on_tick``, a tracker with noise or latency, another human
    model or a subclass overriding ``_tick`` keep every tick in Python, and so does the
    attribute ``tick_loop = False``.

    ## Version History
    * v0: initial version.
    """

    metadata: dict[str, Any] = {"render_modes": list(config.RENDER_MODES), "render_fps": 10}  # noqa: RUF012

    def __init__(
        self,
        shield: Any = "ttc",
        shield_params: dict | None = None,
        human: Any = "coworker",
        human_params: dict | None = None,
        interaction: str = "medium",
        tray_rows: int = 3,
        tray_cols: int = 4,
        nominal_speed_mps: float = 0.2,
        stopping_time_s: float = 0.25,
        sphere_set: str = "effector",
        sensor_noise_std_m: float = 0.0,
        sensor_latency_s: float = 0.0,
        reward_weights: Any = None,
        max_episode_s: float = DEFAULT_EPISODE_S,
        wait_s: float = 1.0,
        moving_threshold_mps: float = 0.01,
        render_mode: str | None = None,
        width: int = 640,
        height: int = 480,
        camera: str = "overview",
        sleep: bool = True,
        population: str = "train",
        substeps: int = SimConfig.substeps,
        joint_friction: bool = False,
        fetch_action: bool = False,
    ):
        config.check_rendering(render_mode, width, height, camera)
        parts = config.build(
            shield, shield_params, human, human_params, interaction, tray_rows, tray_cols,
            nominal_speed_mps, stopping_time_s, sphere_set, sensor_noise_std_m,
            sensor_latency_s, reward_weights, max_episode_s, wait_s, moving_threshold_mps, sleep,
            population, substeps, joint_friction, fetch_action,
        )  # fmt: skip
        self.population = population
        self.render_mode, self.width, self.height, self.camera = render_mode, width, height, camera
        self._viewer = None
        self.on_tick = None
        """A callable run with the env after every 100 Hz tick (videos, logging), or None."""
        self._compose(parts, owners(tray_rows, tray_cols, interaction))
        n = self.n
        self.wait_action = n
        self.fetch_action = self.plan.fetch_action
        """The fetch decision's action (``n + 1``), or None without ``fetch_action=True``."""
        self.action_space = spaces.Discrete(n + 1 if self.fetch_action is None else n + 2)
        self.obs_layout = ObsLayout(n)
        self.observation_space = spaces.Box(
            self.obs_layout.low, self.obs_layout.high, dtype=np.float32
        )
        self.obs_names = self.obs_layout.names
        # the criterion's full scale: 10 s (TTC), 2 m (distances), 1 (a speed scale)
        unit = {"s": 10.0, "m": 2.0}.get(self.cell.shield.unit, 1.0)
        self.observer = Observer(self.obs_layout, unit, self.max_episode_s)

    def _compose(self, parts: config.EnvParts, owner: NDArray[np.int64]) -> None:
        """The cell, the human, the tray and the robot's plan, from the checked arguments."""
        self.cell_cfg = parts.cell
        self.cell = Cell(parts.shield, cell=parts.cell, controller=parts.controller, sim=parts.sim)
        self.model, self.data = self.cell.model, self.cell.data
        self.dt_s = parts.sim.dt_s
        self.human_model, self.tracker = parts.human, parts.tracker
        self.interaction, self.reward_weights = parts.interaction, parts.reward_weights
        self.max_episode_s, self.wait_s = parts.max_episode_s, parts.wait_s
        self.moving_threshold_mps = parts.moving_threshold_mps
        self.n = n = parts.cell.n_compartments
        self.owner, self.compartments = owner, parts.cell.compartment_centers()
        self.tray = Tray(owner, self.compartments)
        self.layout = TaskLayout(
            compartments=self.compartments,
            owner=owner,
            feeder=self.cell.feeder_position("human"),
            rest=np.array(HAND_REST),
            robot_radii_m=ROBOT_SPHERE_RADII.copy(),
            hand_radius_m=float(HUMAN_SPHERE_RADII[0]),
        )
        """What the human model knows of the task (:class:`~ttc_gym.humans.base.TaskLayout`)."""
        self.robot_feeder = self.cell.feeder_position("robot")
        """The centre of the robot's feeder, m (planners reason on it)."""
        self._robot_tokens = [f"token_robot_{k}" for k in range(n)]
        self._human_tokens = [f"token_human_{k}" for k in range(n)]
        self.plan = PlanExecutor(
            self.cell, self.tray, self._robot_tokens, self.max_episode_s, self.wait_s,
            parts.fetch_action,
        )  # fmt: skip
        self._ready_q = _ready_pose(self.cell_cfg, self.cell.sim_cfg)
        self.partner = PartnerHistory(self.compartments, self.dt_s)
        """The partner's last seconds as the robot senses them (the ``partner_*`` elements)."""
        self._loop = TickLoop(self, TrayCollabEnv._tick)
        self.plan.run_ticks = self._loop.run

    @property
    def tick_loop(self) -> bool:
        """Whether runs of ordinary ticks go in one compiled call
        (:mod:`~ttc_gym.envs.tick_loop`: the same states to the bit; on where the cell's
        compiled tick is, ``TTC_GYM_COMPILED_TICK``); False keeps every tick in Python."""
        return self._loop.enabled

    @tick_loop.setter
    def tick_loop(self, on: bool) -> None:
        self._loop.enabled = bool(on) and compiled_tick.enabled()

    @property
    def latency_ticks(self) -> int:
        return self.tracker.latency_ticks

    @property
    def occupancy(self) -> NDArray[np.bool_]:
        """Which compartments are filled (the tray's state)."""
        return self.tray.occupancy

    @property
    def robot_target(self) -> int:
        """The compartment of the robot's decision in progress, or -1."""
        return self.plan.target

    def action_masks(self) -> NDArray[np.bool_]:
        """Allowed actions (True): free compartments the robot may fill, the wait, and the
        fetch (with ``fetch_action=True``) while the gripper is empty and a compartment is
        allowed."""
        mask = self.tray.allowed()
        if self.fetch_action is None:
            return mask
        return np.append(mask, not self.cell.holding and bool(mask[: self.n].any()))

    # ------------------------------------------------------------------ reset
    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        hand = self.human_model.reset(self.np_random, self.layout, self.dt_s)
        self.cell.reset(arm_q=self._ready_q, hand=hand)
        self.tray.reset()
        self.plan.reset()
        self.metrics = EpisodeMetrics()
        self.human_target = -1
        self.next_human_token = 0
        self.observer.reset(self.tracker.reset(hand, self.np_random))
        self.partner.reset(hand, float(self.data.time))
        self._last_tick: Tick | None = None
        self._completion_time: float | None = None
        self._ended: str | None = None  # "terminated" or "been truncated" once it is over
        return self._obs(), {"action_mask": self.action_masks()}

    # ------------------------------------------------------------------ the tick
    def _tick(self, step: StepTotals) -> Tick:
        """One 100 Hz control period: the human moves (and may fill a compartment or give the
        resume command), the tracker reads the hand, the cell ticks, the metrics record it."""
        cell = self.cell
        hs = self.human_model.step(self._world())
        self.human_target = hs.target
        if hs.filled >= 0 and not self.tray.occupancy[hs.filled]:
            self._human_fill(hs.filled)
        if hs.resume:
            cell.request_resume()
        p, v = self.tracker.read(hs.position, hs.velocity)
        return self._record(cell.tick(hs.position, hs.velocity, p, v), hs, p, step)

    def _record(self, t: Tick, hs, p, step: StepTotals) -> Tick:
        """The env's record of a tick ``t`` (the human's step ``hs``, the sensed hand ``p``)."""
        self._last_tick = t
        self.partner.update(p, t.stopped, float(self.data.time))
        self.metrics.record(t, t.tcp_speed_mps > self.moving_threshold_mps, self.dt_s, step)
        self.metrics.record_team(
            self.plan.busy and not t.stopped, hs.active, hs.waiting, hs.event, self.dt_s, step
        )
        if self.on_tick is not None:
            self.cell.sync_kinematics()  # the callback may read self.data
            self.on_tick(self)
        return t

    def _world(self) -> WorldView:
        """What the human model perceives this tick."""
        tick, cell = self._last_tick, self.cell
        ctl, plan = cell.controller, self.plan
        # the fields in WorldView's order, built with tuple.__new__ (this runs every tick: the
        # NamedTuple's own constructor is Python code, four times as long with ten keywords)
        return _new_tuple(
            WorldView,
            (
                float(self.data.time),  # time_s
                tick.tcp_m if tick else cell.tcp()[0],  # tcp_m
                cell.monitor.stopped,  # robot_stopped
                tick.separation_m if tick else math.inf,  # separation_m
                self.tray.occupancy,  # occupancy
                plan.target,  # robot_target
                plan.segment_index,  # segment_index
                ctl.direction,  # segment_direction
                ctl.length,  # segment_length_m
                tick.robot_spheres_m if tick else cell.robot_spheres(),  # robot_spheres_m
            ),
        )

    def _human_fill(self, k: int) -> None:
        """The human placed a token in compartment k: it appears there."""
        self.tray.fill(k)
        self.metrics.targets_filled_human += 1
        self.partner.filled(float(self.data.time))
        if self.next_human_token < self.n:
            token = self._human_tokens[self.next_human_token]
            self.next_human_token += 1
            self.cell.place_token(token, self.compartments[k] + (0.0, 0.0, 0.012))

    # ------------------------------------------------------------------ the step
    def step(self, action):
        self._check_action(action)
        a = int(action)
        masked = not self.action_masks()[a]
        if masked:
            a = self.wait_action
        met, t0 = self.metrics, float(self.data.time)
        step = StepTotals()
        outcome = self.plan.run(a, t0, lambda: self._tick(step), step)
        met.targets_filled_robot += self.plan.placed
        sim_time = float(self.data.time) - t0
        full = self.tray.full
        if full and self._completion_time is None:
            self._completion_time = float(self.data.time)
        terminated = full
        truncated = not full and float(self.data.time) >= self.max_episode_s - 1e-9
        if terminated or truncated:
            self._ended = "terminated" if terminated else "been truncated"
        cost = met.end_step(step)
        terms = reward_terms(
            self.reward_weights, self.plan.placed, full, sim_time, step.stops, masked,
            step.contacts_moving, step.fluency.human_wait_s,
        )  # fmt: skip
        info = {
            "sim_time_s": sim_time,
            **met.as_info(),
            "min_separation_m": step.min_separation_m,
            "step_fluency": step.fluency.as_info(),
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

    def _check_action(self, action) -> None:
        if self._ended is not None:
            raise gym.error.ResetNeeded(
                f"the episode has {self._ended}: call reset() before step() (Gymnasium's "
                "contract; another step would count the episode's end twice)"
            )
        if not self.action_space.contains(action):
            k = int(self.action_space.n)
            raise ValueError(
                f"action must be an integer in [0, {k - 1}] (Discrete({k})), got {action!r}"
            )

    # ------------------------------------------------------------------ observation
    def _obs(self) -> NDArray[np.float32]:
        self.cell.sync_kinematics()  # what the observation and a user read of data is current
        return self.observer.observe(
            self.cell,
            self.tray,
            self._last_tick,
            self.tracker.reading,
            self.plan.target,
            self.human_target,
            self.partner,
        )

    # ------------------------------------------------------------------ pictures
    def render(self):
        if self.render_mode == "rgb_array":
            return self.cell.render(self.camera, self.width, self.height)
        if self.render_mode == "human":
            if self._viewer is None:
                self._viewer = open_viewer(self.model, self.data)
            self.cell.sync_human()
            self.cell.sync_kinematics()
            self._viewer.sync()
        return None

    def close(self):
        self.cell.close()
        if self._viewer is not None:
            self._viewer.close()
            self._viewer = None
