"""The dataset format: its schema (Minari's HDF5 layout), assembling, reading, validation, and
replaying a stored episode in the env rebuilt from it (:mod:`gaitor_env.dataset.replay`).

The expert writes datasets (:mod:`expert.dataset`); Gaitor and the scripts read them here.
"""

from gaitor_env.dataset.schema import DATASET_ID, INFO_FIELDS
from gaitor_env.dataset.storage import DatasetReader
from gaitor_env.dataset.validation import ValidationReport, validate

__all__ = ["DATASET_ID", "DatasetReader", "INFO_FIELDS", "ValidationReport", "validate"]
