"""Task planners that act in ``TrayCollab-v0``: scripted baselines and RL planners."""
