"""A throw-away local Ray cluster for the tests that run work on Ray (the suite's and the
falsification's), started once per test session by the ``ray_cluster`` fixture
(``tests/benchmarks/conftest.py``)."""

import contextlib
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ray_env(home: Path, token: Path | None) -> dict[str, str]:
    """The environment of a throw-away Ray cluster and its clients: token authentication on
    (Ray 2.61's default, set explicitly), the token in a file of the test's own, and a home
    folder of the test's own, so that nothing is read from or written to the user's ``~``."""
    env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
    env |= {"HOME": str(home), "RAY_AUTH_MODE": "token", "RAY_USAGE_STATS_ENABLED": "0"}
    if token is not None:
        env["RAY_AUTH_TOKEN_PATH"] = str(token)
    return env


def start_ray_cluster(tmp_path_factory):
    """A local Ray head node with two CPUs under token authentication, and the environment its
    clients need. ``ray start --block`` runs in a process group of its own, which is ended at
    the end: no other Ray cluster on the machine is touched (no ``ray stop``)."""
    ray_bin = Path(sys.executable).with_name("ray")
    if not ray_bin.exists():
        pytest.fail("the test extra installs Ray; its 'ray' command is missing")
    base = tmp_path_factory.mktemp("ray")
    (base / "home").mkdir()
    token = base / "auth_token"
    token.write_text(secrets.token_hex(32))  # what `ray get-auth-token --generate` makes
    token.chmod(0o600)
    env = ray_env(base / "home", token)
    port = _free_port()
    temp = tempfile.mkdtemp(prefix="ray", dir="/tmp")  # Ray's socket paths must stay short
    start = [
        str(ray_bin),
        "start",
        "--head",
        "--block",
        "--num-cpus=2",
        f"--port={port}",
        "--include-dashboard=false",
        "--disable-usage-stats",
        f"--temp-dir={temp}",
    ]
    log = open(base / "ray_start.log", "w")  # noqa: SIM115 (closed below)
    head = subprocess.Popen(start, env=env, stdout=log, stderr=log, start_new_session=True)
    address = f"127.0.0.1:{port}"
    try:
        status = [str(ray_bin), "status", f"--address={address}"]
        deadline = time.monotonic() + 120
        while subprocess.run(status, env=env, capture_output=True).returncode != 0:
            if head.poll() is not None or time.monotonic() > deadline:
                pytest.fail(f"ray start failed: {(base / 'ray_start.log').read_text()[-2000:]}")
            time.sleep(0.5)
        yield address, env, base
    finally:
        for sig, wait_s in ((signal.SIGTERM, 5), (signal.SIGKILL, 20)):
            with contextlib.suppress(ProcessLookupError):
                os.killpg(head.pid, sig)
            try:
                head.wait(timeout=wait_s)
                break
            except subprocess.TimeoutExpired:
                continue
        with contextlib.suppress(ProcessLookupError):
            os.killpg(head.pid, signal.SIGKILL)  # the raylet's workers, if any lingered
        log.close()
        shutil.rmtree(temp, ignore_errors=True)
