"""The expert dataset: generation, storage in Minari's HDF5 layout, reading and validation."""

from expert.dataset.generation import EpisodeTask, GenerationConfig, generate, make_task
from expert.dataset.schema import DATASET_ID, INFO_FIELDS
from expert.dataset.storage import DatasetReader, ValidationReport, validate

__all__ = ["DATASET_ID", "DatasetReader", "EpisodeTask", "GenerationConfig", "INFO_FIELDS",
           "ValidationReport", "generate", "make_task", "validate"]
