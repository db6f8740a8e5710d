"""The RL footstep planner (RLOC-style): PPO corrections of the heuristic planner's footholds.

:func:`train` runs stable-baselines3's PPO on :class:`~expert.footstep_env.FootholdEnv` and
exports the actor; :class:`RLFootstepPlanner` runs it (numpy, a few microseconds per call) behind
the same ``plan(state, command, height_at)`` interface as the heuristic planner. The shipped
weights (``expert/weights/footstep_planner.pt``) are a state_dict plus config, loaded with
``torch.load(..., weights_only=True)``; the README records the command that produced them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Literal, get_args

import numpy as np

from expert.footstep import FootstepPlanner, FootstepState, HeightFn, HeuristicFootstepPlanner
from expert.footstep_env import (
    FootholdEnv,
    FootholdEnvConfig,
    ObservationLayout,
    apply_correction,
    foothold_observations,
    patch_points,
)
from expert.numpy_mlp import NumpyMLP
from expert.weights_file import RefusedCheckpoint, read_weights_only
from gaitor_env.io import atomic_path

if TYPE_CHECKING:
    from stable_baselines3 import PPO

DEFAULT_WEIGHTS = Path(__file__).parent / "weights" / "footstep_planner.pt"
CHECKPOINT_FORMAT = "gaitor.footstep_planner/1"
PLANNER_CHECKPOINT = "a state_dict + config checkpoint written by scripts/train_footstep_planner.py"


class RLFootstepPlanner:
    """The heuristic planner's footholds corrected by a trained policy.

    A corrected foothold that leaves the leg's reach or is not flat in the sensed height map
    is not taken: the heuristic one is kept (the feasibility check of RLOC's planner).

    Args:
        layers: the actor's (weight (out, in), bias (out,)) pairs; tanh between them.
        env_config: the observation and action layout the policy was trained with.
    """

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]],
                 env_config: FootholdEnvConfig = FootholdEnvConfig()):
        self.net = NumpyMLP.from_linear(
            [(np.asarray(w, dtype=float), np.asarray(b, dtype=float)) for w, b in layers], "tanh")
        self.env_config = env_config
        expected = ObservationLayout(len(patch_points(env_config))).size
        if self.net.inputs != expected or self.net.outputs != 2:
            raise ValueError(
                f"footstep-planner weights take {self.net.inputs} inputs and give "
                f"{self.net.outputs} outputs; this observation layout needs "
                f"{expected} inputs and 2 outputs (weights from an older layout: retrain them)")
        self._heuristic = HeuristicFootstepPlanner()

    @staticmethod
    def available(path: str | Path | None = None) -> bool:
        return Path(path or DEFAULT_WEIGHTS).is_file()

    @classmethod
    def load(cls, path: str | Path | None = None) -> RLFootstepPlanner:
        """Load a checkpoint written by :func:`export_policy` (the shipped one for ``None``).

        Raises:
            FileNotFoundError: if there is no such file.
            ValueError: naming the file, if the path is empty or a directory, or the file is
                not a footstep-planner checkpoint (not torch, pickled code, another kind, keys
                or shapes missing or wrong).
        """
        if isinstance(path, str) and not path.strip():
            raise ValueError("footstep-planner checkpoint path is empty; give a file, or None "
                             "for the shipped weights")
        path = Path(DEFAULT_WEIGHTS if path is None else path)
        if not path.exists():
            raise FileNotFoundError(f"no footstep-planner weights at {path}; train them with "
                                    "scripts/train_footstep_planner.py")
        data = read_weights_only(path, "footstep-planner", PLANNER_CHECKPOINT, CHECKPOINT_FORMAT)
        try:
            state, config = data["state_dict"], data["config"]
            layers = [(state[f"{i}.weight"].numpy(), state[f"{i}.bias"].numpy())
                      for i in range(config["num_layers"])]
            env_config = FootholdEnvConfig(**{k: (tuple(map(tuple, v)) if k == "speeds" else v)
                                              for k, v in config["env"].items()})
            return cls(layers, env_config)
        except KeyError as err:
            raise ValueError(f"{path} lacks {err} (expected {PLANNER_CHECKPOINT})") from None
        except (TypeError, ValueError, AttributeError) as err:
            raise ValueError(f"{path} does not fit the planner: {err} (expected "
                             f"{PLANNER_CHECKPOINT})") from None

    def act(self, obs: np.ndarray) -> np.ndarray:
        """(L, 2) deterministic actions (the policy mean, clipped to [-1, 1]) for obs (L, D)."""
        return np.clip(self.net(np.asarray(obs, dtype=float)), -1.0, 1.0)

    def plan(self, state: FootstepState, command: np.ndarray, height_at: HeightFn) -> np.ndarray:
        # the heuristic's footholds (4, 2), with the nominal ones of its default feedback gain
        heuristic = self._heuristic.search(state, command, height_at)
        base = heuristic.xy
        obs = foothold_observations(state, command, base, height_at, self.env_config,
                                    nominal=heuristic.nominal, ground=heuristic.ground)
        xy = apply_correction(base, self.act(obs), state.yaw, self.env_config)
        keep, ground = self._heuristic.assess(xy[:, None, :], height_at, heuristic.reachable)
        keep, ground = keep[:, 0], np.where(keep[:, 0], ground[:, 0], heuristic.ground)
        xy = np.where(keep[:, None], xy, base)
        return np.column_stack([xy, ground + state.foot_radius_m])


def default_planner() -> FootstepPlanner:
    """The RL planner when its weights are shipped, else the heuristic one."""
    return RLFootstepPlanner.load() if RLFootstepPlanner.available() else HeuristicFootstepPlanner()


PlannerName = Literal["auto", "rl", "heuristic"]
PLANNER_NAMES: tuple[str, ...] = get_args(PlannerName)


def planner_by_name(name: PlannerName) -> FootstepPlanner:
    """"rl" (the shipped weights), "heuristic", or "auto" (rl when shipped)."""
    if name == "auto":
        return default_planner()
    if name == "rl":
        return RLFootstepPlanner.load()
    if name == "heuristic":
        return HeuristicFootstepPlanner()
    raise ValueError(f"planner must be one of {PLANNER_NAMES}, got {name!r}")


# --- training ---------------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class TrainingConfig:
    total_steps: int = 300_000
    seed: int = 0
    num_envs: int = 8
    net_arch: tuple[int, ...] = (128, 128)
    learning_rate: float = 3e-4
    n_steps: int = 512  # per env and rollout
    batch_size: int = 512
    n_epochs: int = 8
    ent_coef: float = 0.0
    device: str = "cpu"


def train(config: TrainingConfig = TrainingConfig(), env_config: FootholdEnvConfig | None = None,
          progress: bool = True, on_rollout: Callable[[int, float], None] | None = None,
          ) -> tuple[PPO, list[tuple[int, float]]]:
    """PPO on the foothold env; returns the trained SB3 model and the (steps, mean reward)
    learning curve."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env

    torch.manual_seed(config.seed)
    env_config = env_config or FootholdEnvConfig()
    envs = make_vec_env(lambda: FootholdEnv(env_config), n_envs=config.num_envs,
                        seed=config.seed)
    curve: list[tuple[int, float]] = []

    class Curve(BaseCallback):
        def _on_step(self) -> bool:
            return True

        def _on_rollout_end(self) -> None:
            rewards = self.model.rollout_buffer.rewards
            curve.append((self.num_timesteps, float(np.mean(rewards))))
            if on_rollout is not None:
                on_rollout(*curve[-1])

    model = PPO("MlpPolicy", envs, learning_rate=config.learning_rate, n_steps=config.n_steps,
                batch_size=config.batch_size, n_epochs=config.n_epochs, gamma=0.0,
                gae_lambda=0.0, ent_coef=config.ent_coef, seed=config.seed,
                policy_kwargs={"net_arch": list(config.net_arch)}, device=config.device,
                verbose=0)
    model.learn(total_timesteps=config.total_steps, callback=Curve(), progress_bar=progress)
    return model, curve


def export_policy(model, path: str | Path, env_config: FootholdEnvConfig, training: dict) -> Path:
    """Write the actor of an SB3 PPO model as a weights-only checkpoint (atomically)."""
    import torch

    linears = [m for m in model.policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    linears.append(model.policy.action_net)
    state_dict = {}
    for i, layer in enumerate(linears):
        state_dict[f"{i}.weight"] = layer.weight.detach().cpu().clone()
        state_dict[f"{i}.bias"] = layer.bias.detach().cpu().clone()
    env = dataclasses.asdict(env_config)
    env["speeds"] = [list(s) for s in env_config.speeds]
    data = {"format": CHECKPOINT_FORMAT, "state_dict": state_dict,
            "config": {"num_layers": len(linears), "activation": "tanh", "env": env},
            "training": training}
    path = Path(path)
    with atomic_path(path) as tmp:
        torch.save(data, tmp)
    return path


def mean_reward(planner_act: Callable[[np.ndarray], np.ndarray], episodes: int = 500,
                seed: int = 10_000) -> float:
    """Mean FootholdEnv reward of a deterministic policy over fresh seeded scenarios."""
    env = FootholdEnv()
    total = 0.0
    for i in range(episodes):
        obs, _ = env.reset(seed=seed + i)
        total += env.step(planner_act(obs[None])[0])[1]
    return total / episodes


__all__ = ["DEFAULT_WEIGHTS", "PLANNER_NAMES", "PlannerName", "RLFootstepPlanner", "TrainingConfig",
           "RefusedCheckpoint", "default_planner", "export_policy", "mean_reward",
           "planner_by_name", "read_weights_only", "train"]
