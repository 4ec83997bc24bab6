"""The suite's numbers: hand-computed means and counts, the tests against scipy, the markdown."""

import math

import numpy as np
import pytest
from scipy import stats as sst
from ttc_gym.benchmarks.suite import report


def _rows():
    rows = []
    for shield, base in (("ttc", 15.0), ("iso", 13.0), ("none", 16.0)):
        for seed in range(6):
            rows.append(
                {
                    "shield": shield,
                    "human": "coworker",
                    "interaction": "high",
                    "planner": "nearest",
                    "seed": seed,
                    "targets_per_min": base + 0.1 * seed,
                    "time_moving_frac": 0.5,
                    "n_stops": seed % 3,
                    "episode_min_separation_m": 0.05 * seed - 0.01,
                    "min_separation_moving_m": 0.05 * seed + 0.02,
                    "contacts_moving": int(shield == "none" and seed < 2),
                    "completion_time_s": None if seed == 5 else 40.0,
                    "arm_contacts_moving": int(shield == "none" and seed == 0),
                    "contacts_stopped": 1,
                    "arm_contacts_stopped": seed % 2,
                    "robot_idle_frac": 0.1 * (seed % 2),
                    "human_idle_frac": 0.2,
                    "concurrent_activity_frac": 0.6,
                    "functional_delay_s": float(seed),
                    "human_wait_s": 2.0,
                }
            )
    return rows


def test_fluency_and_the_arm_by_hand():
    ttc = report.headline(_rows())["ttc"]
    assert math.isclose(ttc["robot_idle_frac"]["mean"], 0.05)
    assert math.isclose(ttc["functional_delay_s"]["mean"], 2.5)
    assert ttc["human_wait_s"]["ci95"] == [2.0, 2.0]
    none = report.headline(_rows())["none"]
    assert none["arm_contacts_moving"] == 1 and none["contacts_stopped"] == 6 + 3
    md = report.markdown(report.summarise(_rows()), "t")
    assert "| shield | % robot idle | % human idle | % concurrent activity |" in md


def test_headline_by_hand():
    head = report.headline(_rows())
    assert list(head) == ["ttc", "iso", "none"]  # the library's order, not the rows'
    ttc = head["ttc"]
    assert ttc["episodes"] == 6
    assert math.isclose(ttc["targets_per_min"]["mean"], 15.25)
    assert ttc["n_stops"]["mean"] == 1.0
    x = np.arange(6) % 3
    half = sst.t.ppf(0.975, 5) * x.std(ddof=1) / math.sqrt(6)
    assert np.allclose(ttc["n_stops"]["ci95"], [1 - half, 1 + half])
    assert ttc["time_moving_frac"]["ci95"] == [0.5, 0.5]  # no spread
    assert (
        head["none"]["contacts_moving"] == 2 and head["none"]["episodes_with_contact_moving"] == 2
    )
    assert ttc["closest_moving_m"] == 0.02 and ttc["completed"] == 5
    # the person's contacts while moving: the hand in seeds 0 and 1, the arm in seed 0
    assert head["none"]["episodes_with_person_contact_moving"] == 2
    assert head["none"]["person_contact_rate_moving_upper95"] == pytest.approx(
        sst.beta.ppf(0.95, 3, 4)
    )
    assert ttc["person_contact_rate_moving_upper95"] == pytest.approx(1 - 0.05 ** (1 / 6))
    md = report.markdown(report.summarise(_rows()), "t")
    assert f"| <= {100 * (1 - 0.05 ** (1 / 6)):.2f} % |" in md


def test_statistics_match_scipy_and_skip_what_cannot_be_ranked():
    rows = _rows()
    out = {e["metric"]: e for e in report.statistics(rows)}
    groups = [
        [r["targets_per_min"] for r in rows if r["shield"] == s] for s in ("ttc", "iso", "none")
    ]
    h, p = sst.kruskal(*groups)
    assert out["targets_per_min"]["H"] == pytest.approx(h) and out["targets_per_min"][
        "p"
    ] == pytest.approx(p)
    dunn = np.array(out["targets_per_min"]["dunn_sidak"])
    assert dunn.shape == (3, 3) and np.allclose(dunn, dunn.T)
    assert dunn[1, 2] < 0.05  # iso (13) and none (16) apart, with 6 each
    assert out["time_moving_frac"] == {
        **out["time_moving_frac"],
        "H": 0.0,
        "p": 1.0,
        "dunn_sidak": None,
    }
    assert report.statistics([r for r in rows if r["shield"] == "ttc"]) == []  # one shield


def test_markdown_has_the_headline_and_every_setting():
    rows = _rows() + [dict(r, interaction="low") for r in _rows()]
    text = report.markdown(report.summarise(rows), "title")
    assert text.startswith("# title\n") and text.endswith("|\n")
    assert "| ttc | 12 | 15.25 [" in text
    assert "## human coworker, high interaction, planner nearest" in text
    assert "## human coworker, low interaction, planner nearest" in text
    assert "| coworker / low / nearest | targets_per_min |" in text
    assert "iso-none (" in text


def test_paired_differences_by_hand():
    rows = _rows()
    out = {(e["other"], e["metric"]): e for e in report.paired(rows)}
    e = out[("iso", "targets_per_min")]  # ttc 15 + 0.1 s against iso 13 + 0.1 s: always +2
    assert e["pairs"] == 6 and e["diff"]["mean"] == pytest.approx(2.0)
    assert e["diff"]["ci95"] == pytest.approx([2.0, 2.0])
    assert e["wilcoxon_p"] == pytest.approx(sst.wilcoxon(np.full(6, 2.0)).pvalue)
    assert out[("iso", "time_moving_frac")]["wilcoxon_p"] == 1.0  # no difference at all
    none = out[("none", "targets_per_min")]
    assert none["diff"]["mean"] == pytest.approx(-1.0)
    shuffled = list(reversed(rows))  # pairing is by setting and seed, not by row order
    assert report.paired(shuffled) == report.paired(rows)
    assert report.paired([r for r in rows if r["shield"] != "ttc"]) == []
    assert "## TTC against each shield" in report.markdown(report.summarise(rows), "t")
