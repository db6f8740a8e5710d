"""What a generation run checks before it writes anything: its configuration's values and its
output folder. A run refused here leaves the folder as it was; a folder that holds only a
failed start (its ``generation.json``, no episode kept or rejected) does not block a new run.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any, get_args

from expert.rl_footstep import PlannerName
from gaitor_env.dataset.storage import DATA_DIR, EPISODES_DIR, MAIN_FILE, finished_episode_files
from gaitor_env.errors import DatasetError
from gaitor_env.gaits import GAIT_TABLE

REJECTED_LOG = "rejected.jsonl"
CONFIG_FILE = "generation.json"

_POSITIVE = ("minutes", "pace_seconds", "trot_course_length_m", "crawl_course_length_m",
             "time_margin")
_PROBABILITIES = ("lateral_probability", "yaw_probability")
# (low, high) pairs: the least the low end may be, and whether it must exceed that
_RANGES = {"segment_s": (0.0, True), "lateral_mps": (0.0, False), "yaw_rate": (0.0, False),
           "push_force_n": (0.0, False), "push_seconds": (0.0, True)}


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"GenerationConfig.{where} must be a finite number, got {value!r}")
    return float(value)


def _pair(value: Any, where: str, least: float, strict: bool) -> tuple[float, float]:
    """A (low, high) range with ``least <= low`` (``<`` if ``strict``) and ``low <= high``."""
    if not isinstance(value, (tuple, list)) or len(value) != 2:
        raise ValueError(f"GenerationConfig.{where} must be a pair [low, high], got {value!r}")
    low, high = (_number(v, where) for v in value)
    if (low <= least if strict else low < least) or high < low:
        bound = ">" if strict else ">="
        raise ValueError(f"GenerationConfig.{where} must be [low, high] with low {bound} "
                         f"{least:g} and high >= low, got {list(value)}")
    return low, high


def check_generation_config(config) -> None:
    """Refuse a :class:`~expert.dataset.GenerationConfig` a run could not carry out.

    Raises:
        ValueError: naming the first field that is not finite, out of range, (gaits,
            planner) not one of the known names, or (expert) overrides ExpertConfig refuses.
    """
    for name in _POSITIVE:
        if _number(getattr(config, name), name) <= 0:
            raise ValueError(f"GenerationConfig.{name} must be a finite number > 0, "
                             f"got {getattr(config, name)!r}")
    seed = config.seed
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"GenerationConfig.seed must be an integer >= 0, got {seed!r}")
    if config.planner not in get_args(PlannerName):
        raise ValueError(f"GenerationConfig.planner must be one of {get_args(PlannerName)}, "
                         f"got {config.planner!r}")
    for name in _PROBABILITIES:
        if not 0.0 <= _number(getattr(config, name), name) <= 1.0:
            raise ValueError(f"GenerationConfig.{name} must be in [0, 1], "
                             f"got {getattr(config, name)!r}")
    for name, (least, strict) in _RANGES.items():
        _pair(getattr(config, name), name, least, strict)
    if tuple(config.push_interval_s) != (0.0, 0.0):
        _pair(config.push_interval_s, "push_interval_s", 0.0, True)
    _check_gaits(config)
    _check_expert(config.expert)


def _check_expert(overrides) -> None:
    from expert.controller import ExpertConfig

    try:
        ExpertConfig().with_overrides(overrides)
    except (TypeError, ValueError) as err:
        raise ValueError(f"GenerationConfig.expert must be overrides of ExpertConfig's fields: "
                         f"{err}") from None


def _check_gaits(config) -> None:
    mix = config.gait_mix
    if not mix or any(g not in GAIT_TABLE for g in mix):
        raise ValueError(f"GenerationConfig.gait_mix must be a non-empty list of gaits from "
                         f"{sorted(GAIT_TABLE)}, got {list(mix)!r}")
    speeds = {}
    for row in config.speeds:
        if not isinstance(row, (tuple, list)) or len(row) != 3 or not isinstance(row[0], str):
            raise ValueError(f"GenerationConfig.speeds rows must be [gait, low, high], "
                             f"got {row!r}")
        speeds[row[0]] = _pair(row[1:], f"speeds[{row[0]}]", 0.0, True)
    missing = sorted(set(mix) - set(speeds))
    if missing:
        raise ValueError(f"GenerationConfig.speeds has no [gait, low, high] row for the "
                         f"gait(s) {missing} of gait_mix")


def _started(out: Path) -> bool:
    """Whether ``out`` holds a run that got as far as an episode (kept, assembled or
    rejected)."""
    log = out / EPISODES_DIR / REJECTED_LOG
    return (bool(finished_episode_files(out)) or (out / DATA_DIR / MAIN_FILE).is_file()
            or (log.is_file() and log.stat().st_size > 0))


def check_output_folder(out: Path, config_dict: dict, defaults: dict, resume: bool) -> None:
    """Refuse an output folder a run cannot start in; nothing is written.

    Args:
        out: the dataset folder.
        config_dict: the run's configuration, as saved in ``generation.json``.
        defaults: the default configuration (fields a saved run lacks count as these).
        resume: whether the run continues the one in ``out``.

    Raises:
        DatasetError: if ``out`` is a file, holds a started run and ``resume`` is not set, or
            holds a started run of another configuration.
    """
    if out.exists() and not out.is_dir():
        raise DatasetError(f"--out {str(out)!r} is a file; expected a dataset folder")
    config_file = out / CONFIG_FILE
    if not config_file.exists() or not _started(out):
        return  # a new run, or one whose start failed before its first episode
    if not resume:
        raise DatasetError(f"{out} already holds a dataset run; pass --resume to continue it "
                           "or choose another --out")
    try:
        saved = {**defaults, **json.loads(config_file.read_text())}
    except (json.JSONDecodeError, UnicodeDecodeError, TypeError) as err:
        raise DatasetError(f"{config_file} is not a generation config ({err})") from None
    if saved != config_dict:
        raise DatasetError(f"--resume with a different configuration than the run in {out} "
                           f"(saved: {saved})")
