"""``TrayCollab-v0`` of this checkout against an earlier revision of it, side by side.

    python -m ttc_gym.benchmarks.perf_against REV [--decisions 20] [--rounds 3] [--pairs 3]

A speed goal set as "n times today" needs today's code measured on the machine that measures
the new code: figures from another session's machine do not compare (the machines here differ
by 2-3x in speed). This extracts ``REV`` with ``git archive`` into a temporary folder and runs
the same measurement on both, each in a fresh process, alternating ``--pairs`` times: the
default ``TrayCollab-v0`` (whatever each revision's defaults are: that is what a user of each
got), random legal actions from one seed, ``--rounds`` rounds of ``--decisions`` decisions
after a warm-up (Numba's compilation, caches), the best round's simulated seconds per wall
second kept. It prints each pair's ratio and their median.

The measurement is the code of :data:`CHILD`, which uses only what every revision has
(``gym.make("TrayCollab-v0")``, ``action_masks()``, the env's MuJoCo ``data.time``), and the
revision's process is checked to have loaded every ``ttc_gym`` module (its MJCF included) from
the revision's own tree. Needs a
git checkout of ttc-gym (with ``REV`` in its history); bad arguments are a one-line error,
exit code 2.
"""

from __future__ import annotations

import io
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
from pathlib import Path

from ttc_gym.utils.cli import Parser, fail

ROOT = Path(__file__).resolve().parents[1]

CHILD = """
import time

start = time.perf_counter()
import json, sys
import gymnasium as gym
import numpy as np
import ttc_gym

decisions, rounds = int(sys.argv[1]), int(sys.argv[2])
env = gym.make("TrayCollab-v0").unwrapped
rng = np.random.default_rng(0)


def run(n, seed):
    env.reset(seed=seed)
    sim = wall = 0.0
    for _ in range(n):
        action = int(rng.choice(np.flatnonzero(env.action_masks())))
        before = env.data.time
        t0 = time.perf_counter()
        _, _, terminated, truncated, _ = env.step(action)
        wall += time.perf_counter() - t0
        sim += env.data.time - before
        if terminated or truncated:
            env.reset()
    return sim, wall


run(3, 99)  # warm-up: compilation and caches
start_s = time.perf_counter() - start
rates = []
for r in range(rounds):
    sim, wall = run(decisions, 1 + r)
    rates.append(sim / wall)
files = sorted(
    m.__file__ for n, m in list(sys.modules.items())
    if (n == "ttc_gym" or n.startswith("ttc_gym.")) and getattr(m, "__file__", None)
)
print(json.dumps({"package": ttc_gym.__file__, "files": files, "rates": rates, "start_s": start_s}))
"""
"""The measurement each process runs: argv decisions, rounds; prints JSON (the package it
imported, every ``ttc_gym`` module file it loaded, each round's simulated seconds per wall
second, and the seconds from its first import to the end of the warm-up)."""


def _extract_data(tar: tarfile.TarFile, into: Path) -> None:
    """Unpack an archive of plain files, folders and links inside it into ``into``. Every member
    is checked first, so that one that would land outside ``into`` (or is not a plain file, a
    folder or such a link) is refused before anything is written; then Python's ``"data"``
    filter is applied as well where this Python has it (3.12, and 3.8-3.11 from their 2023
    security releases). ``git archive`` writes no such member, but the check costs nothing."""
    root = into.resolve()
    for member in tar.getmembers():
        target = (root / member.name).resolve()
        link = (target.parent / member.linkname).resolve() if member.issym() else root
        if not (target.is_relative_to(root) and link.is_relative_to(root)) or not (
            member.isfile() or member.isdir() or member.issym()
        ):
            raise tarfile.TarError(f"refusing to extract {member.name!r} outside {into}")
    if hasattr(tarfile, "data_filter"):
        tar.extractall(into, filter="data")
    else:
        tar.extractall(into)  # every member was checked above


def extract(rev: str, into: Path) -> str:
    """``git archive rev`` of this checkout unpacked into ``into``; returns the commit's hash."""
    try:
        commit = subprocess.run(
            ["git", "-C", str(ROOT), "rev-parse", "--verify", "--quiet", f"{rev}^{{commit}}"],
            capture_output=True, text=True, check=False,
        )  # fmt: skip
    except FileNotFoundError:
        fail("perf_against needs git (REV is read from this checkout's history)")
    if commit.returncode != 0:
        if not (ROOT / ".git").exists():
            fail(f"perf_against needs a git checkout of ttc-gym; {ROOT} is not one")
        fail(f"REV must be a commit of this checkout's history, got {rev!r}")
    sha = commit.stdout.strip()
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", "--format=tar", sha], capture_output=True, check=True
    )
    with tarfile.open(fileobj=io.BytesIO(archive.stdout)) as tar:
        _extract_data(tar, into)
    # the installed package maps ttc_gym.assets (and .agents, .benchmarks) to this checkout's
    # top-level folders; the revision's own, beside its package, come first on its path
    for name in ("assets", "agents", "benchmarks"):
        inside = into / "ttc_gym" / name
        if (into / name).is_dir() and not inside.exists():
            inside.symlink_to(Path("..") / name, target_is_directory=True)
    return sha


