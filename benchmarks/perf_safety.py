"""Speed of the safety core, measured side by side in one run (the machine is shared and noisy).

    python -m ttc_gym.benchmarks.perf_safety [--pairs 1000000] [--repeat 7]

Prints: microseconds per pair for a batch of TTC pairs through ``time_to_contact`` (validation
included) against a bare NumPy evaluation of the same formula; the cost of one end-effector-and-
hand decision of each shield (the 100 Hz control loop's call), for one closing state and on
average over varied states; and the speed-up of the batch
over a plain Python loop of the single-pair function. Each timing is the best of ``--repeat``
interleaved rounds, so that a burst of load elsewhere hits all contenders alike.
"""

from __future__ import annotations

import time

import numpy as np

from ttc_gym.safety import SHIELD_NAMES, make_shield, time_to_contact, time_to_contact_pair
from ttc_gym.utils.cli import Parser

GOAL_BATCH_RATIO = 1.5
GOAL_DECISION_US = 10.0
GOAL_DECISION_US_BY_SHIELD = {"fuzzy_iso": 3.0}
"""A tighter goal for one shield's single decision (Fuzzy ISO: 3 us, the speed issue's)."""
VARIED = 256  # states of the batch (uniform positions in a 2 m cube, N(0, 0.3) m/s velocities)


def bare_numpy_ttc(p_r, v_r, p_h, v_h, radius_sum):
    """The formula written the obvious way, with no checks: the yardstick."""
    p = p_r - p_h
    v = v_r - v_h
    a = (v * v).sum(-1)
    b = (p * v).sum(-1)
    c = (p * p).sum(-1) - radius_sum**2
    d = b * b - a * c
    with np.errstate(invalid="ignore", divide="ignore"):
        t = c / (np.sqrt(d) - b)
    return np.where(c <= 0, 0.0, np.where((b < 0) & (d >= 0), t, np.inf))


def best_of(rounds: dict[str, callable], repeat: int, number: int) -> dict[str, float]:
    """Seconds per call of each function: the best of ``repeat`` rounds, interleaved."""
    best = dict.fromkeys(rounds, float("inf"))
    for _ in range(repeat):
        for name, fn in rounds.items():
            t0 = time.perf_counter()
            for _ in range(number):
                fn()
            best[name] = min(best[name], (time.perf_counter() - t0) / number)
    return best


def main(argv: list[str] | None = None) -> dict[str, float]:
    parser = Parser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--pairs", type=int, default=1_000_000, help="batch size (default 1e6)")
    parser.add_argument("--repeat", type=int, default=7, help="interleaved rounds (default 7)")
    args = parser.parse_args(argv)
    if args.pairs < 1 or args.repeat < 1:
        parser.error(f"--pairs and --repeat must be >= 1, got {args.pairs} and {args.repeat}")

    rng = np.random.default_rng(0)
    n = args.pairs
    p_r, p_h = rng.uniform(-1, 1, (n, 3)), rng.uniform(-1, 1, (n, 3))
    v_r, v_h = rng.normal(0, 0.3, (n, 3)), rng.normal(0, 0.3, (n, 3))
    r = 0.05
    np.testing.assert_allclose(
        time_to_contact(p_r, v_r, p_h, v_h, r, r), bare_numpy_ttc(p_r, v_r, p_h, v_h, 2 * r)
    )

    batch = best_of(
        {
            "time_to_contact": lambda: time_to_contact(p_r, v_r, p_h, v_h, r, r),
            "bare numpy": lambda: bare_numpy_ttc(p_r, v_r, p_h, v_h, 2 * r),
        },
        args.repeat,
        1,
    )
    m = min(n, 100_000)  # the Python loop over a slice, scaled per pair
    rows = [(p_r[i].tolist(), v_r[i].tolist(), p_h[i].tolist(), v_h[i].tolist()) for i in range(m)]
    loop = (
        best_of({"loop": lambda: [time_to_contact_pair(*row, 2 * r) for row in rows]}, 3, 1)["loop"]
        / m
    )

    state = (
        np.array([0.0, 0, 0]),
        np.array([0.2, 0, 0]),
        np.array([0.6, 0.05, 0]),
        np.array([-0.3, 0, 0]),
    )
    shields = {name: make_shield(name) for name in SHIELD_NAMES}
    single = best_of(
        {name: (lambda s=s: s.decide(*state)) for name, s in shields.items()}, args.repeat, 20_000
    )
    # the same calls over varied states (closing, parting, crossing; near and far), so that no
    # single branch of a criterion or of the fuzzy rules sets the figure
    states = [tuple(np.array(x) for x in row) for row in rows[:VARIED]]
    varied = best_of(
        {name: (lambda s=s: [s.decide(*x) for x in states]) for name, s in shields.items()},
        args.repeat,
        max(1, 20_000 // len(states)),
    )
    varied = {k: v / len(states) for k, v in varied.items()}

    us_pair = {k: v / n * 1e6 for k, v in batch.items()}
    ratio = batch["time_to_contact"] / batch["bare numpy"]
    print(f"Batched TTC, {n:,} pairs (best of {args.repeat}, interleaved)")
    print(f"  time_to_contact (validated)  {us_pair['time_to_contact']:8.4f} us/pair")
    print(f"  bare NumPy formula           {us_pair['bare numpy']:8.4f} us/pair")
    print(
        f"  ratio                        {ratio:8.2f}x   (goal <= {GOAL_BATCH_RATIO}x)  "
        f"{'OK' if ratio <= GOAL_BATCH_RATIO else 'MISSED'}"
    )
    print(
        f"  plain Python loop            {loop * 1e6:8.4f} us/pair -> batch is "
        f"{loop / (batch['time_to_contact'] / n):.0f}x faster"
    )
    print("One end-effector-and-hand decision (Shield.decide, 3-vectors from numpy)")
    print(f"  {'':10s} {'one state':>9s}  {f'{len(states)} varied':>10s}")
    for name, sec in single.items():
        us, us_varied = sec * 1e6, varied[name] * 1e6
        goal = GOAL_DECISION_US_BY_SHIELD.get(name, GOAL_DECISION_US)
        print(
            f"  {name:10s} {us:6.2f} us  {us_varied:7.2f} us   (goal <= {goal:g} us)"
            f"  {'OK' if max(us, us_varied) <= goal else 'MISSED'}"
        )
    return {
        "ratio": ratio,
        **{f"{k}_us": v * 1e6 for k, v in single.items()},
        **{f"{k}_varied_us": v * 1e6 for k, v in varied.items()},
    }


if __name__ == "__main__":
    main()
