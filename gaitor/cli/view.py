"""Watch a controller walk GaitorPallet-v0 live, in a window.

    python scripts/view.py --controller expert
    python scripts/view.py --controller gaitor --terrain flat --gait crawl --speed 0.15
    python scripts/view.py --controller expert --seed 4  # the evaluation's course of seed 4

The window is ``dm_control.viewer`` where dm-control is installed (``pip install -e ".[dm]"``;
the env through :class:`~gaitor_env.dm_env_adapter.GaitorDmEnv`, the controller as the
viewer's policy), else MuJoCo's passive viewer (``--viewer`` chooses). Courses are drawn from
``--seed`` as the evaluation draws them (``--terrain FILE.json`` for a fixed one, ``--terrain
flat`` for flat ground); the command is the gait's evaluation command, at ``--speed`` if
given. In dm_control's viewer an episode's end stops the run until Backspace restarts it (on
a random course, the next one the env draws); the passive viewer starts the next episode
itself, in a new window where the course changes. Without a display the script says what to
do instead and exits with code 1.
"""

from __future__ import annotations

import argparse
import os
import shlex
import sys
import time
import warnings
from collections.abc import Callable
from typing import Literal, get_args

from expert.rl_footstep import PLANNER_NAMES
from gaitor.cli.evaluate import ControllerName, course_override, policy_factory
from gaitor_env.arguments import float_in, non_negative_int
from gaitor_env.commands import COMMAND_HIGH, COMMAND_LOW
from gaitor_env.constants import CONTROL_DT_S
from gaitor_env.gaits import GAIT_NAMES, GAIT_TABLE
from gaitor_env.policy import Policy
from gaitor_env.rendering import display_available

ViewerName = Literal["auto", "dm_control", "mujoco"]
FRAME_TICKS = 8
"""Control ticks between two frames of the passive viewer (50 frames per second)."""
NO_DISPLAY = """\
view.py: there is no display here (DISPLAY and WAYLAND_DISPLAY are unset), and the live viewer
needs a window. What to do instead:
  - run it on a machine with a screen, or over `ssh -X` (X forwarding);
  - or give it a virtual screen: `xvfb-run -a python scripts/view.py {args}`;
  - or record without a window: `MUJOCO_GL=egl python scripts/demo.py` writes figures and a GIF,
    and `python scripts/evaluate.py --controller {controller}` prints the numbers."""
NO_WINDOW = """\
view.py: cannot open a window on the display {display!r} (GLFW does not start there). Check
that the display is reachable (e.g. `xdpyinfo`), or see `python scripts/view.py --help`."""


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line's options (``argv``: default ``sys.argv[1:]``)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--controller", choices=get_args(ControllerName), default="expert")
    p.add_argument("--terrain", default=None,
                   help="course JSON, 'flat', or omit for the course of --seed")
    p.add_argument("--seed", type=non_negative_int, default=0,
                   help="seed of the first episode (course, start noise); later ones go on")
    p.add_argument("--gait", choices=sorted(GAIT_NAMES), default="trot")
    p.add_argument("--speed", type=float_in(COMMAND_LOW[0], COMMAND_HIGH[0], "m/s"),
                   default=None, help="forward speed [m/s] (default: the gait's evaluation "
                                      "speed)")
    p.add_argument("--planner", choices=PLANNER_NAMES, default="auto",
                   help="footstep planner of the expert (auto: rl when its weights are shipped)")
    p.add_argument("--checkpoint", default=None, help="Gaitor weights (default: shipped)")
    p.add_argument("--viewer", choices=get_args(ViewerName), default="auto",
                   help="auto: dm_control's viewer where dm-control is installed, else MuJoCo's")
    args = p.parse_args(argv)
    # what the evaluation's helpers also read
    args.friction, args.policy_config, args.expert_config = None, None, None
    try:
        args.course = course_override(args)
    except (OSError, TypeError, ValueError) as err:
        p.error(f"argument --terrain: {err}")
    return args


def command_of(args: argparse.Namespace) -> dict[str, float]:
    """The gait's evaluation command, at ``--speed`` where given."""
    command = dict(GAIT_TABLE[args.gait].evaluation_command)
    if args.speed is not None:
        command["vx"] = args.speed
    return command


class ViewerPolicy:
    """A controller as a ``dm_control.viewer`` policy: a ``dm_env.TimeStep`` in, the (36,)
    action out; a FIRST step (and :meth:`reset`, the viewer's restart) starts a new episode."""

    def __init__(self, controller: Policy):
        self.controller = controller

    def __call__(self, time_step) -> object:
        if time_step.first():
            self.controller.reset()
        return self.controller.act(time_step.observation)

    def reset(self) -> None:
        self.controller.reset()


def window_problem(argv: list[str], controller: str) -> str | None:
    """Why no viewer window can open here (the message to print, which repeats the command
    line ``argv`` and the ``controller``), or None."""
    if not display_available():
        return NO_DISPLAY.format(args=shlex.join(argv), controller=controller)
    import glfw

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GLFW warns as well as failing
        started = glfw.init()
    return None if started else NO_WINDOW.format(display=os.environ.get("DISPLAY", ""))


def run_passive(env, policy: ViewerPolicy, launch: Callable, sleep: Callable = time.sleep,
                frame_ticks: int = FRAME_TICKS) -> int:
    """Drive ``env`` (a GaitorDmEnv) with ``policy`` in MuJoCo's passive viewer (``launch``:
    ``mujoco.viewer.launch_passive``) at real time until the window closes; a new course
    (a new model) opens a new window. Returns the number of control ticks run."""
    step, ticks = env.reset(), 0
    while True:
        scene = env.gym_env.unwrapped.scene
        data = scene.data
        with launch(scene.model, data) as viewer:
            start = time.perf_counter()
            while viewer.is_running() and env.gym_env.unwrapped.scene.data is data:
                step = env.reset() if step.last() else env.step(policy(step))
                ticks += 1
                if ticks % frame_ticks == 0:
                    viewer.sync()
                    sleep(max(0.0, start + ticks * CONTROL_DT_S - time.perf_counter()))
            if not viewer.is_running():
                return ticks


def pick_viewer(choice: ViewerName) -> ViewerName:
    """``choice``, with "auto" resolved: dm_control where it imports, else mujoco."""
    if choice != "auto":
        return choice
    try:
        import dm_control.viewer  # noqa: F401
    except ImportError:
        return "mujoco"
    return "dm_control"


def main(argv: list[str] | None = None) -> int:
    """Show the controller the command line asks for; the exit code (1: no window here)."""
    argv = sys.argv[1:] if argv is None else argv
    args = parse_args(argv)
    problem = window_problem(argv, args.controller)
    if problem:
        print(problem, file=sys.stderr)
        return 1
    from gaitor_env.dm_env_adapter import GaitorDmEnv

    make_controller, label = policy_factory(args.controller, args)
    policy = ViewerPolicy(make_controller())
    env = GaitorDmEnv(seed=args.seed, terrain=args.course, command=command_of(args))
    title = f"Gaitor: {label}, {args.gait}"
    if pick_viewer(args.viewer) == "dm_control":
        from dm_control import viewer

        viewer.launch(lambda: env, policy=policy, title=title)
    else:
        from mujoco import viewer

        run_passive(env, policy, viewer.launch_passive)
    env.close()
    return 0


__all__ = ["ViewerPolicy", "command_of", "main", "parse_args", "pick_viewer", "run_passive",
           "window_problem"]
