"""Views taken once, and taken again in a copy.

The 100 Hz tick reads and writes MuJoCo's arrays through views taken once (an attribute of
``MjData`` makes a new view at each read, about 0.3 us; MuJoCo's arrays stay where they are for
the life of the data), and through views of arrays of its own. ``copy.deepcopy`` (of the env,
for planning by rollouts) and pickle copy a view as an array of its own, which the tick would
then write instead of the data: :class:`LinkedViews` drops the views from a copy's state and
takes them again from the copy's own arrays.
"""

from __future__ import annotations

__all__ = ["LinkedViews"]


class LinkedViews:
    """Mixin: ``_VIEWS`` names the attributes that are views; ``_link()`` takes them (the
    class's ``__init__`` calls it once its arrays exist)."""

    _VIEWS: tuple[str, ...] = ()

    def _link(self) -> None:
        raise NotImplementedError

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        for name in self._VIEWS:
            del state[name]
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._link()
