"""The controllers use no privileged information: their actions are a function of the env's
observations alone. A run on slippery ground is recorded; a fresh process, in which no
simulator exists, replays the observations into a fresh controller and must give the same
actions, bit for bit. A controller that reads the simulator's true friction fails the check."""

import subprocess
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest

import gaitor_env
from gaitor_env.terrain import RandomCourseConfig

TICKS = 200  # 0.5 s: the first steps
FRICTION = 0.5

CONTROLLERS = textwrap.dedent('''
    import gc

    from expert.controller import ExpertController
    from gaitor_env.pallet_env import GaitorPalletEnv


    class FrictionReadingExpert(ExpertController):
        """Cheats: scales its feed-forward torques by the true ground friction of the live
        env it finds among the process's objects (1 where there is none)."""

        def act(self, obs):
            envs = [e for e in gc.get_objects() if isinstance(e, GaitorPalletEnv)]
            mu = float(envs[0].terrain.friction) if envs else 1.0
            action = super().act(obs)
            action[24:] *= 0.5 + 0.5 * mu
            return action


    def make(name):
        if name == "expert":
            return ExpertController(gait="trot")
        if name == "gaitor":
            from gaitor.policy import GaitorPolicy
            return GaitorPolicy.load()
        return FrictionReadingExpert(gait="trot")
''')

REPLAY = textwrap.dedent('''
    import sys

    import numpy as np

    namespace = {}
    exec(compile(open(sys.argv[1]).read(), "controllers", "exec"), namespace)
    data = np.load(sys.argv[3])
    keys = [k for k in data.files if k != "actions"]
    policy = namespace["make"](sys.argv[2])
    actions = []
    for tick in range(len(data["actions"])):
        obs = {k: data[k][tick] for k in keys}
        actions.append(policy.predict(obs, episode_start=np.array([tick == 0]))[0])
    np.save(sys.argv[4], np.asarray(actions))
''')


def _controllers(tmp_path) -> dict:
    (tmp_path / "controllers.py").write_text(CONTROLLERS)
    namespace = {}
    exec(compile(CONTROLLERS, "controllers", "exec"), namespace)
    return namespace


def _record(policy, path) -> np.ndarray:
    env = gym.make(gaitor_env.ENV_ID, random_course=RandomCourseConfig(friction=FRICTION))
    obs, _ = env.reset(seed=0)
    rows, actions = {k: [] for k in obs}, []
    for tick in range(TICKS):
        for k, v in obs.items():
            rows[k].append(np.array(v, copy=True))
        action = policy.predict(obs, episode_start=np.array([tick == 0]))[0]
        actions.append(action)
        obs, _, terminated, _, _ = env.step(action)
        if terminated:  # a fall ends the record (Gaitor's may come within 0.5 s here)
            break
    np.savez(path, actions=np.asarray(actions), **{k: np.asarray(v) for k, v in rows.items()})
    return np.asarray(actions)


def _replayed(tmp_path, name: str, recorded) -> np.ndarray:
    out = tmp_path / f"{name}_replayed.npy"
    script = tmp_path / "replay.py"
    script.write_text(REPLAY)
    subprocess.run([sys.executable, str(script), str(tmp_path / "controllers.py"), name,
                    str(recorded), str(out)], check=True, capture_output=True, timeout=300)
    return np.load(out)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["expert", "gaitor"])
def test_actions_depend_on_the_observations_alone(tmp_path, name):
    make = _controllers(tmp_path)["make"]
    recorded = tmp_path / f"{name}.npz"
    actions = _record(make(name), recorded)
    replayed = _replayed(tmp_path, name, recorded)
    assert len(actions) > 100 and np.abs(actions).max() > 0.1  # not a constant
    np.testing.assert_array_equal(replayed, actions)


@pytest.mark.slow
def test_a_controller_that_reads_the_true_friction_fails_the_check(tmp_path):
    make = _controllers(tmp_path)["make"]
    recorded = tmp_path / "cheater.npz"
    actions = _record(make("cheater"), recorded)
    replayed = _replayed(tmp_path, "cheater", recorded)
    # with the simulator gone it reads 1 instead of 0.5: its torques differ from the first tick
    assert not np.array_equal(replayed, actions)
    np.testing.assert_allclose(replayed[0, 24:], actions[0, 24:] * 1.0 / 0.75, rtol=1e-12)
