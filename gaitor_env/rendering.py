"""Offscreen rendering of the env, with an OpenGL backend that works where the env runs.

MuJoCo picks its OpenGL backend from ``MUJOCO_GL`` once, when ``mujoco`` is imported, and takes
GLFW when it is unset; GLFW needs a display. :func:`make_renderer` keeps MuJoCo's choice where
``MUJOCO_GL`` is set or a display exists, and otherwise tries EGL, then OSMesa, itself (as the
variable would have chosen them), or raises :class:`RenderingUnavailable`, which names
``MUJOCO_GL``.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable

import mujoco
import numpy as np

from gaitor_env.errors import GaitorEnvError

HEADLESS_BACKENDS = ("egl", "osmesa")
"""The backends tried, in this order, without ``MUJOCO_GL`` and without a display."""
MAX_GEOMS = 10_000  # as mujoco.Renderer's default


class RenderingUnavailable(GaitorEnvError):
    """No OpenGL backend could create an offscreen context here."""


def display_available() -> bool:
    """Whether a window (GLFW, MuJoCo's interactive viewer) can open here."""
    if sys.platform.startswith("linux"):
        return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
    return True


def _context_class(backend: str) -> type:
    """MuJoCo's GLContext class of ``backend`` ("egl" or "osmesa"). Importing it sets
    ``PYOPENGL_PLATFORM`` (ImportError where it already names another platform); a failed
    import leaves the variable as it was, so that the next backend can be tried."""
    before = os.environ.get("PYOPENGL_PLATFORM")
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        else:
            from mujoco.osmesa import GLContext
    except BaseException:
        if before is None:
            os.environ.pop("PYOPENGL_PLATFORM", None)
        raise
    return GLContext


class HeadlessRenderer:
    """``mujoco.Renderer``'s RGB path on a GL context of a chosen backend: the same calls
    (scene update, ``mjr_render``, ``mjr_readPixels``, vertical flip), so the same pixels.

    Args:
        model: the model to draw.
        height, width: image size [px], within the model's offscreen buffer.
        backend: "egl" or "osmesa".
        context_class: the GL context class (default: MuJoCo's one of ``backend``).
    """

    def __init__(self, model: mujoco.MjModel, height: int, width: int, backend: str,
                 context_class: type | None = None):
        self._mjr = None
        self._gl = (context_class or _context_class(backend))(width, height)
        self._gl.make_current()
        self._model = model
        self._scene = mujoco.MjvScene(model, maxgeom=MAX_GEOMS)
        self._option = mujoco.MjvOption()
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._mjr = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._mjr)

    def update_scene(self, data: mujoco.MjData, camera: mujoco.MjvCamera) -> None:
        mujoco.mjv_updateScene(self._model, data, self._option, None, camera,
                               mujoco.mjtCatBit.mjCAT_ALL.value, self._scene)

    def render(self) -> np.ndarray:
        """(height, width, 3) uint8 RGB image of the last :meth:`update_scene`."""
        if self._mjr is None:
            raise RuntimeError("render cannot be called after close")
        self._gl.make_current()
        pixels = np.empty((self._rect.height, self._rect.width, 3), dtype=np.uint8)
        mujoco.mjr_render(self._rect, self._scene, self._mjr)
        mujoco.mjr_readPixels(pixels, None, self._rect, self._mjr)
        return np.flipud(pixels).copy()

    def close(self) -> None:
        """Free the MuJoCo render context (on its GL context), then the GL context."""
        if getattr(self, "_mjr", None) is not None:
            with self._gl.as_current():
                self._mjr.free()
            self._mjr = None
        if getattr(self, "_gl", None) is not None:
            self._gl.free()
            self._gl = None

    def __del__(self) -> None:
        self.close()


def make_renderer(model: mujoco.MjModel, height: int, width: int,
                  headless: Callable[[mujoco.MjModel, int, int, str], object] = HeadlessRenderer
                  ) -> tuple[object, str]:
    """An offscreen renderer (``update_scene(data, camera)``, ``render()``, ``close()``) of
    ``height`` x ``width`` [px] and the name of its backend ("glfw", "egl", "osmesa", or
    ``MUJOCO_GL``'s value); ``headless`` builds one for a backend name (tests inject it).

    Raises:
        RenderingUnavailable: naming ``MUJOCO_GL`` and what each backend answered, when no
            backend can create a context.
    """
    chosen = os.environ.get("MUJOCO_GL", "").strip()
    if chosen or display_available():
        try:
            renderer = mujoco.Renderer(model, height, width)
        except Exception as err:  # mujoco.FatalError, ImportError, PyOpenGL's errors
            where = f"MUJOCO_GL={chosen}" if chosen else "MUJOCO_GL unset (GLFW, on the display)"
            raise RenderingUnavailable(
                f"offscreen rendering failed with {where}: {err}; set MUJOCO_GL=egl or "
                "MUJOCO_GL=osmesa (before mujoco is imported) to choose another backend"
            ) from err
        return renderer, chosen.lower() or "glfw"
    answers = []
    for backend in HEADLESS_BACKENDS:
        try:
            return headless(model, height, width, backend), backend
        except Exception as err:  # a missing library or a context that does not start
            answers.append(f"{backend}: {type(err).__name__}: {err}")
    raise RenderingUnavailable(
        "offscreen rendering needs OpenGL: there is no display and MUJOCO_GL is unset, and no "
        f"headless backend started ({'; '.join(answers)}). Install EGL (e.g. libegl1) or "
        "OSMesa (libosmesa6) and set MUJOCO_GL=egl or MUJOCO_GL=osmesa before mujoco is "
        "imported, or run where there is a display")


__all__ = ["HEADLESS_BACKENDS", "HeadlessRenderer", "RenderingUnavailable", "display_available",
           "make_renderer"]
