"""Replayed and scripted hands: interpolation, bad files named by row, the taxonomy in the cell."""

import numpy as np
import pytest

from ttc_gym.humans import Replay, ScriptedCase, TaskLayout, WorldView, load_hand_csv
from ttc_gym.humans.replay import SAMPLE

LAYOUT = TaskLayout(np.zeros((1, 3)), np.array([2]), np.zeros(3), np.array([0.85, 0.22, 0.12]))


def world(t=0.0, stopped=False, separation=1.0, segment=0, direction=(1.0, 0.0, 0.0), length=0.5):
    return WorldView(
        t,
        np.array([0.3, 0.0, 0.1]),
        stopped,
        separation,
        np.zeros(1, bool),
        -1,
        segment,
        np.array(direction),
        length,
    )


def test_sample_loads_and_replays_with_linear_interpolation(tmp_path):
    t, p = load_hand_csv(SAMPLE)
    assert len(t) == 2000 and p.shape == (2000, 3) and np.all(np.diff(t) > 0)
    f = tmp_path / "h.csv"
    f.write_text("t_s,x_m,y_m,z_m,extra\n0,0,0,0,a\n1,1,0,0,b\n2,1,2,0,c\n")
    r = Replay(f)
    r.reset(np.random.default_rng(0), LAYOUT, 0.25)
    out = [r.step(world()) for _ in range(10)]
    np.testing.assert_allclose(out[2].position, [0.5, 0, 0])
    np.testing.assert_allclose(out[2].velocity, [1, 0, 0])
    np.testing.assert_allclose(out[6].position, [1, 1, 0])
    np.testing.assert_allclose(out[6].velocity, [0, 2, 0])
    np.testing.assert_allclose(out[9].position, [1, 2, 0])  # after the end: holds still
    np.testing.assert_allclose(out[9].velocity, 0)
    looped = Replay(f, loop=True)
    looped.reset(np.random.default_rng(0), LAYOUT, 0.25)
    np.testing.assert_allclose(looped.at(2.5)[0], [0.5, 0, 0])


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("t_s,x_m,y_m\n0,0,0\n1,0,0\n", r"missing column\(s\) \['z_m'\]"),
        ("t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n0.5,0,0,0\n", "line 4: time must increase"),
        ("t_s,x_m,y_m,z_m\n0,0,0,0\n1,nan,0,0\n", "line 3: values must be finite"),
        ("t_s,x_m,y_m,z_m\n0,0,0,0\n1,zero,0,0\n", "line 3: .* not all numbers"),
        ("t_s,x_m,y_m,z_m\n0,0,0,0\n", "at least 2 samples"),
    ],
)
def test_malformed_files_name_the_row(tmp_path, text, match):
    f = tmp_path / "bad.csv"
    f.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_hand_csv(f)


def test_a_utf8_byte_order_mark_is_read_not_taken_for_a_column(tmp_path):
    f = tmp_path / "bom.csv"
    f.write_bytes(b"\xef\xbb\xbft_s,x_m,y_m,z_m\r\n0,0,0,0\r\n1,1,0,0\r\n")
    t, p = load_hand_csv(f)
    assert t.tolist() == [0.0, 1.0] and p[1].tolist() == [1.0, 0.0, 0.0]


@pytest.mark.parametrize(
    ("data", "byte"),
    [
        ("t_s,x_m,y_m,z_m\n0,0,0,0\n1,0,0,0\n".encode("utf-16"), 0),  # UTF-16 with its BOM
        ("t_s,x_m,y_m,z_m # Messpunkt ä\n0,0,0,0\n".encode("latin-1"), 28),  # latin-1 umlaut
    ],
)
def test_text_that_is_not_utf8_is_a_value_error_naming_file_and_encoding(tmp_path, data, byte):
    f = tmp_path / "other.csv"
    f.write_bytes(data)
    with pytest.raises(ValueError, match=rf"{f}: it is not UTF-8 text \(byte {byte}: .*UTF-8"):
        load_hand_csv(f)


def test_errors_give_the_files_line_with_blank_lines_counted(tmp_path):
    f = tmp_path / "gaps.csv"
    f.write_text("t_s,x_m,y_m,z_m\n\n0,0,0,0\n\n\n1,0,0,0\n\n0.5,0,0,0\n")
    with pytest.raises(ValueError, match="line 8: time must increase"):
        load_hand_csv(f)


def test_a_bad_replay_file_fails_at_gym_make_with_a_value_error(tmp_path):
    import gymnasium as gym

    import ttc_gym  # noqa: F401

    f = tmp_path / "u16.csv"
    f.write_bytes("t_s,x_m,y_m,z_m\n0,0,0,0\n".encode("utf-16"))
    with pytest.raises(ValueError, match="not UTF-8 text"):
        gym.make("TrayCollab-v0", human=f"replay:{f}")


def test_missing_file_is_a_clear_error(tmp_path):
    with pytest.raises(ValueError, match="cannot read"):
        load_hand_csv(tmp_path / "nope.csv")


def test_scripted_case_a_comes_head_on_along_the_robots_segment():
    h = ScriptedCase("A", noise_std_mps=0.0)
    h.reset(np.random.default_rng(0), LAYOUT, 0.01)
    w = world(segment=1, direction=(0.0, 1.0, 0.0))
    s = h.step(w)
    np.testing.assert_allclose(s.position, [0.3, 0.9, 0.1])  # 0.9 m ahead along +y
    assert s.velocity[1] < 0 and 0.3 <= -s.velocity[1] <= 0.6  # coming back at the case's speed
    s2 = h.step(w)
    np.testing.assert_allclose(s2.position - s.position, s.velocity * 0.01)


def test_scripted_short_segments_do_not_reanchor_and_a_stop_sends_the_hand_home():
    h = ScriptedCase("E", noise_std_mps=0.0, min_segment_m=0.2)
    h.reset(np.random.default_rng(0), LAYOUT, 0.01)
    first = h.step(world(segment=1, length=0.5)).position
    moved = h.step(world(segment=2, length=0.05)).position  # short: goes on
    assert np.linalg.norm(moved - first) < 0.01
    for k in range(600):  # about 1 m back at a 0.4 m/s peak: 4.5 s
        s = h.step(world(t=k * 0.01, stopped=True, separation=1.0))
    np.testing.assert_allclose(s.position, LAYOUT.rest, atol=1e-9)
    with pytest.raises(ValueError, match="case"):
        ScriptedCase("Q")
