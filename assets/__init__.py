"""Data package: the MJCF of the cell and the Gen3, and the replay sample (installed as
``ttc_gym.assets``; read through :func:`ttc_gym.utils.resources.data_path`)."""
