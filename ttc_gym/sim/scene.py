"""Assemble the MuJoCo cell: ``assets/cell.xml`` (robot, table, feeders, human) plus the tray.

The tray is a grid of ``rows x cols`` square compartments (default 3 x 4 = 12, each 0.08 m wide,
centred at (0.50, 0.0) on the table between robot and human: the robot reaches all of it, and so
does the human's hand). Each compartment has a site ``compartment_<i>`` at its floor, numbered
row by row from the robot's side (row 0 nearest the robot, column 0 at -y). Tokens are free
cylinders, ``n_tokens`` per feeder, each with an inactive weld ``grasp_<token>`` to the gripper
(robot tokens) or to the hand (human tokens) that the simulation switches on to carry it.
"""

from __future__ import annotations

import copy
from dataclasses import dataclass
from functools import cache

import mujoco
import numpy as np

from ttc_gym.safety import _checks
from ttc_gym.sim.sensing import add_robot_spheres
from ttc_gym.utils.resources import data_path

CELL_XML = data_path("ttc_gym.assets", "cell.xml")
"""The cell's MJCF (it includes ``gen3.xml`` beside it)."""

ARM_JOINTS = tuple(f"joint_{i}" for i in range(1, 8))
HOME = (0.0, 0.26179939, 3.14159265, -2.26892803, 0.0, 0.95993109, 1.57079633)
RETRACT = (0.0, -0.34906585, 3.14159265, -2.54818071, 0.0, -0.87266463, 1.57079633)


@dataclass(frozen=True)
class CellConfig:
    """The parts of the cell a study varies (lengths in m)."""

    tray_rows: int = 3
    """Compartment rows (along x, away from the robot), >= 1."""
    tray_cols: int = 4
    """Compartment columns (along y), >= 1."""
    pitch_m: float = 0.08
    """Width of one compartment, m."""
    tray_center_m: tuple[float, float] = (0.50, 0.0)
    """(x, y) of the tray's centre on the table, m."""
    token_radius_m: float = 0.018
    """Tokens are cylinders of this radius, m."""
    token_half_height_m: float = 0.01
    """And this half-height, m."""
    tokens_per_feeder: int = 12
    """Tokens laid out in each feeder (robot's and human's), >= 0."""

    def __post_init__(self) -> None:
        for name in ("tray_rows", "tray_cols"):  # the one check of the tray's size
            if _checks.integer(name, getattr(self, name), 1) > 8:
                raise ValueError(
                    f"{name} must be an integer from 1 to 8, got {getattr(self, name)!r}"
                )
        if (
            int(self.tokens_per_feeder) != self.tokens_per_feeder
            or not 0 <= self.tokens_per_feeder <= 64
        ):
            raise ValueError(
                f"tokens_per_feeder must be an integer from 0 to 64, got {self.tokens_per_feeder!r}"
            )
        _checks.positive("pitch_m", self.pitch_m)
        _checks.positive("token_radius_m", self.token_radius_m)
        _checks.positive("token_half_height_m", self.token_half_height_m)
        if 2 * self.token_radius_m >= self.pitch_m:
            raise ValueError(
                f"a token (diameter {2 * self.token_radius_m} m) must fit a compartment "
                f"(pitch_m={self.pitch_m})"
            )

    @property
    def n_compartments(self) -> int:
        return self.tray_rows * self.tray_cols

    def compartment_centers(self) -> np.ndarray:
        """(n, 3) floor centres of the compartments, row by row from the robot's side, m."""
        cx, cy = self.tray_center_m
        xs = cx + (np.arange(self.tray_rows) - (self.tray_rows - 1) / 2) * self.pitch_m
        ys = cy + (np.arange(self.tray_cols) - (self.tray_cols - 1) / 2) * self.pitch_m
        grid = np.array([(x, y, 0.004) for x in xs for y in ys])
        return grid


