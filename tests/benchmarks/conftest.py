"""Fixtures shared by the benchmark tests."""

import pytest

from tests.benchmarks.ray_cluster import start_ray_cluster


@pytest.fixture(scope="session")
def ray_cluster(tmp_path_factory):
    """(address, environment, base folder) of a local two-CPU Ray head node under token
    authentication, shared by the session's Ray tests."""
    yield from start_ray_cluster(tmp_path_factory)
