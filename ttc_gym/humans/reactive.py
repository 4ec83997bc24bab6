"""A co-worker who sees the robot: avoids it, keeps a comfort distance, yields or insists, is
sometimes startled and sometimes inattentive, and is drawn from a population of people.

The task is the open-loop co-worker's (:mod:`~ttc_gym.humans.coworker`): reach to the feeder,
pick, reach to a free compartment, place, return to rest, pause. What the person does with what
it sees of the robot (:class:`~ttc_gym.humans.base.WorldView`: the robot's spheres, the lamp,
the robot's straight segment) is, behaviour by behaviour (parameters: :class:`PersonParams`,
their sources and ranges: :mod:`~ttc_gym.humans.population`):

1. **Avoidance.** Every reach is planned around the robot's spheres, where they are and where
   they will be 0.3 s on at their seen velocity (:func:`~ttc_gym.humans.paths.plan_detour`:
   straight, over, or around, keeping ``margin_m``). Every ``correction_latency_s`` the person
   looks again (online corrections of a reach start 100-200 ms after a change is seen); a path
   the robot has moved into is given up: the hand slows to a stop and plans again, or waits
   where it is while no path is free.
2. **Comfort distance** (Neggers et al. 2022: comfort falls as a robot comes closer and moves
   faster). While a *moving* robot's surface is within ``comfort_m + comfort_speed_s * v_robot``
   of the hand and the hand moves toward it, the hand slows in proportion, and pauses inside
   40 % of that distance.
3. **Contention.** The person reads the robot's target from its motion (the compartment ahead
   of the TCP on its segment). Heading for the same one, it insists with its
   ``assertiveness``, else it yields and chooses another; a new choice avoids the robot's
   compartment unless it insists.
4. **Startle** (Kirschner et al. 2022; Hattori et al. 2014). A robot part approaching the hand
   within 0.25 m triggers, once per encounter and with ``startle_probability`` scaled by the
   approach speed (full at 0.25 m/s), an involuntary withdrawal: after ``startle_latency_s``, a
   ``startle_distance_m`` throw away from the robot part (25 % random direction) with peak speed
   ``startle_peak_speed_mps`` (peak acceleration 5.77 D / T^2, 20-40 m/s^2). It breaks the
   constant velocity TTC assumes, on purpose.
5. **Attention lapses.** With ``lapse_probability`` a reach ignores the robot: a straight
   path, no slowing, no yielding (the hazard a shield exists for), until a safety stop or a
   startle interrupts it (the person is attentive again when the reach starts over).
6. **After a stop**: once per stop, a hand nearer the robot than the resume policy's
   ``withdraw_m`` withdraws to it (0.1 m further for each other stop of the last 10 s, up to
   0.5 m: stopped again and again, a person backs off); the person goes on with its work around
   the stopped robot and gives the resume command once its hand has been ``withdraw_m`` away
   for ``reaction_time_s`` and its work beside the robot is done: while the point it works at
   next (the compartment or the feeder it reaches for, or where it picks or places) lies nearer
   the robot than its hand was when the lamp lit, the robot resumed would stop again on the
   way there, so the person works there first (unless the stopped robot takes that point or
   no path is free: then only the robot moving on frees it). Kept waiting beside the stopped
   robot within ``withdraw_m``, the hand withdraws again, to where it can give the command.
   For ``caution_s`` after a stop its comfort distance is ``caution_gain`` times larger.
   (Algorithm 1 of the chapter resumes on the person's explicit command; when a person gives
   it is ours: without the last two rules, a hand that reached in again right after resuming
   kept a parked robot stopping under ISO, up to 143 stops in an episode, and a hand waiting
   at the feeder 0.19 m from a stopped robot never resumed it.)
7. **A compartment filled meanwhile.** At every look the person also sees the tray: a
   compartment its reach (or its place) is for that the robot has filled meanwhile is given
   up for another, the token still in hand (online corrections of a reach to a target that
   changes start 100-200 ms after the change is seen, the ``correction_latency_s`` of every
   look). Without it, a person who insisted on a compartment the robot filled first went on
   reaching for it (1.8 s per episode on the first 100 test people beside nearest-first under
   TTC, 0.13 s with it: a look's latency), and, where the robot worked beside that
   compartment, reached, stopped it, withdrew and resumed it in a loop: 200 stops in one Fuzzy
   ISO episode.
8. **Effort** (off by default): with ``effort_per_m`` > 0 the person prefers the free
   compartments its hand reaches with a shorter path, each with the weight
   ``exp(-effort_per_m * (L - L_min))`` (:func:`choice_weights`; sources in
   :class:`~ttc_gym.humans.population.PersonParams`); at 0 it chooses uniformly.
9. **A population**: every parameter is drawn per episode from a
   :class:`~ttc_gym.humans.population.Population` (``"train"`` or the held-out ``"test"``),
   by the env's seed; ``fixed`` fixes some (or all) of them.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from ttc_gym.humans.base import (
    OWNER_EITHER,
    OWNER_ROBOT,
    HumanModel,
    HumanStep,
    ResumePolicy,
    WorldView,
    _ResumeClock,
)
from ttc_gym.humans.coworker import HOVER_M
from ttc_gym.humans.paths import (
    PathFollower,
    clearance,
    compiled,
    plan_detour,
    point_clearance,
)
from ttc_gym.humans.population import PersonParams, Population, check_person, check_population

__all__ = ["ReactiveCoWorker", "choice_weights"]

LOOKAHEAD_S = 0.3  # the robot's spheres are avoided where they are and this far ahead, s
STARTLE_RANGE_M = 0.25  # a robot part approaching within this (surfaces) may startle, m
STARTLE_FULL_MPS = 0.25  # approach speed at which the startle chance is the person's full one
RAMP_S = 0.1  # the speed factor changes by at most 1 in this time, s
MOVING_MPS = 0.02  # a robot sphere faster than this is moving
PAUSE_FRACTION = 0.4  # inside this fraction of the comfort distance the hand pauses
PATIENCE_S = 2.0  # kept waiting this long for a compartment, the person chooses another
STOPS_WINDOW_S = 10.0  # stops this recent make the person back off further...
BACK_OFF_M = 0.1  # ...by this much per earlier stop (up to 0.5 m from the robot)
GOAL_GAP_M = 0.01  # a compartment or the feeder is free when the hand there keeps this gap, m


def choice_weights(path_m: NDArray, free: NDArray, effort_per_m: float) -> NDArray:
    """The chance of choosing each compartment: ``exp(-effort_per_m * (L - L_min))`` over the
    ``free`` ones (``L`` their ``path_m``, ``L_min`` the shortest free one's), normalised; 0
    elsewhere. ``effort_per_m`` 0 is uniform over the free ones."""
    free = np.asarray(free, dtype=bool)
    path = np.asarray(path_m, dtype=np.float64)
    w = np.zeros(path.shape)
    if free.any():
        w[free] = np.exp(-effort_per_m * (path[free] - path[free].min()))
        w /= w.sum()
    return w


def _reach(goal: NDArray, kind: str) -> tuple:
    """A reach of the plan: ("reach", goal, kind, state), ``state`` what is drawn once for it."""
    return ("reach", goal, kind, {})


class ReactiveCoWorker(HumanModel):
    """The reactive co-worker (module docstring).

    Args:
        population: ``"train"``, ``"test"`` or a :class:`Population`.
        fixed: :class:`PersonParams` fields to fix (the others are drawn).
        steal_probability: chance, per choice, of going for the robot's current target when it
            is shared (the interaction level's; such a choice insists).
        noise_std_mps, noise_leak_per_s: the hand's velocity noise, as the open-loop co-worker.
        dwell_s: time to pick or place a token, s.
        resume: the resume policy (its ``reaction_time_s`` is the person's).
    """

    fills_compartments = True

    def __init__(
        self,
        population: str | Population = "train",
        fixed: dict | None = None,
        steal_probability: float = 0.0,
        noise_std_mps: float = 0.1,
        noise_leak_per_s: float = 5.0,
        dwell_s: float = 0.3,
        resume: ResumePolicy | None = None,
    ):
        super().__init__(resume)
        self.population = check_population(population)
        self.fixed = check_person(dict(fixed or {}))
        if not 0.0 <= steal_probability <= 1.0:
            raise ValueError(f"steal_probability must be in [0, 1], got {steal_probability!r}")
        self.steal_probability = steal_probability
        self.noise_std_mps, self.noise_leak_per_s, self.dwell_s = (
            noise_std_mps,
            noise_leak_per_s,
            dwell_s,
        )

    # ------------------------------------------------------------------ episode
    def _reset(self) -> NDArray[np.float64]:
        self.person: PersonParams = self.population.draw(self.rng, self.fixed)
        p = self.person
        self._compartments_xy = np.ascontiguousarray(self.layout.compartments[:, :2], dtype=float)
        self._resume = _ResumeClock(ResumePolicy(self.resume_policy.withdraw_m, p.reaction_time_s))
        self.pos = self.layout.rest.astype(np.float64).tolist()
        self.offset = [0.0, 0.0, 0.0]
        self._noise, self._noise_k = [], 0
        self._noise_array = np.zeros((0, 3))  # the block as drawn (the env's compiled ticks)
        self.target = -1
        self.plan: list[tuple] = []  # _reach(...) | ("hold", seconds, event)
        self.follower: PathFollower | None = None
        self.factor, self.factor_goal = 0.0, 1.0
        self.blocked = False  # the reach's path is given up: slow down, then plan again
        self.lapse = False
        self._event = ""
        self.hold_t = 0.0
        self.next_look = 0.0
        self.seen: NDArray | None = None  # robot sphere centres at the last look
        self.seen_t = 0.0
        self.obstacles = (np.zeros((0, 3)), np.zeros(0))  # the spheres, with comfort bubbles
        self.bodies = self.obstacles  # the same spheres, bare
        self.path_clear = math.inf  # the clearance the reach's path was planned with, m
        self.robot_speed = 0.0
        self.encounter = False
        self.startle: PathFollower | None = None
        self.startle_at = math.inf
        self.startle_dir = np.zeros(3)
        self.caution_until = -math.inf
        self.contended: tuple[int, int] | None = None  # (compartment, robot segment) decided
        self.slowed = False
        self.waited_s = 0.0  # kept waiting (no free path) for the reach at the plan's head
        self.looks, self.failed_look = 0, -1  # looks so far; the look of the last failed plan
        self.stop_times: list[float] = []  # when the recent safety stops began, s
        self.was_stopped = False
        self.lamp = False  # the stop lamp at the last tick
        self.stop_gap = 0.0  # the hand's gap to the robot when the lamp last lit, m
        self.counts = {"startles": 0, "lapses": 0, "yields": 0, "replans": 0, "retargets": 0}
        self._hold(self.rng.uniform(0.2, 0.8) * p.pause_s, "choose")
        return np.array(self.pos)

    def _hold(self, seconds: float, event: str) -> None:
        self.plan = [("hold", seconds, event)]
        self.hold_t = 0.0

    def _pause_s(self) -> float:
        return self.rng.uniform(0.4, 1.6) * self.person.pause_s

    # ------------------------------------------------------------------ perception
    def _look(self, world: WorldView) -> None:
        """Look at the robot: its spheres, their velocities (from the last look), the nearest
        part; may start a startle, a withdrawal, a yield, or give up a blocked path."""
        self.looks += 1
        # 7. the tray: the compartment this reach (or this place) is for was filled meanwhile
        kind = self.plan[0][2] if self.plan[0][0] == "reach" else ""
        if kind == "compartment" and self.target >= 0 and world.occupancy[self.target]:
            self.counts["retargets"] += 1
            self._choose(world, avoid=self.target, from_reach=True)
        c = world.robot_spheres_m
        if c is None or len(self.layout.robot_radii_m) == 0:
            return
        c = np.array(c, dtype=np.float64)  # a copy: the velocities at the next look need it
        t = world.time_s
        fresh = self.seen is not None and t > self.seen_t
        p = self.person
        hand = np.array(self._hand())
        (
            both, bubble, bare, self.robot_speed, comfort, i, gap, ax, ay, az, closing
        ) = compiled().look_at_spheres(
            c, self.seen if fresh else c, t - self.seen_t if fresh else 0.0,
            self.layout.robot_radii_m, hand, self.layout.hand_radius_m,
            p.comfort_m, p.comfort_speed_s, p.caution_gain if t < self.caution_until else 1.0,
            MOVING_MPS, PAUSE_FRACTION, LOOKAHEAD_S,
        )  # fmt: skip
        self.seen, self.seen_t = c, t
        # a moving part is avoided by its pause distance (40 % of the comfort distance) more,
        # where it is and where it will be 0.3 s on
        self.obstacles, self.bodies = (both, bubble), (both, bare)
        away = np.array([ax, ay, az])
        # 4. startle: once per encounter of an approaching robot part
        if gap > 1.5 * STARTLE_RANGE_M:
            self.encounter = False
        elif gap < STARTLE_RANGE_M and closing > MOVING_MPS and not self.encounter:
            self.encounter = True
            chance = p.startle_probability * min(1.0, closing / STARTLE_FULL_MPS)
            if self.startle is None and self.rng.random() < chance:
                d = away + 0.25 * self.rng.normal(size=3)
                self.startle_dir = d / max(float(np.linalg.norm(d)), 1e-9)
                self.startle_at = t + p.startle_latency_s
        # 6. after a stop: withdraw (unless already withdrawing), then wait for the robot
        kind = self.plan[0][2] if self.plan[0][0] == "reach" else ""
        if world.robot_stopped:
            new_stop = not self.was_stopped
            if new_stop:  # the stops of the last STOPS_WINDOW_S count
                self.stop_times = [s for s in self.stop_times if t - s < STOPS_WINDOW_S] + [t]
            self.was_stopped = True
            self.caution_until = t + p.caution_s
            # stopped again and again, the person backs off further each time
            withdraw = min(
                self.resume_policy.withdraw_m + BACK_OFF_M * (len(self.stop_times) - 1), 0.5
            )
            # once per stop: a hand near the robot withdraws, then the person goes on with its
            # work around the stopped robot (which is safe to work beside); kept waiting beside
            # it (its compartment taken by the robot, or no path), the hand withdraws again, to
            # where the person can give the resume command
            waits = self.waited_s > 0.0 and world.separation_m < self.resume_policy.withdraw_m
            if ((new_stop and world.separation_m < withdraw) or waits) and kind != "withdraw":
                goal = hand + away * (withdraw + 0.03 - max(gap, 0.0))
                goal[2] = min(max(goal[2], 0.06), 0.6)
                self._interrupt()
                self.plan.insert(0, _reach(goal, "withdraw"))
                self.blocked, self.lapse = False, False
                return
        else:
            self.was_stopped = False
        if self.lapse or kind == "withdraw":
            self.slowed = False
            return
        # 2. give way: a robot part coming at the hand inside 60 % of the comfort distance
        if closing > MOVING_MPS and gap < 0.6 * comfort:
            goal = hand + away * (comfort - gap)
            goal[2] = min(max(goal[2], 0.06), 0.6)
            self._interrupt()
            self.plan.insert(0, _reach(goal, "withdraw"))
            self.blocked = False
            return
        if not kind:
            self.slowed = False
            return
        # 3. contention: the robot heads for this compartment
        fresh = self.contended is None or self.contended[0] != self.target
        if kind == "compartment" and fresh and self._robot_heading(world) == self.target:
            self.contended = (self.target, world.segment_index)
            if self.rng.random() >= p.assertiveness:  # yield: choose again from here
                self.counts["yields"] += 1
                self._choose(world, avoid=self.target, from_reach=True)
                return
        # 1. avoidance: give up a path the robot moved into (by more than the clearance the
        # path was planned with: one that leaves a hand near the robot stays taken)
        rem = None if self.follower is None else self.follower.remaining  # the path ahead
        if rem is not None and not self.blocked:
            need = min(self.layout.hand_radius_m + 0.5 * p.margin_m, self.path_clear - 0.005)
            if clearance(rem, *self.obstacles) < need:
                self.blocked = True
        # 2. comfort: slow while a moving robot is within the comfort distance, approaching it
        near = self.robot_speed > MOVING_MPS and gap < comfort  # cheap tests first
        if near and rem is not None and self._heading_to(c[i], rem):
            pause = PAUSE_FRACTION * comfort
            self.factor_goal = min(max((gap - pause) / (comfort - pause), 0.0), 1.0)
        else:
            self.factor_goal = 1.0
        self.slowed = self.factor_goal < 1.0

    @staticmethod
    def _heading_to(centre: NDArray, rem: NDArray) -> bool:
        """Whether the hand's path ahead (``rem``, from the hand on) closes in on ``centre``."""
        if len(rem) < 2:
            return False
        (ax, ay, az), (bx, by, bz) = rem[0].tolist(), rem[1].tolist()
        cx, cy, cz = centre.tolist()
        dx, dy, dz, ex, ey, ez = bx - ax, by - ay, bz - az, cx - ax, cy - ay, cz - az
        return (dx * ex + dy * ey) + dz * ez > 0.0  # added as the env's compiled look adds it

    def _interrupt(self) -> None:
        """The hand is about to be moved off its course (a withdrawal, a startle): a reach will
        start again from where it ends up; a pick or a place goes back to its point first."""
        head = self.plan[0]
        if head[0] == "reach":
            self.follower = None
            head[3]["lapse"] = False  # a stop or a startle brings the person's attention back
        elif head[2] in ("picked", "place"):
            back = "feeder" if head[2] == "picked" else "compartment"
            self.plan.insert(0, _reach(np.array(self.pos), back))
            self.hold_t = 0.0

    def _robot_heading(self, world: WorldView) -> int:
        """The compartment the robot's motion points at: the nearest one ahead of the TCP
        within 5 cm of its segment's line (or under it, on a vertical segment); -1 if none
        (:func:`~ttc_gym.humans.kernels.robot_heading`)."""
        u, tcp = world.segment_direction, world.tcp_m
        return compiled().robot_heading(
            float(u[0]), float(u[1]), float(tcp[0]), float(tcp[1]),
            self._compartments_xy, float(world.segment_length_m),
        )  # fmt: skip

    # ------------------------------------------------------------------ choosing
    def _path_m(self, from_reach: bool) -> NDArray:
        """The hand's path through each compartment to rest, m: from the feeder, or (choosing
        again with a token in hand) from where the hand is."""
        lay = self.layout
        above = lay.compartments + (0.0, 0.0, HOVER_M)
        start = np.asarray(self.pos) if from_reach else lay.feeder + (0.0, 0.0, HOVER_M)
        return np.linalg.norm(above - start, axis=1) + np.linalg.norm(above - lay.rest, axis=1)

    def _choose(self, world: WorldView, avoid: int = -1, from_reach: bool = False) -> None:
        lay = self.layout
        free = ~world.occupancy
        mine = free & (lay.owner != OWNER_ROBOT)
        if avoid >= 0:
            mine[avoid] = False
        rt, insist = world.robot_target, False
        if (
            rt >= 0
            and free[rt]
            and lay.owner[rt] == OWNER_EITHER
            and self.steal_probability > 0
            and self.rng.random() < self.steal_probability
        ):
            k, insist = rt, True
        else:
            heading = self._robot_heading(world) if avoid < 0 else -1
            contested = heading >= 0 and mine[heading] and mine.sum() > 1
            if contested and self.rng.random() >= self.person.assertiveness:
                mine[heading] = False
            if not mine.any():
                self.target = -1
                self.follower = None
                if from_reach:  # nothing else to fill: back to rest, then choose again
                    self.plan = [
                        _reach(lay.rest.copy(), "rest"),
                        ("hold", self._pause_s(), "choose"),
                    ]
                else:
                    self._hold(self._pause_s(), "choose")
                return
            effort = self.person.effort_per_m
            if effort > 0:  # 8. the shorter reaches first
                w = choice_weights(self._path_m(from_reach), mine, effort)
                k = int(self.rng.choice(lay.n, p=w))
            else:  # uniformly (the generator's draws as in every result recorded before)
                k = int(self.rng.choice(np.flatnonzero(mine)))
        self.target = k
        self.contended = (k, world.segment_index) if insist else None
        above = lay.compartments[k] + (0.0, 0.0, HOVER_M)
        tail = [
            _reach(above, "compartment"),
            ("hold", self.dwell_s, "place"),
            _reach(lay.rest.copy(), "rest"),
            ("hold", self._pause_s(), "choose"),
        ]
        if from_reach:  # holding a token already: straight to the new compartment
            self.plan = tail
        else:
            feeder = lay.feeder + (0.0, 0.0, HOVER_M)
            self.plan = [_reach(feeder, "feeder"), ("hold", self.dwell_s, "picked"), *tail]
        self.follower = None
        self.hold_t = 0.0

    # ------------------------------------------------------------------ the tick
    def _start_reach(self, item: tuple) -> bool:
        """Plan the reach ``item`` (the plan's head) from where the hand is; False while no path
        is free (the person waits). Whether the reach ignores the robot is drawn once per reach,
        when it first starts."""
        p, start = self.person, np.array(self.pos)
        _, goal, kind, state = item
        if "lapse" not in state:
            state["lapse"] = kind != "withdraw" and self.rng.random() < p.lapse_probability
            if state["lapse"]:
                self.counts["lapses"] += 1
                self._event = "lapse"
        self.lapse = state["lapse"]
        centres, radii = self.obstacles
        hand_r = self.layout.hand_radius_m
        if self.lapse or kind == "withdraw" or len(centres) == 0:
            path = np.vstack((start, goal))
            self.path_clear = -math.inf
        else:
            # a compartment (or the feeder) the robot is at, or will be at, is taken: the hand
            # cannot place there without touching it, and waits
            if kind != "rest" and point_clearance(goal, *self.bodies) < hand_r + GOAL_GAP_M:
                return False
            path = plan_detour(start, goal, centres, radii, hand_r + p.margin_m)
            if path is None:
                return self._way_out(start)
            self.path_clear = clearance(path, centres, radii)
        self.follower = PathFollower(path, p.peak_speed_mps, self.dt_s)
        self.blocked = False
        return True

    def _way_out(self, start: NDArray) -> bool:
        """No free path from a hand against (or inside) the robot, after a lapse took it there:
        the hand first moves straight away from the nearest robot part, to the person's margin
        (else it would wait there, against a robot stopped because of it, for ever). False
        (wait) when the hand is not against the robot."""
        n = len(self.layout.robot_radii_m)  # the spheres where they are (not 0.3 s ahead)
        centres, radii = self.bodies[0][:n], self.bodies[1][:n]
        rel = start - centres
        dist = np.sqrt(np.einsum("md,md->m", rel, rel))
        gaps = dist - radii - self.layout.hand_radius_m
        i = int(np.argmin(gaps))
        if gaps[i] >= GOAL_GAP_M:
            return False
        away = rel[i] / max(float(dist[i]), 1e-9)
        goal = start + away * (self.person.margin_m + 0.02 - float(gaps[i]))
        goal[2] = min(max(goal[2], 0.06), 0.6)
        self.plan.insert(0, _reach(goal, "withdraw"))
        self.plan[0][3]["lapse"] = False
        self.lapse, self.path_clear = False, -math.inf
        self.follower = PathFollower(
            np.vstack((start, goal)), self.person.peak_speed_mps, self.dt_s
        )
        self.blocked = False
        return True

    def wants_resume(self, world: WorldView) -> bool:
        """The resume command (:class:`~ttc_gym.humans.base.ResumePolicy`), held back while the
        person's work of the moment lies beside the stopped robot (6.)."""
        if world.robot_stopped and self._work_beside_robot():
            self._resume.since = None  # the reaction time counts once the work there is done
            return False
        return self._resume(world)

    def _work_beside_robot(self) -> bool:
        """Whether the point the person works at next (the compartment or feeder its plan
        reaches for, or the hand itself while it picks or places) is nearer the robot than
        the hand was when the lamp last lit (resumed now, the robot would stop again), and the
        work there can be done: not while the person waits for a path, nor where the stopped
        robot takes the point (then only the robot moving on frees it)."""
        if self.waited_s > 0.0:
            return False
        point = None
        for item in self.plan:
            if item[0] == "reach":
                if item[2] in ("compartment", "feeder"):
                    point = item[1]
                elif item[2] == "withdraw":
                    continue
            elif item[2] in ("place", "picked"):
                point = np.array(self.pos)
            break
        if point is None:
            return False
        gap = point_clearance(point, *self.bodies) - self.layout.hand_radius_m
        return GOAL_GAP_M <= gap < self.stop_gap

    def perceive(self, world: WorldView) -> None:
        """The start of a tick: the lamp seen, and a look at the robot when one is due (every
        ``correction_latency_s``). Done twice in a tick, the second does nothing: a run of
        compiled ticks (:mod:`~ttc_gym.envs.tick_loop`) calls it before the tick it runs."""
        if world.robot_stopped and not self.lamp:
            self.stop_gap = world.separation_m
        self.lamp = world.robot_stopped
        t = world.time_s
        if t >= self.next_look - 1e-9:
            self._look(world)
            self.next_look = t + self.person.correction_latency_s

    def step(self, world: WorldView) -> HumanStep:
        dt, t = self.dt_s, world.time_s
        event, filled, waiting = "", -1, False
        self.perceive(world)
        vel = [0.0, 0.0, 0.0]
        item = self.plan[0]
        if self.startle is not None or t >= self.startle_at:
            if self.startle is None:  # 4. the throw begins
                self.startle_at = math.inf
                self._interrupt()
                goal = np.array(self.pos) + self.startle_dir * self.person.startle_distance_m
                goal[2] = max(goal[2], 0.06)
                self.startle = PathFollower(
                    np.vstack((self.pos, goal)), self.person.startle_peak_speed_mps, dt
                )
                self.counts["startles"] += 1
                event = "startle"
            self.pos, vel = self.startle.advance(1.0)
            if self.startle.done:
                self.startle, self.follower = None, None  # the reach starts again from here
            active = False
        elif item[0] == "reach":
            active = True
            if self.follower is None:
                self._event = ""
                # no free path: look again before trying again (not every tick)
                started = self.looks != self.failed_look and self._start_reach(item)
                event = event or self._event
                if not started:
                    self.failed_look = self.looks
                    waiting, active = True, False
                    self.waited_s += dt
                    if self.waited_s > PATIENCE_S and item[2] == "compartment":
                        self.waited_s = 0.0
                        self.counts["yields"] += 1
                        self._choose(world, avoid=self.target, from_reach=True)
                else:
                    self.waited_s = 0.0
                    item = self.plan[0]  # a way out may have gone ahead of the reach
            if self.follower is not None:
                if self.blocked:
                    goal = 0.0
                elif self.lapse or item[2] == "withdraw":
                    goal = 1.0
                else:
                    goal = self.factor_goal
                step = dt / RAMP_S
                self.factor += min(max(goal - self.factor, -step), step)
                if item[2] != "withdraw" and (self.blocked or self.slowed) and not self.lapse:
                    waiting = True
                if item[2] == "withdraw":
                    waiting = True
                if self.blocked and self.factor <= 0.05:  # stopped: plan again from here
                    self.follower = None
                    self.counts["replans"] += 1
                else:
                    self.pos, vel = self.follower.advance(self.factor)
                    if self.follower.done:
                        self.plan.pop(0)
                        self.follower = None
                        self.factor_goal, self.slowed = 1.0, False
                        if not self.plan:
                            self._choose(world)
        else:
            _, seconds, ev = item
            active = ev != "choose"
            self.hold_t += dt
            if self.hold_t >= seconds - 1e-9:
                self.plan.pop(0)
                self.hold_t = 0.0
                if ev == "place" and self.target >= 0 and world.occupancy[self.target]:
                    # 7. filled as the hand got there: another compartment, the token in hand
                    self.counts["retargets"] += 1
                    self._choose(world, avoid=self.target, from_reach=True)
                else:
                    if ev == "place":
                        filled, self.target = self.target, -1
                    if ev == "choose" or not self.plan:
                        self._choose(world)
                    elif ev == "picked" and self.target >= 0 and world.occupancy[self.target]:
                        self._choose(world, from_reach=True)
        n = self._noise_step()
        return HumanStep(
            np.array(self._hand()), np.array([vel[0] + n[0], vel[1] + n[1], vel[2] + n[2]]),
            filled, self.wants_resume(world),
            self.target, active, waiting, event,
        )  # fmt: skip

    def _hand(self) -> list[float]:
        """The hand: the planned position plus the integrated velocity noise, m."""
        p, o = self.pos, self.offset
        return [p[0] + o[0], p[1] + o[1], p[2] + o[2]]

    def _noise_step(self) -> list[float]:
        """This tick's velocity noise (m/s), drawn in blocks; its integral, which leaks back to
        the path, moves the hand (plain floats: this runs every tick)."""
        if self.noise_std_mps <= 0:
            return [0.0, 0.0, 0.0]
        if self._noise_k == len(self._noise):
            self._noise_array = self.rng.normal(0.0, self.noise_std_mps, (256, 3))
            self._noise = self._noise_array.tolist()
            self._noise_k = 0
        n = self._noise[self._noise_k]
        self._noise_k += 1
        o, leak, dt = self.offset, self.noise_leak_per_s, self.dt_s
        self.offset = [
            o[0] + (n[0] - leak * o[0]) * dt,
            o[1] + (n[1] - leak * o[1]) * dt,
            o[2] + (n[2] - leak * o[2]) * dt,
        ]
        return n