def measure(pythonpath: Path | None, decisions: int, rounds: int, cold: bool = False) -> dict:
    """One fresh process running :data:`CHILD`, importing ``ttc_gym`` from ``pythonpath``
    (None: this checkout's package, as installed); ``cold``: with an empty Numba cache of its
    own (``NUMBA_CACHE_DIR``), so that it compiles every kernel it runs, as the first process
    of a new installation does."""
    env = dict(os.environ)
    if pythonpath is not None:
        env["PYTHONPATH"] = str(pythonpath) + os.pathsep + env.get("PYTHONPATH", "")
    with tempfile.TemporaryDirectory(prefix="ttc-gym-numba-") as cache:
        if cold:
            env["NUMBA_CACHE_DIR"] = cache
        done = subprocess.run(
            [sys.executable, "-c", CHILD, str(decisions), str(rounds)],
            capture_output=True, text=True, env=env, cwd=tempfile.gettempdir(), check=False,
        )  # fmt: skip
    if done.returncode != 0:
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        raise RuntimeError(f"the measurement failed ({pythonpath or 'this checkout'}): {last}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def main(argv: list[str] | None = None) -> dict:
    parser = Parser(description=__doc__.split("\n\n")[0])
    parser.add_argument("rev", help="the earlier revision (a commit, tag or branch)")
    parser.add_argument("--decisions", type=int, default=20, help="per round (default 20)")
    parser.add_argument("--rounds", type=int, default=3, help="per process, best kept (default 3)")
    parser.add_argument("--pairs", type=int, default=3, help="alternating pairs (default 3)")
    parser.add_argument(
        "--cold",
        action="store_true",
        help="each process with an empty Numba cache: compares the start-up (import to the end "
        "of the warm-up's 3 decisions, compilation included) as well",
    )
    args = parser.parse_args(argv)
    for name in ("decisions", "rounds", "pairs"):
        if getattr(args, name) < 1:
            fail(f"--{name} must be >= 1, got {getattr(args, name)}")
    with tempfile.TemporaryDirectory(prefix="ttc-gym-rev-") as tmp:
        sha = extract(args.rev, Path(tmp))
        print(f"this checkout against {args.rev} ({sha[:10]}): simulated s per wall s, best of")
        print(f"{args.rounds} rounds of {args.decisions} decisions, each in its own process")
        if args.cold:
            print("and the start-up of a process with an empty Numba cache (s; ratio: then/now)")
        head = f"{'pair':>4} {'this checkout':>14} {args.rev[:14]:>14} {'ratio':>7}"
        print(head + (f" {'start now':>10} {'then':>8} {'ratio':>7}" if args.cold else ""))
        pairs = []
        for k in range(args.pairs):
            now_run = measure(None, args.decisions, args.rounds, args.cold)
            then_run = measure(Path(tmp), args.decisions, args.rounds, args.cold)
            root = Path(tmp).resolve()
            mixed = [f for f in then_run["files"] if not Path(f).resolve().is_relative_to(root)]
            if mixed or not Path(then_run["package"]).resolve().is_relative_to(root):
                raise RuntimeError(f"{args.rev}'s process imported this checkout's {mixed}")
            now, then = max(now_run["rates"]), max(then_run["rates"])
            pair = {"now": now, "then": then, "ratio": now / then}
            line = f"{k + 1:>4} {now:>14.1f} {then:>14.1f} {now / then:>6.2f}x"
            if args.cold:
                start_now, start_then = now_run["start_s"], then_run["start_s"]
                pair.update(
                    start_now=start_now, start_then=start_then, start_ratio=start_then / start_now
                )
                line += f" {start_now:>10.1f} {start_then:>8.1f} {start_then / start_now:>6.2f}x"
            pairs.append(pair)
            print(line)
    ratios = sorted(p["ratio"] for p in pairs)
    median = statistics.median(ratios)
    print(f"ratio median {median:.2f}x [{ratios[0]:.2f}, {ratios[-1]:.2f}]")
    out = {"rev": sha, "pairs": pairs, "median": median}
    if args.cold:
        starts = sorted(p["start_ratio"] for p in pairs)
        out["start_median"] = median = statistics.median(starts)
        print(f"start-up ratio median {median:.2f}x [{starts[0]:.2f}, {starts[-1]:.2f}]")
    return out


if __name__ == "__main__":
    main()
