"""Train the RL footstep planner with PPO (stable-baselines3, CPU) and ship its weights.

    python scripts/train_footstep_planner.py --steps 300000 --seed 0 \\
        --out expert/weights/footstep_planner.pt --curve outputs/footstep_planner_curve.png
"""

import argparse
import json
import time
from pathlib import Path

from expert.footstep_env import FootholdEnvConfig
from expert.rl_footstep import RLFootstepPlanner, TrainingConfig, export_policy, mean_reward, train
from gaitor_env.plotting import save_figure


def parse_args() -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=TrainingConfig.total_steps)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--envs", type=int, default=TrainingConfig.num_envs)
    p.add_argument("--out", type=Path, default=Path("expert/weights/footstep_planner.pt"))
    p.add_argument("--curve", type=Path, default=Path("outputs/footstep_planner_curve.png"))
    return p.parse_args()


def plot_curve(curve, path: Path, levels: dict[str, float]) -> None:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 3.5), dpi=120)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot()
    steps, rewards = zip(*curve, strict=True)
    ax.plot(steps, rewards, label="PPO rollouts (stochastic policy)")
    for (name, value), style in zip(levels.items(), ("--", ":"), strict=False):
        ax.axhline(value, ls=style, color="k", lw=1, label=f"{name}: {value:.3f}")
    ax.legend(fontsize=7, loc="lower right")
    ax.set_xlabel("environment steps (foothold decisions)")
    ax.set_ylabel("mean reward per decision")
    ax.set_title("RL footstep planner: PPO training")
    ax.grid(alpha=0.3)
    save_figure(fig, path)


def main() -> None:
    args = parse_args()
    config = TrainingConfig(total_steps=args.steps, seed=args.seed, num_envs=args.envs)
    env_config = FootholdEnvConfig()
    start = time.time()
    model, curve = train(config, env_config)
    minutes = (time.time() - start) / 60
    command = (f"python scripts/train_footstep_planner.py --steps {args.steps} --seed "
               f"{args.seed} --envs {args.envs} --out {args.out}")
    path = export_policy(model, args.out, env_config,
                         {"command": command, "steps": args.steps, "seed": args.seed,
                          "minutes": round(minutes, 2), "final_reward": curve[-1][1],
                          "curve": [list(c) for c in curve]})
    planner = RLFootstepPlanner.load(path)
    trained = mean_reward(planner.act)
    heuristic = mean_reward(lambda obs: obs[:, :2] * 0.0)  # the heuristic footholds
    plot_curve(curve, args.curve, {"trained, deterministic": trained,
                                   "heuristic footholds": heuristic})
    print(json.dumps({"weights": str(path), "curve": str(args.curve),
                      "training_minutes": round(minutes, 2),
                      "mean_reward_trained": round(trained, 4),
                      "mean_reward_heuristic": round(heuristic, 4)}, indent=2))


if __name__ == "__main__":
    main()
