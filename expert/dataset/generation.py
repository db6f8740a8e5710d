"""Generating the paper's dataset: the expert over pallet courses (trot, crawl) and flat ground
(pace), in parallel, crash-safe and resumable.

Each task (:mod:`expert.dataset.tasks`) means the same episode in every run. Workers write
each kept episode to its own file atomically; the main process logs rejected tasks;
``resume`` skips every task already on disk (in its own file or assembled). The env is
stepped with the action as the episode stores it, so every episode replays bit for bit
(:mod:`gaitor_env.dataset.replay`).
"""

from __future__ import annotations

import collections
import contextlib
import json
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Protocol

from expert.dataset.episode import EpisodeRecorder, write_episode_file
from expert.dataset.startup import (
    CONFIG_FILE,
    REJECTED_LOG,
    check_generation_config,
    check_output_folder,
)
from expert.dataset.tasks import EpisodeTask, GenerationConfig, make_task
from expert.rl_footstep import PlannerName
from gaitor_env.constants import CONTROL_DT_S, ENV_ID
from gaitor_env.dataset.replay import env_config_dict, package_versions
from gaitor_env.dataset.schema import FORMAT
from gaitor_env.dataset.storage import (
    DATA_DIR,
    EPISODES_DIR,
    assemble,
    episode_file_name,
    kept_episodes,
    size_on_disk,
)
from gaitor_env.gaits import GaitName
from gaitor_env.io import TMP_SUFFIX, atomic_write_text
from gaitor_env.parallel import Executor, open_executor
from gaitor_env.pushes import PushPlayer

# --- running tasks (worker processes) -----------------------------------------------------


class TaskRunner(Protocol):
    """What runs one task in a worker process, in place of :func:`run_task`: called with the
    task and the episodes folder, it writes the episode's file if it keeps it and returns
    :func:`run_task`'s summary; picklable, and ``to_dict()`` describes it (JSON)."""

    def __call__(self, task: EpisodeTask, episodes_dir: str) -> dict: ...

    def to_dict(self) -> dict: ...

_WORKER: dict = {}


def _worker_init() -> None:
    import gymnasium as gym

    env = gym.make(ENV_ID).unwrapped
    _WORKER["env"] = env
    _WORKER["experts"] = {}  # (gait, planner, overrides) -> ExpertController, made on first use


def worker_env_and_expert(gait: GaitName, planner: PlannerName,
                          overrides: dict | None = None) -> tuple:
    """This worker process's env and its expert for ``gait``, ``planner`` and the
    ``ExpertConfig`` ``overrides`` (each made on first use and kept for the tasks after)."""
    if not _WORKER:
        _worker_init()
    key = (gait, planner, json.dumps(overrides or {}, sort_keys=True))
    if key not in _WORKER["experts"]:
        from expert.controller import ExpertConfig, ExpertController

        config = ExpertConfig().with_overrides(overrides or {})
        _WORKER["experts"][key] = ExpertController(gait=gait, planner=planner, config=config)
    return _WORKER["env"], _WORKER["experts"][key]


def run_task(task: EpisodeTask, episodes_dir: str) -> dict:
    """Run one task; keep it (write its file) if the expert neither fell nor diverged and, on
    a course, reached the goal. Returns a summary."""
    env, expert = worker_env_and_expert(task.gait, task.planner, task.expert)
    started = time.perf_counter()
    obs, _ = env.reset(seed=task.seed, options={"terrain": task.terrain, "command": task.commands})
    ticks = int(round(task.seconds / CONTROL_DT_S))
    recorder = EpisodeRecorder(env.observation_space, ticks)
    recorder.start(obs)
    expert.reset()
    reason, info = "", {}
    pushes = PushPlayer(task.pushes)
    for tick in range(ticks):
        pushes.tick(env, tick)
        action, _ = expert.predict(obs)
        # In the action space's dtype: the env steps the action the episode stores.
        action = action.astype(env.action_space.dtype)
        next_obs, reward, terminated, truncated, info = env.step(action)
        recorder.record(obs, expert.last_tick, action, next_obs, reward, terminated, truncated,
                        info)
        obs = next_obs
        if terminated:
            break
    course = bool(task.terrain["pallets"])
    if info.get("termination_reason"):
        reason = info["termination_reason"]
    elif course and not info.get("success", False):
        reason = "timeout"
    seconds = recorder.steps * CONTROL_DT_S
    summary = {"index": task.index, "seed": task.seed, "gait": task.gait, "seconds": seconds,
               "kept": not reason, "reason": reason,
               "wall_s": time.perf_counter() - started}
    if not reason:
        write_task_episode(task, recorder, env, expert.last_tick.qp_failures, episodes_dir)
    return summary


