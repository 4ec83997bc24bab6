"""Where the installed package keeps its data files: the MJCF, the replay sample, the shipped
planner models.

The repository keeps them at its top (``assets/``, ``agents/models/``); the distribution installs
those folders as the packages ``ttc_gym.assets`` and ``ttc_gym.agents`` (see ``pyproject.toml``),
so :mod:`importlib.resources` finds them in an editable checkout and in an installed wheel alike.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path


def data_path(package: str, *parts: str) -> Path:
    """A data file (or folder) of ``package`` as a real path on disk.

    MuJoCo reads MJCF by file name and resolves ``<include>`` beside it, so the package must be
    installed as files (a wheel unpacked into site-packages, or a checkout), not a zip archive.

    Raises:
        FileNotFoundError: the file is not there (the message names it and the package).
    """
    root = resources.files(package)
    if not isinstance(root, Path):
        raise FileNotFoundError(
            f"{package}'s data files are not on disk ({root!r}); install ttc-gym unzipped"
        )
    path = root.joinpath(*parts)
    if not path.exists():
        raise FileNotFoundError(f"{'/'.join(parts)} is missing from {package} ({path})")
    return path
