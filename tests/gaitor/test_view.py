"""scripts/view.py: headless it says what to do and exits 1 without a traceback; with a window
the controller drives the env through dm_control's viewer or MuJoCo's passive viewer."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gaitor.cli import view
from gaitor.cli.view import ViewerPolicy, command_of, parse_args, run_passive
from gaitor_env import constants as C
from gaitor_env.action import encode_action
from gaitor_env.policy import Policy
from gaitor_env.terrain import TerrainSpec

ROOT = Path(__file__).resolve().parents[2]
QUICK = {"settle_seconds": 0.05, "start_settle_seconds": 0.0, "max_episode_steps": 8}


class Stand(Policy):
    """Holds the nominal stance; counts its resets and ticks."""

    def __init__(self):
        self.resets, self.ticks = 0, 0

    def reset(self):
        self.resets += 1

    def act(self, obs):
        self.ticks += 1
        return encode_action(C.NOMINAL_JOINT_POS, np.zeros(12), np.zeros(12))


class FakeViewer:
    """MuJoCo's passive viewer handle, closed by the user after ``frames`` frames."""

    def __init__(self, model, data, frames):
        self.model, self.data, self.frames, self.synced = model, data, frames, 0

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def is_running(self):
        return self.synced < self.frames

    def sync(self):
        self.synced += 1


def dm_env_of(**kwargs):
    from gaitor_env.dm_env_adapter import GaitorDmEnv

    return GaitorDmEnv(seed=0, **QUICK, **kwargs)


@pytest.mark.parametrize("extra", [[], ["--viewer", "mujoco", "--terrain", "flat"]])
def test_headless_it_says_what_to_do_and_exits_1_cleanly(extra):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    env["PYTHONPATH"] = str(ROOT)
    done = subprocess.run([sys.executable, "scripts/view.py", "--controller", "expert", *extra],
                          cwd=ROOT, env=env, capture_output=True, text=True, timeout=120)
    assert done.returncode == 1 and done.stdout == ""
    assert done.stderr.startswith("view.py: there is no display here (DISPLAY and "
                                  "WAYLAND_DISPLAY are unset)")
    assert f"xvfb-run -a python scripts/view.py {' '.join(['--controller', 'expert', *extra])}" \
        in done.stderr
    assert "Traceback" not in done.stderr


def test_an_unreachable_display_is_named(monkeypatch):
    monkeypatch.setenv("DISPLAY", ":77")
    glfw = pytest.importorskip("glfw")
    monkeypatch.setattr(glfw, "init", lambda: False)
    assert view.window_problem([], "expert").startswith(
        "view.py: cannot open a window on the display ':77'")


def test_arguments_reuse_the_evaluations_choices():
    args = parse_args(["--controller", "gaitor", "--terrain", "flat", "--gait", "crawl",
                       "--speed", "0.15"])
    assert args.course == TerrainSpec.flat().to_dict()
    assert command_of(args) == {"vx": 0.15, "gait": 0.0}
    assert command_of(parse_args([])) == {"vx": 0.5, "gait": 1.0}  # trot's evaluation command
    with pytest.raises(SystemExit) as caught:
        parse_args(["--speed", "nan"])
    assert caught.value.code == 2


def test_the_viewer_policy_starts_a_new_episode_on_first_steps():
    controller = Stand()
    policy = ViewerPolicy(controller)
    env = dm_env_of(terrain=TerrainSpec.flat())
    step = env.reset()
    for _ in range(3):
        step = env.step(policy(step))
    assert (controller.resets, controller.ticks) == (1, 3)
    policy.reset()  # the viewer's restart
    assert controller.resets == 2


def test_dm_controls_runtime_runs_the_expert_in_the_adapter():
    pytest.importorskip("dm_control")
    from dm_control.viewer import runtime

    from expert import ExpertController
    from gaitor_env.dm_env_adapter import GaitorDmEnv

    env = GaitorDmEnv(seed=0, terrain=TerrainSpec.flat(), command={"vx": 0.5, "gait": 1.0},
                      settle_seconds=0.05)
    run = runtime.Runtime(env, ViewerPolicy(ExpertController(gait="trot")))
    run.simulation_time_budget = 0.1
    run.tick(0.1, paused=False)  # what the viewer's window does every frame: 0.1 s of walking
    assert run.state == runtime.State.RUNNING and run.last_action is not None
    assert env.gym_env.unwrapped._ticks == pytest.approx(0.1 / C.CONTROL_DT_S, abs=1)
    assert env.last_info["termination_reason"] == ""
    assert env.physics.data.ptr is env.gym_env.unwrapped.scene.data


def test_the_passive_viewer_runs_until_its_window_closes():
    env = dm_env_of(terrain=TerrainSpec.flat())
    windows = []

    def launch(model, data):
        windows.append(FakeViewer(model, data, frames=3))
        return windows[-1]

    ticks = run_passive(env, ViewerPolicy(Stand()), launch, sleep=lambda s: None, frame_ticks=4)
    assert ticks == 12 and len(windows) == 1 and windows[0].synced == 3
    assert windows[0].data is env.gym_env.unwrapped.scene.data


def test_a_new_course_opens_a_new_passive_window():
    env = dm_env_of()  # a random course each episode: a new model after 8 ticks
    windows = []

    def launch(model, data):
        windows.append(FakeViewer(model, data, frames=3))
        return windows[-1]

    ticks = run_passive(env, ViewerPolicy(Stand()), launch, sleep=lambda s: None,
                        frame_ticks=4)
    # Each window shows one 8-tick episode (2 frames) until the fourth, closed after 3 frames.
    assert ticks == 36 and [w.synced for w in windows] == [2, 2, 2, 3]
    assert len({id(w.data) for w in windows}) == 4


def test_main_hands_the_env_and_the_controller_to_dm_controls_viewer(monkeypatch):
    viewer = pytest.importorskip("dm_control.viewer")
    calls = {}
    monkeypatch.setattr(view, "window_problem", lambda argv, controller: None)
    monkeypatch.setattr(viewer, "launch", lambda loader, policy, title: calls.update(
        env=loader(), policy=policy, title=title))
    assert view.main(["--controller", "expert", "--terrain", "flat", "--viewer",
                      "dm_control"]) == 0
    assert calls["title"] == "Gaitor: expert (rl footsteps), trot"
    assert isinstance(calls["policy"], ViewerPolicy)
    first = calls["env"].reset()
    assert first.first() and first.observation["command"][0] == 0.5