def write_task_episode(task: EpisodeTask, recorder: EpisodeRecorder, env, qp_failures: int,
                       episodes_dir: str, attrs: dict | None = None) -> Path:
    """Write the episode ``recorder`` holds for ``task`` to its file in ``episodes_dir``
    (atomically), with the attributes that rebuild its env and replay it, and ``attrs``."""
    attrs = {"seed": task.seed, "task": task.index, "gait": task.gait,
             "total_steps": recorder.steps, "seconds": recorder.steps * CONTROL_DT_S,
             "terrain": task.terrain, "commands": task.commands, "pushes": task.pushes,
             "planner": task.planner, "expert": task.expert, "qp_failures": qp_failures,
             "env_config": env_config_dict(env.config), "versions": package_versions(),
             **(attrs or {})}
    return write_episode_file(Path(episodes_dir) / episode_file_name(task.index, task.seed),
                              recorder.arrays(), attrs)


# --- the whole run ------------------------------------------------------------------------


def _prepare(out: Path, config_dict: dict, resume: bool) -> tuple[set, list]:
    """Check the output folder for a run of ``config_dict``; return the task indices already
    done and the rejected log."""
    episodes = out / EPISODES_DIR
    config_file = out / CONFIG_FILE
    # Fields added after a saved run was made count as their defaults.
    check_output_folder(out, config_dict, GenerationConfig().to_dict(), resume)
    episodes.mkdir(parents=True, exist_ok=True)
    # episodes in flight, or an assembly, when the last run was killed
    for stale in [*episodes.glob(f"*{TMP_SUFFIX}"), *(out / DATA_DIR).glob(f"*{TMP_SUFFIX}")]:
        stale.unlink()
    atomic_write_text(config_file, json.dumps(config_dict, indent=2))
    done = set(kept_episodes(out))
    rejected = []
    log = episodes / REJECTED_LOG
    if log.exists():
        for line in log.read_text().splitlines():
            try:
                rejected.append(json.loads(line))
            except json.JSONDecodeError:
                continue  # a line cut short by a kill
    return done | {r["index"] for r in rejected}, rejected


def generate(config: GenerationConfig, out: str | Path, *, workers: int = 1,
             resume: bool = False, progress: bool = True,
             on_episode: Callable[[dict], None] | None = None,
             executor: Executor | None = None, runner: TaskRunner | None = None) -> dict:
    """Generate (or continue) a dataset in ``out`` on ``executor`` (e.g. Ray, see
    :mod:`gaitor_env.parallel`), else on ``workers`` local processes; returns the run's
    summary (its ``size_on_disk_mb``: the folder's files [10^6 bytes] once assembled). The
    same config, folder contents and executor slots give the same episodes.

    ``on_episode`` is called with each finished episode's summary (kept or rejected), once
    its file or its line in the rejected log is on disk: the run's progress signal.

    ``runner`` runs each task in a worker (default :func:`run_task`: the expert alone); its
    ``to_dict()`` is saved with the config, and a resumed run must have the same.

    Raises:
        ValueError: if ``config`` holds a value the run could not use (nothing is written).
        DatasetError: if ``out`` cannot take the run (see
            :func:`~expert.dataset.startup.check_output_folder`; nothing is written).
    """
    check_generation_config(config)
    out = Path(out)
    config_dict = config.to_dict()
    if runner is not None:
        config_dict["runner"] = runner.to_dict()
    done, rejected = _prepare(out, config_dict, resume)
    kept_s = _kept_seconds(out)  # [s] per gait, of the episodes already kept
    started = time.time()
    with _Progress(config.minutes, progress) as bar:
        bar.advance(sum(kept_s.values()))
        simulated, new_rejected = _run_tasks(config, out / EPISODES_DIR, done, kept_s, workers,
                                             bar, on_episode, executor, runner or run_task)
    wall = time.time() - started
    _assemble(out, config_dict)
    return {
        "dataset": str(out), "episodes_kept": len(kept_episodes(out)),
        "episodes_rejected": len(rejected) + new_rejected,
        "minutes_per_gait": {g: round(s / 60, 3) for g, s in sorted(kept_s.items())},
        "minutes": round(sum(kept_s.values()) / 60, 3), "wall_s": round(wall, 1),
        "simulated_s_this_run": round(simulated, 1),
        "real_time_factor": round(simulated / wall, 2) if wall > 0 else None,
        "size_on_disk_mb": round(size_on_disk(out) / 1e6, 1),
    }


