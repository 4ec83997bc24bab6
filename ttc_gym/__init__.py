"""ttc-gym: safety stops for close human-robot collaboration (TTC, ISO/TS 15066, Fuzzy ISO).

Importing the package registers the Gymnasium environment ``TrayCollab-v0``
(``gym.make("TrayCollab-v0")``; ``gym.make("ttc_gym:TrayCollab-v0")`` imports it for you).

It does so without importing Gymnasium: ``import ttc_gym.safety`` on a robot's control loop
loads NumPy and the standard library only, and works where Gymnasium is not installed. When
Gymnasium is already imported the environment is registered at once; otherwise it is registered
the moment Gymnasium's import completes (a post-import hook on ``sys.meta_path`` that removes
itself). The environment's module (and MuJoCo) is imported when the environment is made.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys

__version__ = "0.1.0"

ENV_IDS = ("TrayCollab-v0",)


def register_envs() -> None:
    """Register ``TrayCollab-v0`` in Gymnasium's registry (idempotent)."""
    from gymnasium.envs.registration import register, registry

    if "TrayCollab-v0" not in registry:
        register(id="TrayCollab-v0", entry_point="ttc_gym.envs.tray_collab:TrayCollabEnv")


class _RegisterWhenGymnasiumLoads(importlib.abc.MetaPathFinder):
    """Finds nothing itself: on the import of ``gymnasium`` it asks the other finders for the
    real module and wraps its loader so that :func:`register_envs` runs right after it."""

    def find_spec(self, fullname, path=None, target=None):
        if fullname != "gymnasium":
            return None
        sys.meta_path.remove(self)  # once, and never in the way of the real finders
        spec = importlib.machinery.PathFinder.find_spec(fullname, path)
        if spec is None or spec.loader is None:
            return spec  # not installed: the import fails as it would without us
        spec.loader = _ThenRegister(spec.loader)
        return spec


class _ThenRegister(importlib.abc.Loader):
    def __init__(self, loader) -> None:
        self._loader = loader

    def create_module(self, spec):
        return self._loader.create_module(spec)

    def exec_module(self, module) -> None:
        self._loader.exec_module(module)
        register_envs()

    def __getattr__(self, name):  # get_resource_reader, is_package, ... of the real loader
        return getattr(self._loader, name)


if "gymnasium" in sys.modules:
    register_envs()
elif not any(isinstance(f, _RegisterWhenGymnasiumLoads) for f in sys.meta_path):
    sys.meta_path.insert(0, _RegisterWhenGymnasiumLoads())
