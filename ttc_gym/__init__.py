"""ttc-gym: safety stops for close human-robot collaboration (TTC, ISO/TS 15066, Fuzzy ISO).

Importing the package registers the Gymnasium environment ``TrayCollab-v0``
(``gym.make("TrayCollab-v0")``; ``gym.make("ttc_gym:TrayCollab-v0")`` imports it for you).
Registration needs only Gymnasium's registry: the environment's module (and MuJoCo) is imported
when the environment is made.
"""

__version__ = "0.1.0"


def _register_envs() -> None:
    from gymnasium.envs.registration import register, registry

    if "TrayCollab-v0" not in registry:
        register(id="TrayCollab-v0", entry_point="ttc_gym.envs.tray_collab:TrayCollabEnv")


_register_envs()
