"""MuJoCo's interactive viewer, opened only where there is a display.

Without one, GLFW's failure inside the viewer ends the Python interpreter (no exception).
:func:`open_viewer` asks GLFW first, in this process and harmlessly, and raises instead.
"""

from __future__ import annotations

import warnings


def open_viewer(model, data):
    """``mujoco.viewer.launch_passive(model, data)``, or ``RuntimeError`` when no display can be
    opened (``render_mode="rgb_array"`` works without one)."""
    import glfw  # MuJoCo's own dependency

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", glfw.GLFWError)
        errors: list[str] = []
        glfw.set_error_callback(lambda code, text: errors.append(text.decode(errors="replace")))
        ready = glfw.init()
        glfw.set_error_callback(None)
    if not ready:
        why = errors[-1] if errors else "GLFW could not be initialised"
        raise RuntimeError(
            f"render_mode='human' needs a display: {why}; use render_mode='rgb_array' to get "
            "frames without one"
        )
    import mujoco.viewer

    try:
        return mujoco.viewer.launch_passive(model, data)
    except Exception as exc:
        raise RuntimeError(f"render_mode='human' needs a display: {exc}") from None
