"""Gymnasium environments: ``TrayCollab-v0`` (registered when ``ttc_gym`` is imported)."""

from ttc_gym.envs.tray_collab import TrayCollabEnv

__all__ = ["TrayCollabEnv"]