def _kept_seconds(out: Path) -> dict[str, float]:
    kept_s: dict[str, float] = {}
    for episode in kept_episodes(out).values():
        kept_s[episode["gait"]] = kept_s.get(episode["gait"], 0.0) + episode["seconds"]
    return kept_s


class _Progress:
    """The run's progress bar in kept minutes."""

    def __init__(self, minutes: float, enabled: bool):
        from tqdm import tqdm

        self.bar = tqdm(total=round(minutes, 2), unit="min", disable=not enabled,
                        desc="dataset",
                        bar_format="{l_bar}{bar}| {n:.2f}/{total:.2f} min [{elapsed}]")

    def advance(self, seconds: float) -> None:  # tqdm drops a total that is overshot: stop at it
        bar = self.bar
        bar.update(max(0.0, min(round(seconds / 60, 4), bar.total - bar.n)))

    def __enter__(self) -> _Progress:
        return self

    def __exit__(self, *exc) -> None:
        self.bar.close()


def _task_stream(config: GenerationConfig, done: set):
    """The tasks not yet done, in index order."""
    index = 0
    while True:
        while index in done:
            index += 1
        yield make_task(config, index)
        index += 1


def _run_tasks(config: GenerationConfig, episodes_dir: Path, done: set, kept_s: dict,
               workers: int, bar: _Progress, on_episode: Callable[[dict], None] | None = None,
               executor: Executor | None = None,
               runner: Callable[[EpisodeTask, str], dict] = run_task) -> tuple[float, int]:
    """Run tasks on ``executor`` (else ``workers`` local processes) until ``config.minutes``
    are kept, adding to ``kept_s`` and logging the rejected ones; returns the simulated
    seconds and the count of rejected episodes.

    Results are taken in task order, and a task is started once those before it, but for
    a window of one more than the executor's slots, are in: which tasks run (and so the
    dataset) follows from the config, what is on disk and the slots alone, not from which
    worker finishes first."""
    target_s = 60.0 * config.minutes
    simulated, rejected = 0.0, 0
    with contextlib.ExitStack() as stack:
        log = stack.enter_context(open(episodes_dir / REJECTED_LOG, "a"))
        if executor is None:
            executor = stack.enter_context(open_executor(workers))
        window = executor.slots + 1 if executor.slots > 1 else 1
        folder = str(episodes_dir.absolute())  # a worker's cwd need not be ours (Ray)
        stream, in_flight = _task_stream(config, done), collections.deque()
        while sum(kept_s.values()) < target_s or in_flight:
            while sum(kept_s.values()) < target_s and len(in_flight) < window:
                in_flight.append(executor.submit(runner, next(stream), folder))
            result = in_flight.popleft().get()
            simulated += result["seconds"]
            if result["kept"]:
                kept_s[result["gait"]] = kept_s.get(result["gait"], 0.0) + result["seconds"]
                bar.advance(result["seconds"])
            else:
                rejected += 1
                _log_rejected(log, result)
            if on_episode is not None:
                on_episode(result)
    return simulated, rejected


def _log_rejected(log, result: dict) -> None:
    """One line per rejected episode, on disk at once (``--resume`` skips them)."""
    log.write(json.dumps({k: result[k] for k in ("index", "seed", "gait", "reason",
                                                 "seconds")}) + "\n")
    log.flush()
    os.fsync(log.fileno())


def _assemble(out: Path, config_dict: dict) -> None:
    """The dataset's main file and metadata from the finished episode files."""
    import gymnasium as gym

    env = gym.make(ENV_ID)
    extra = {"format": FORMAT, "generation": config_dict, "versions": package_versions()}
    assemble(out, observation_space=env.observation_space, action_space=env.action_space,
             env_spec_json=env.spec.to_json(), extra=extra)


