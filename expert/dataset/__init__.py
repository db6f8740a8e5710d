"""The expert dataset's generation: episodes of the expert over seeded courses, written in the
format of :mod:`gaitor_env.dataset` (crash-safe, resumable)."""

from expert.dataset.generation import generate
from expert.dataset.tasks import EpisodeTask, GenerationConfig, make_task

__all__ = ["EpisodeTask", "GenerationConfig", "generate", "make_task"]
