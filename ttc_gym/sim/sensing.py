"""What the shield sees: robot and human sphere sets, positions and velocities, each tick.

The robot is covered by spheres fixed to its links (sites ``rsphere_<name>`` that
:func:`add_robot_spheres` adds to the model). Sphere 0, ``tcp``, is the chapter's end effector:
radius 0.05 m at the tool centre point. Its velocity and the others' come from MuJoCo's
body velocities (``cvel``, the spatial velocity about the subtree's centre of mass), so they are
exact for the state the kinematics were computed at, with no differencing lag.

The human's hand is the chapter's 0.05 m sphere with the velocity its motion model reports; the
whole-arm set adds two spheres on the forearm and two on the upper arm, whose velocities are
differences of their centres between ticks (the arm is placed kinematically from the hand).

Two sets are offered (``SPHERE_SETS``): ``"effector"`` (the chapter's one pair) and
``"whole_body"`` (all robot spheres against the whole arm; the chapter's future work).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import mujoco
import numpy as np
from numpy.typing import NDArray

from ttc_gym.safety import SafetyMonitor, SphereSet, _checks
from ttc_gym.sim.compiled_sets import CompiledSets
from ttc_gym.sim.human_body import FOREARM_M, POLE, UPPER_ARM_M, HumanBody
from ttc_gym.sim.kernels import tcp_state, whole_body_sets
from ttc_gym.sim.views import LinkedViews

SPHERE_SETS = ("effector", "whole_body")

# (name, body, centre in the body's frame (m), radius (m)); each radius covers the link's
# primitive shape in assets/gen3.xml around that centre
ROBOT_SPHERES: tuple[tuple[str, str, tuple[float, float, float], float], ...] = (
    ("tcp", "bracelet_link", (0.0, 0.0, -0.181525), 0.05),
    ("gripper", "bracelet_link", (0.0, 0.0, -0.095), 0.065),
    ("wrist_2", "spherical_wrist_2_link", (0.0, -0.055, 0.0), 0.06),
    ("wrist_1", "spherical_wrist_1_link", (0.0, 0.0, -0.055), 0.06),
    ("forearm_distal", "forearm_link", (0.0, -0.15, -0.005), 0.06),
    ("forearm_proximal", "forearm_link", (0.0, -0.06, 0.0), 0.06),
    ("half_arm_2_distal", "half_arm_2_link", (0.0, 0.005, -0.15), 0.065),
    ("half_arm_2_proximal", "half_arm_2_link", (0.0, 0.0, -0.06), 0.065),
    ("half_arm_1_distal", "half_arm_1_link", (0.0, -0.15, -0.005), 0.065),
    ("half_arm_1_proximal", "half_arm_1_link", (0.0, -0.06, 0.0), 0.065),
    ("shoulder", "shoulder_link", (0.0, 0.0, -0.065), 0.075),
    ("base", "base_link", (0.0, 0.0, 0.08), 0.075),
)
ROBOT_SPHERE_NAMES = tuple(s[0] for s in ROBOT_SPHERES)
ROBOT_SPHERE_RADII = np.array([s[3] for s in ROBOT_SPHERES])

HUMAN_SPHERE_NAMES = (
    "hand",
    "forearm_distal",
    "forearm_proximal",
    "upper_arm_distal",
    "upper_arm_proximal",
)
HUMAN_SPHERE_RADII = np.array([0.05, 0.045, 0.045, 0.05, 0.05])


def add_robot_spheres(spec: mujoco.MjSpec) -> None:
    """Add the sites ``rsphere_<name>`` of :data:`ROBOT_SPHERES` to a Gen3 spec (group 5: not
    drawn unless asked for)."""
    for name, body, pos, radius in ROBOT_SPHERES:
        spec.body(body).add_site(
            name=f"rsphere_{name}",
            pos=list(pos),
            size=[radius, 0, 0],
            rgba=[1, 0.6, 0, 0.25],
            group=5,
        )


class Sensing(LinkedViews):
    """What a shield sees of the cell, for one sphere set: a strategy chosen once, at
    construction (:func:`make_sensing`), so the tick never asks which set it runs.

    Args:
        model, data: the cell (with the sites of :func:`add_robot_spheres`).
        n_robot: how many of :data:`ROBOT_SPHERES` (the effector first) the set watches.
        n_human: how many of :data:`HUMAN_SPHERE_NAMES` (the hand first).
        sync: called before :meth:`tcp` and :meth:`robot` read the data, to bring its
            kinematics to the current state (the cell's
            :class:`~ttc_gym.sim.tick.KinematicsSync`); None: the caller keeps them current.
            The tick's own reads (:meth:`tcp_floats`, :meth:`decide`) come right after its
            ``mj_step1`` and skip it.
    """

    name = ""

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, n_robot: int, n_human: int,
        sync: Callable[[], None] | None = None,
    ):  # fmt: skip
        self.model, self.data = model, data
        self.sync = sync or _current
        self.site_ids = robot_sphere_sites(model)[:n_robot]
        self.body_ids = model.site_bodyid[self.site_ids]
        self.root_ids = model.body_rootid[self.body_ids]
        self.robot_radii = ROBOT_SPHERE_RADII[:n_robot].copy()
        self.human_radii = HUMAN_SPHERE_RADII[:n_human].copy()
        n = len(self.robot_radii)
        self._robot_set = SphereSet(
            np.zeros((n, 3)), np.zeros((n, 3)), self.robot_radii, ROBOT_SPHERE_NAMES[:n]
        )
        # v + w x r for all the set's spheres with few NumPy calls: flat indices into cvel of
        # (w[:, YZX], w[:, ZXY]) and of the linear part, and into r of (r[:, ZXY], r[:, YZX])
        rows = self.body_ids[:, None] * 6
        self._w_idx = np.stack((rows + _YZX, rows + _ZXY))
        self._lin_idx = rows + np.arange(3, 6)
        centres = np.arange(n)[:, None] * 3
        self._r_idx = np.stack((centres + _ZXY, centres + _YZX))
        # plain ints, as the compiled tick passes them: one compiled version of tcp_state
        self._tcp = int(self.site_ids[0])
        self._tcp_body = int(self.body_ids[0])
        self._tcp_root = int(self.root_ids[0])
        self._tcp_out = np.zeros(6)  # written by tcp_state
        Sensing._link(self)  # the base's views (a subclass takes its own once its arrays exist)

    def _link(self) -> None:
        """The data's arrays the tick reads, taken once (an attribute of ``MjData`` makes a new
        view at every read, about 0.3 us; MuJoCo's arrays stay where they are for the life of
        the data)."""
        d = self.data
        self._kinematics = (d.site_xpos, d.cvel, d.subtree_com)

    # views of data: a copy takes its own again (LinkedViews)
    _VIEWS = ("_kinematics",)

    def reset(self) -> None:
        """Forget what the previous tick saw (a new run starts)."""

    def tcp(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The effector sphere's centre (m) and velocity (m/s), arrays."""
        self.sync()
        p, v = self.tcp_floats()
        return np.array(p), np.array(v)

    def tcp_floats(self) -> tuple[list[float], list[float]]:
        """:meth:`tcp` as lists of floats (the per-tick path: no small NumPy arrays), by the
        compiled :func:`~ttc_gym.sim.kernels.tcp_state` that the cell's compiled tick calls."""
        site_xpos, cvel, subtree_com = self._kinematics
        out = self._tcp_out
        tcp_state(site_xpos, cvel, subtree_com, self._tcp, self._tcp_body, self._tcp_root, out)
        state = out.tolist()
        return state[:3], state[3:]

    def robot(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """All robot spheres of the set: centres (n, 3) m and velocities (n, 3) m/s."""
        self.sync()
        d = self.data
        p = d.site_xpos[self.site_ids]
        r = p - d.subtree_com[self.root_ids]
        # v + w x r, the cross product by precomputed permutations (np.cross is slower):
        # (v + w_yzx r_zxy) - w_zxy r_yzx, in that order
        cvel = d.cvel.ravel()  # a view
        cross = cvel[self._w_idx] * r.ravel()[self._r_idx]
        v = cvel[self._lin_idx] + cross[0]
        v -= cross[1]
        return p, v

    def robot_set(self) -> SphereSet:
        return self._robot_set.moved(*self.robot())  # the radii and names were checked once

    def decide(
        self, monitor: SafetyMonitor, tcp: tuple, hand: list[float], hand_v: list[float], ok=True
    ):
        """One tick of Algorithm 1 on what this set sees: ``tcp`` = (centre, velocity) of the
        effector as float lists, the hand's sensed centre and velocity; ``ok`` False when the
        motion model's own hand was not finite (the arm cannot be placed). Returns the
        monitor's :class:`~ttc_gym.safety.MonitorOutput`."""
        raise NotImplementedError


class EffectorSensing(Sensing):
    """The chapter's pair: the effector sphere against the hand sphere."""

    name = "effector"

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, sync=None):
        super().__init__(model, data, n_robot=1, n_human=1, sync=sync)

    def decide(self, monitor, tcp, hand, hand_v, ok=True):
        return monitor.step(tcp[0], tcp[1], hand, hand_v)


