"""Headless rendering: without MUJOCO_GL and without a display, render() takes EGL, then OSMesa,
or raises an error that names MUJOCO_GL."""

import json
import os
import subprocess
import sys
from pathlib import Path

import mujoco
import pytest

from gaitor_env import rendering
from gaitor_env.rendering import HEADLESS_BACKENDS, RenderingUnavailable, make_renderer

ROOT = Path(__file__).resolve().parents[2]
RENDER_ONCE = """
import json, sys
import gymnasium as gym
import gaitor_env
from gaitor_env.rendering import RenderingUnavailable
env = gym.make(gaitor_env.ENV_ID, render_mode="rgb_array", render_width=64, render_height=48)
env.reset(seed=0)
try:
    frame = env.render()
except RenderingUnavailable as err:
    print(json.dumps({"error": str(err)}))
    sys.exit()
print(json.dumps({"backend": env.unwrapped.render_backend, "shape": list(frame.shape),
                  "dtype": str(frame.dtype), "pixels": frame.tobytes().hex()}))
env.close()
"""


def render_in_subprocess(**environ) -> dict:
    """Render one frame in a fresh interpreter whose environment has no display, no
    MUJOCO_GL and no PYOPENGL_PLATFORM, plus ``environ``."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.update(environ, PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", RENDER_ONCE], env=env, capture_output=True,
                          text=True, timeout=120, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.fixture
def headless(monkeypatch):
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "MUJOCO_GL"):
        monkeypatch.delenv(name, raising=False)


@pytest.fixture
def model():
    return mujoco.MjModel.from_xml_string("<mujoco><worldbody><geom size='1'/></worldbody>"
                                          "</mujoco>")


def test_without_display_or_mujoco_gl_render_picks_a_headless_backend_or_names_mujoco_gl():
    answer = render_in_subprocess()
    if "error" in answer:  # a machine with neither EGL nor OSMesa
        assert "MUJOCO_GL" in answer["error"] and "egl:" in answer["error"]
        return
    assert answer["backend"] in HEADLESS_BACKENDS
    assert answer["shape"] == [48, 64, 3] and answer["dtype"] == "uint8"
    assert len(set(bytes.fromhex(answer["pixels"]))) > 10  # a picture, not a blank buffer


def test_the_headless_egl_frame_equals_mujocos_own_renderer_on_egl():
    ours = render_in_subprocess()
    if ours.get("backend") != "egl":
        pytest.skip("EGL does not start here")
    theirs = render_in_subprocess(MUJOCO_GL="egl")  # mujoco.Renderer, the backend chosen
    assert theirs["backend"] == "egl"
    assert ours["pixels"] == theirs["pixels"]


def test_the_first_headless_backend_that_starts_is_taken(headless, model):
    tried = []

    def build(model, height, width, backend):
        tried.append(backend)
        if backend == "egl":
            raise ImportError("libEGL.so.1: cannot open shared object file")
        return f"{backend} {height}x{width}"

    assert make_renderer(model, 48, 64, headless=build) == ("osmesa 48x64", "osmesa")
    assert tried == ["egl", "osmesa"]


def test_no_headless_backend_raises_an_error_naming_mujoco_gl_and_each_answer(headless, model):
    def build(model, height, width, backend):
        raise RuntimeError(f"no {backend} here")

    with pytest.raises(RenderingUnavailable) as caught:
        make_renderer(model, 48, 64, headless=build)
    message = str(caught.value)
    assert "MUJOCO_GL is unset" in message and "MUJOCO_GL=egl or MUJOCO_GL=osmesa" in message
    assert "egl: RuntimeError: no egl here; osmesa: RuntimeError: no osmesa here" in message


def test_a_chosen_backend_that_fails_names_mujoco_gl(monkeypatch, model):
    monkeypatch.setenv("MUJOCO_GL", "osmesa")

    def fail(*args, **kwargs):
        raise mujoco.FatalError("an OpenGL platform library has not been loaded")

    monkeypatch.setattr(rendering.mujoco, "Renderer", fail)
    with pytest.raises(RenderingUnavailable, match="failed with MUJOCO_GL=osmesa: an OpenGL"):
        make_renderer(model, 48, 64)

