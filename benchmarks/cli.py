"""The ``ttc-gym`` command line: one door to the project's jobs.

    ttc-gym bench [...]           the shield benchmark suite      (ttc_gym.benchmarks.bench)
    ttc-gym paper eval1 [...]     the chapter's Evaluation I      (ttc_gym.benchmarks.paper_eval1)
    ttc-gym paper eval2 [...]     the chapter's Evaluation II     (ttc_gym.benchmarks.paper_eval2)
    ttc-gym render [...]          a PNG or an MP4 of an episode   (ttc_gym.benchmarks.render_cell)
    ttc-gym contacts [...]        contacts per shield, seeded     (ttc_gym.benchmarks.contacts_eval)
    ttc-gym stress [...]          every approach startles        (ttc_gym.benchmarks.startle_stress)
    ttc-gym falsify [...]         the worst hand motions found   (ttc_gym.benchmarks.falsify)
    ttc-gym perf safety           speed of the safety core        (ttc_gym.benchmarks.perf_safety)
    ttc-gym perf cell             the cell's tick vs raw physics  (ttc_gym.benchmarks.perf_cell)
    ttc-gym perf env              the env's tick vs raw physics   (ttc_gym.benchmarks.perf_env)
    ttc-gym perf timestep         fidelity and speed per timestep (ttc_gym.benchmarks.perf_timestep)
    ttc-gym perf eval1            Evaluation I vs bare NumPy      (ttc_gym.benchmarks.perf_eval1)
    ttc-gym perf against REV      the env vs an earlier revision  (ttc_gym.benchmarks.perf_against)
    ttc-gym train [...]           train learned planners          (ttc_gym.benchmarks.train_grid)
    ttc-gym evaluate [...]        evaluate a planner              (ttc_gym.agents.evaluate)

Each subcommand takes the options of the module it runs (``ttc-gym paper eval2 --help``).
It lives in ``benchmarks/`` because it composes every layer (DESIGN.md).
"""

from __future__ import annotations

import importlib
import os
import signal
import sys

COMMANDS = {
    ("bench",): "ttc_gym.benchmarks.bench",
    ("paper", "eval1"): "ttc_gym.benchmarks.paper_eval1",
    ("paper", "eval2"): "ttc_gym.benchmarks.paper_eval2",
    ("render",): "ttc_gym.benchmarks.render_cell",
    ("contacts",): "ttc_gym.benchmarks.contacts_eval",
    ("stress",): "ttc_gym.benchmarks.startle_stress",
    ("falsify",): "ttc_gym.benchmarks.falsify",
    ("perf", "safety"): "ttc_gym.benchmarks.perf_safety",
    ("perf", "cell"): "ttc_gym.benchmarks.perf_cell",
    ("perf", "env"): "ttc_gym.benchmarks.perf_env",
    ("perf", "timestep"): "ttc_gym.benchmarks.perf_timestep",
    ("perf", "eval1"): "ttc_gym.benchmarks.perf_eval1",
    ("perf", "against"): "ttc_gym.benchmarks.perf_against",
    ("train",): "ttc_gym.benchmarks.train_grid",
    ("evaluate",): "ttc_gym.agents.evaluate",
}


def _usage() -> str:
    rows = "\n".join(line for line in __doc__.splitlines() if line.strip().startswith("ttc-gym "))
    return (
        f"usage: ttc-gym COMMAND [options]\n\ncommands:\n{rows}\n\n"
        "'ttc-gym COMMAND --help' for each."
    )


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(_usage())
        return 0
    for key, module in COMMANDS.items():
        if tuple(argv[: len(key)]) == key:
            try:
                target = importlib.import_module(module)  # render_cell sets MUJOCO_GL=egl
            except ModuleNotFoundError as exc:
                return _missing_extra(" ".join(key), exc)
            try:
                code = target.main(argv[len(key) :])
            except ModuleNotFoundError as exc:  # imported on the way (torch for a model)
                return _missing_extra(" ".join(key), exc)
            return code if isinstance(code, int) else 0  # some mains return their results
    groups = sorted({k[0] for k in COMMANDS if len(k) > 1})
    if argv[0] in groups:
        subs = sorted(k[1] for k in COMMANDS if k[0] == argv[0])
        msg = f"'ttc-gym {argv[0]}' needs one of {subs}, got {argv[1:2] or 'nothing'}"
    else:
        msg = f"unknown command {argv[0]!r}; commands: {sorted({k[0] for k in COMMANDS})}"
    print(f"error: {msg}", file=sys.stderr)
    return 2


EXTRAS = {  # the optional dependency a module comes with (pyproject.toml)
    "scipy": "bench", "scikit_posthocs": "bench", "matplotlib": "bench", "tqdm": "bench",
    "cma": "bench", "imageio": "bench", "imageio_ffmpeg": "bench", "ray": "ray", "torch": "rl",
    "stable_baselines3": "rl", "sb3_contrib": "rl", "yaml": "rl", "tensorboard": "rl",
}  # fmt: skip


def _missing_extra(command: str, exc: ModuleNotFoundError) -> int:
    """One line saying which extra a command needs, instead of an ImportError's traceback."""
    name = (exc.name or "").split(".")[0]
    extra = EXTRAS.get(name)
    if extra is None:
        raise exc
    print(
        f"error: 'ttc-gym {command}' needs the {extra!r} extra (module {name!r} is missing): "
        f"pip install 'ttc-gym[{extra}]' (from a checkout: pip install -e '.[{extra}]')",
        file=sys.stderr,
    )
    return 2


def exit_with(code: int) -> None:
    """End the process with ``code``. After an interrupt (130) further Ctrl-Cs are ignored:
    the run has already ended, and the interpreter's exit must not be broken into."""
    if code == 130:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
    sys.exit(code)


def entry() -> None:
    """The console script."""
    try:
        code = main()
        sys.stdout.flush()
    except BrokenPipeError:  # the reader went away (``ttc-gym --help | head``): no traceback
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        code = 141  # as a shell reports a process ended by SIGPIPE
    exit_with(code)


if __name__ == "__main__":
    entry()
