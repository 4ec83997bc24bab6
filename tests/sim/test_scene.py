"""The cell's model compiles; the Gen3 matches the published figures; the tray is as set."""

import math

import mujoco
import numpy as np
import pytest

from ttc_gym.sim.scene import ARM_JOINTS, HOME, RETRACT, CellConfig, build_model, build_spec

# shared/reference/gen3.md, "Kinematic chain": (pos, quat w x y z) of each arm body in its parent
CHAIN = [
    ((0, 0, 0.15643), (0, 1, 0, 0)),
    ((0, 0.005375, -0.12838), (1, 1, 0, 0)),
    ((0, -0.21038, -0.006375), (1, -1, 0, 0)),
    ((0, 0.006375, -0.21038), (1, 1, 0, 0)),
    ((0, -0.20843, -0.006375), (1, -1, 0, 0)),
    ((0, 0.00017505, -0.10593), (1, 1, 0, 0)),
    ((0, -0.10593, -0.00017505), (1, -1, 0, 0)),
]
ARM_MASSES = [1.697, 1.3773, 1.1636, 1.1636, 0.9302, 0.6781, 0.6781, 0.5]
TCP_Z = -0.181525  # in bracelet_link, with the 2F-85
FLANGE_Z = -0.061525


def quat_matrix(q):
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def rot_z(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def reference_fk(q, tool_z):
    """Forward kinematics from the reference's table alone (no MuJoCo): the point at
    (0, 0, tool_z) of bracelet_link, and bracelet_link's rotation."""
    r, p = np.eye(3), np.zeros(3)
    for (pos, quat), angle in zip(CHAIN, q, strict=True):
        p = p + r @ np.asarray(pos, float)
        r = r @ quat_matrix(quat) @ rot_z(angle)
    return p + r @ np.array([0, 0, tool_z]), r


@pytest.fixture(scope="module")
def model():
    return build_model()


def test_compiles_with_the_arm_gripper_tray_tokens_and_human(model):
    cfg = CellConfig()
    for name in (*ARM_JOINTS, "left_finger", "right_finger"):
        assert model.joint(name).id >= 0
    assert model.nu == 8  # 7 arm servos and the gripper
    assert (
        sum(model.site(i).name.startswith("compartment_") for i in range(model.nsite))
        == cfg.n_compartments
        == 12
    )
    tokens = [
        model.body(i).name for i in range(model.nbody) if model.body(i).name.startswith("token_")
    ]
    assert len(tokens) == 2 * cfg.tokens_per_feeder
    assert not model.eq_active0[[model.equality(f"grasp_{t}").id for t in tokens]].any()
    for name in ("human_torso", "human_upper_arm", "human_forearm", "human_hand"):
        assert model.body(name).mocapid[0] >= 0
    assert model.geom_size[model.geom("human_hand").id, 0] == pytest.approx(0.05)
    # the human touches nothing
    human_geoms = [i for i in range(model.ngeom) if model.geom(i).name.startswith("human_")]
    assert (
        not model.geom_contype[human_geoms].any() and not model.geom_conaffinity[human_geoms].any()
    )


def test_arm_masses_are_the_published_ones(model):
    bodies = [
        "base_link",
        "shoulder_link",
        "half_arm_1_link",
        "half_arm_2_link",
        "forearm_link",
        "spherical_wrist_1_link",
        "spherical_wrist_2_link",
        "bracelet_link",
    ]
    np.testing.assert_allclose([model.body(b).mass[0] for b in bodies], ARM_MASSES)
    gripper = sum(model.body(b).mass[0] for b in ("gripper_base", "left_finger", "right_finger"))
    assert gripper == pytest.approx(0.9, abs=0.01)  # the 2F-85's mass


@pytest.mark.parametrize("pose", [HOME, RETRACT, (0.3, -0.5, 1.0, 1.2, -0.7, 0.4, 2.0)])
def test_forward_kinematics_match_the_reference_table(model, pose):
    data = mujoco.MjData(model)
    data.qpos[: len(pose)] = pose
    mujoco.mj_kinematics(model, data)
    tcp, rot = reference_fk(pose, TCP_Z)
    np.testing.assert_allclose(data.site_xpos[model.site("tcp").id], tcp, atol=1e-6)
    flange, _ = reference_fk(pose, FLANGE_Z)
    np.testing.assert_allclose(data.site_xpos[model.site("flange").id], flange, atol=1e-6)
    np.testing.assert_allclose(
        data.xmat[model.body("bracelet_link").id].reshape(3, 3), rot, atol=1e-6
    )


def test_home_pose_puts_the_tcp_where_the_reference_says(model):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_kinematics(model, data)
    tcp, _ = reference_fk(HOME, TCP_Z)
    np.testing.assert_allclose(data.site_xpos[model.site("tcp").id], tcp, atol=1e-6)
    np.testing.assert_allclose(
        tcp, [0.5767, 0.0014, 0.4337], atol=1e-3
    )  # worked by hand from the table


def test_reach_is_the_published_902_mm(model):
    """Stretched straight up (all joints 0), shoulder joint (joint 2) to flange: the reach."""
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    j2 = data.xanchor[model.joint("joint_2").id]
    flange = data.site_xpos[model.site("flange").id]
    assert np.linalg.norm(flange - j2) == pytest.approx(0.902, abs=0.005)


def test_joint_axes_and_ranges(model):
    for name in ARM_JOINTS:
        j = model.joint(name)
        np.testing.assert_array_equal(j.axis, [0, 0, 1])
    limited = {name: bool(model.joint(name).limited[0]) for name in ARM_JOINTS}
    assert limited == {
        "joint_1": False,
        "joint_2": True,
        "joint_3": False,
        "joint_4": True,
        "joint_5": False,
        "joint_6": True,
        "joint_7": False,
    }
    np.testing.assert_allclose(model.joint("joint_4").range, [-2.57, 2.57])


def test_tray_size_is_a_parameter():
    cfg = CellConfig(tray_rows=2, tray_cols=5, tokens_per_feeder=3)
    model = build_spec(cfg).compile()
    centres = cfg.compartment_centers()
    assert centres.shape == (10, 3)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for k, c in enumerate(centres):
        np.testing.assert_allclose(data.site_xpos[model.site(f"compartment_{k}").id], c)
    # neighbours one pitch apart; row 0 is nearest the robot
    assert centres[1, 1] - centres[0, 1] == pytest.approx(cfg.pitch_m)
    assert centres[5, 0] - centres[0, 0] == pytest.approx(cfg.pitch_m)


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"tray_rows": 0}, "tray_rows"),
        ({"tray_cols": 2.5}, "tray_cols"),
        ({"pitch_m": -0.1}, "pitch_m"),
        ({"token_radius_m": 0.05}, "fit a compartment"),
        ({"tokens_per_feeder": -1}, "tokens_per_feeder"),
    ],
)
def test_bad_configuration_is_named(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CellConfig(**kwargs)


def test_build_model_gives_private_copies():
    a, b = build_model(), build_model()
    a.geom_rgba[a.geom("lamp").id] = (1, 0, 0, 1)
    assert not np.allclose(b.geom_rgba[b.geom("lamp").id], (1, 0, 0, 1))