class WholeBodySensing(Sensing):
    """Every robot sphere against the whole arm: the hand, two forearm and two upper-arm
    spheres placed by the arm's kinematics from the sensed hand (their velocities are
    differences of their centres between ticks; the hand's is the motion model's)."""

    name = "whole_body"

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, body: HumanBody, dt_s: float, sync=None
    ):
        super().__init__(model, data, n_robot=len(ROBOT_SPHERES), n_human=5, sync=sync)
        self.body, self.dt_s = body, dt_s
        n = len(self.human_radii)
        self._human_set = SphereSet(
            np.zeros((n, 3)), np.zeros((n, 3)), self.human_radii, HUMAN_SPHERE_NAMES[:n]
        )
        # for the compiled tick (kernels.whole_body_sets): contiguous index and input arrays,
        # and the arm's centres of the previous tick, overwritten in place
        self._ids = tuple(np.ascontiguousarray(a, dtype=np.int64) for a in (
            self.site_ids, self.body_ids, self.root_ids
        ))  # fmt: skip
        self._arm = (np.array(body.shoulder, dtype=np.float64), np.array(POLE))
        n_r = len(self.site_ids)
        # the sets' centres and velocities, written in place each tick (rows: robot centres,
        # robot velocities, the person's centres and velocities): the compiled twin keeps
        # none of them; the shield's own path is handed copies
        self._sets = np.zeros((2 * n_r + 2 * n, 3))
        self._arm_prev = np.zeros((n, 3))
        self._have_prev = False
        # the shield's decision over the 60 pairs, compiled, for the built-in shields (the same
        # decision as the shield's decide_sets_one, to the bit; others take that path)
        self._twin = CompiledSets(self.robot_radii, self.human_radii)
        self.compiled = True
        """Decide with the compiled twin where it twins the shield; False: with the shield's
        own ``decide_sets_one`` (the same decision; for benchmarks and tests)."""
        self._link()

    def _link(self) -> None:
        """The data's views (:meth:`Sensing._link`) and the four sets' rows of ``_sets``, which
        the tick writes."""
        super()._link()
        n_r, n, sets = len(self.site_ids), len(self.human_radii), self._sets
        self._set_views = (
            sets[:n_r],
            sets[n_r : 2 * n_r],
            sets[2 * n_r : 2 * n_r + n],
            sets[2 * n_r + n :],
        )

    # views of data and of _sets: a copy takes its own again (LinkedViews)
    _VIEWS = (*Sensing._VIEWS, "_set_views")

    def reset(self) -> None:
        """Forget the arm's previous centres (the next tick's arm velocities are 0)."""
        self._have_prev = False

    def decide(self, monitor, tcp, hand, hand_v, ok=True):
        if not (ok and math.isfinite(hand[0] + hand[1] + hand[2])):
            # the shield sees the bad reading and stops
            human = self.human_set(np.full((5, 3), np.nan), hand_v)
            return monitor.step_sets(self.robot_set(), human)
        whole_body_sets(
            *self._kinematics, *self._ids, hand[0], hand[1], hand[2], hand_v[0], hand_v[1],
            hand_v[2], *self._arm, UPPER_ARM_M, FOREARM_M, self._arm_prev, self._have_prev,
            self.dt_s, self._sets,
        )  # fmt: skip
        self._have_prev = True
        return self.decide_on_sets(monitor)

    def decide_on_sets(self, monitor):
        """The tick of Algorithm 1 on this tick's sets, once they are made (:meth:`decide`;
        the compiled tick, :data:`~ttc_gym.sim.compiled_tick.WHOLE`, makes them itself)."""
        if self.compiled:  # None for a shield it does not twin, or bad data
            decision = self._twin.decide(monitor.shield, *self._set_views)
            if decision is not None:
                return monitor.advance(decision)
        # arrays of their own: the sets handed to the shield are not overwritten later
        p_r, v_r, p_h, v_h = (a.copy() for a in self._set_views)
        return monitor.step_sets(self._robot_set.moved(p_r, v_r), self._human_set.moved(p_h, v_h))

    def human_set(self, arm: NDArray[np.float64], hand_velocity) -> SphereSet:
        """The human's set from the arm centres of :meth:`HumanBody.spheres` ((5, 3), hand
        first) and the hand's velocity from its motion model (the tick computes the same in
        :func:`~ttc_gym.sim.kernels.whole_body_sets`)."""
        arm = arm[: len(self.human_radii)]
        v = np.zeros_like(arm) if not self._have_prev else (arm - self._arm_prev) / self.dt_s
        v[0] = hand_velocity
        self._arm_prev[:] = arm
        self._have_prev = True
        return self._human_set.moved(arm, v)


_YZX, _ZXY = np.array([1, 2, 0]), np.array([2, 0, 1])


def make_sensing(
    sphere_set: str, model: mujoco.MjModel, data: mujoco.MjData, body: HumanBody, dt_s: float,
    sync: Callable[[], None] | None = None,
) -> Sensing:  # fmt: skip
    """The sensing strategy for a sphere set of :data:`SPHERE_SETS` (``sync``: see
    :class:`Sensing`)."""
    _checks.choice("sphere_set", sphere_set, SPHERE_SETS)
    if sphere_set == "effector":
        return EffectorSensing(model, data, sync)
    return WholeBodySensing(model, data, body, dt_s, sync)


def _current() -> None:
    """The default ``sync``: the caller keeps the data's kinematics current."""


def robot_sphere_sites(model: mujoco.MjModel) -> NDArray[np.intp]:
    """The site ids of all :data:`ROBOT_SPHERES`, in order."""
    return np.array([model.site(f"rsphere_{s[0]}").id for s in ROBOT_SPHERES])