def _feeder_slots(center: tuple[float, float], n: int, spacing: float) -> list[tuple[float, float]]:
    side = max(1, int(np.ceil(np.sqrt(n))))
    offsets = (np.arange(side) - (side - 1) / 2) * spacing
    return [(center[0] + offsets[k // side], center[1] + offsets[k % side]) for k in range(n)]


def build_spec(cfg: CellConfig | None = None) -> mujoco.MjSpec:
    """The cell as an editable :class:`mujoco.MjSpec` (add your own objects, then compile)."""
    cfg = cfg or CellConfig()
    spec = mujoco.MjSpec.from_file(str(CELL_XML))
    add_robot_spheres(spec)
    _add_tray(spec.worldbody, cfg)
    _add_tokens(spec, cfg)
    return spec


def _add_tray(world, cfg: CellConfig) -> None:
    """A base plate, walls between the compartments, a site per compartment."""
    p = cfg.pitch_m
    cx, cy = cfg.tray_center_m
    lx, ly = cfg.tray_rows * p / 2, cfg.tray_cols * p / 2
    tray = world.add_body(name="tray", pos=[cx, cy, 0.0])
    grey = [0.35, 0.35, 0.38, 1.0]
    tray.add_geom(
        name="tray_base",
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[lx + 0.01, ly + 0.01, 0.002],
        pos=[0, 0, 0.002],
        rgba=grey,
    )
    wall_h = 0.012
    for i in range(cfg.tray_rows + 1):
        tray.add_geom(
            name=f"tray_wall_x{i}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[0.003, ly + 0.003, wall_h],
            pos=[-lx + i * p, 0, wall_h],
            rgba=grey,
        )
    for j in range(cfg.tray_cols + 1):
        tray.add_geom(
            name=f"tray_wall_y{j}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[lx + 0.003, 0.003, wall_h],
            pos=[0, -ly + j * p, wall_h],
            rgba=grey,
        )
    for k, c in enumerate(cfg.compartment_centers()):
        world.add_site(
            name=f"compartment_{k}", pos=list(c), size=[0.012, 0, 0], rgba=[1, 1, 1, 0.4], group=4
        )


def _add_tokens(spec: mujoco.MjSpec, cfg: CellConfig) -> None:
    """The tokens in the feeders, each with an inactive carrying weld (robot's gripper or the
    human's hand)."""
    world = spec.worldbody
    feeders = {
        "robot": ((0.28, -0.38), [0.2, 0.4, 0.85, 1.0], "gripper_base"),
        "human": ((0.72, 0.38), [0.85, 0.25, 0.2, 1.0], "human_hand"),
    }
    h = cfg.token_half_height_m
    for owner, (center, rgba, carrier) in feeders.items():
        for k, (x, y) in enumerate(
            _feeder_slots(center, cfg.tokens_per_feeder, 2.2 * cfg.token_radius_m)
        ):
            name = f"token_{owner}_{k}"
            body = world.add_body(name=name, pos=[x, y, h])
            joint = body.add_freejoint(name=name)
            joint.damping = [0.002, 0.002, 0.002]  # a released token settles instead of rolling
            # drawn as a cylinder; collides as one sphere (one contact, not three: 24 resting
            # tokens cost the solver little), so it cannot tip over
            body.add_geom(
                name=f"{name}_visual",
                type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[cfg.token_radius_m, h, 0],
                rgba=rgba,
                contype=0,
                conaffinity=0,
                mass=0.0,
            )
            body.add_geom(
                name=name,
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[h, 0, 0],
                rgba=[0, 0, 0, 0],
                mass=0.01,
                group=3,
            )
            weld = spec.add_equality(
                type=mujoco.mjtEq.mjEQ_WELD,
                name=f"grasp_{name}",
                name1=carrier,
                name2=name,
                objtype=mujoco.mjtObj.mjOBJ_BODY,
            )
            weld.active = False


@cache
def _compiled(cfg: CellConfig) -> mujoco.MjModel:
    return build_spec(cfg).compile()


def build_model(cfg: CellConfig | None = None) -> mujoco.MjModel:
    """A compiled :class:`mujoco.MjModel` of the cell: compiled once per configuration, and a
    private copy for each caller (a model's colours and weld poses change at run time)."""
    return copy.deepcopy(_compiled(cfg or CellConfig()))
