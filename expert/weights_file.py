"""Reading a weights-only torch checkpoint with errors that say what the file is.

``torch.load(..., weights_only=True)`` runs no code; its own messages for a file it refuses
advise turning the weights-only guard off, the wrong advice for a file that may be hostile.
:func:`read_weights_only` says instead what the file is and what was expected. Both the
footstep planner's and Gaitor's loaders read through it.
"""

from __future__ import annotations

import pickle
from pathlib import Path


class RefusedCheckpoint(ValueError, pickle.UnpicklingError):
    """A checkpoint holding pickled objects that only running code could rebuild."""


def read_weights_only(path: str | Path, kind: str, expected: str, checkpoint_format: str,
                      device: str = "cpu") -> dict:
    """The dict of a weights-only torch checkpoint of format ``checkpoint_format`` (no code runs).

    Args:
        path: the file.
        kind: what the file should be, for the messages ("footstep-planner").
        expected: what a right file is and where it comes from, for the messages.
        checkpoint_format: the value its ``"format"`` key must have.
        device: torch's ``map_location``.

    Raises:
        FileNotFoundError: if there is no such file.
        ValueError: naming the file, what it is and what was expected, if it is a directory,
            not a torch checkpoint, one that needs code to load (refused), or another format.
    """
    import torch

    path = Path(path)
    if path.is_dir():
        raise ValueError(f"{path} is a directory, not a {kind} checkpoint; expected {expected}")
    if not path.is_file():
        raise FileNotFoundError(f"no {kind} checkpoint at {path}; expected {expected}")
    try:
        data = torch.load(path, map_location=device, weights_only=True)
    except Exception as err:  # torch's readers raise many kinds for a file that is not theirs
        # torch's own message advises turning the guard off, the wrong advice for such a file
        refused = isinstance(err, pickle.UnpicklingError) and str(err).startswith(_TORCH_REFUSAL)
        global_name, reason = _refusal_reason(str(err)) if refused else (None, type(err).__name__)
        if global_name is not None:
            raise RefusedCheckpoint(
                f"{path} is refused by the weights-only reader: it holds a pickled object of "
                f"{global_name}, not only tensors and plain data, and loading it could run code; "
                f"expected {expected}") from None
        raise ValueError(f"{path} is not a torch checkpoint of tensors and plain data that the "
                         f"weights-only reader accepts ({reason}); expected {expected}") from None
    found = data.get("format") if isinstance(data, dict) else type(data).__name__
    if found != checkpoint_format:
        raise ValueError(f"{path} is not a {kind} checkpoint: its format is {found!r}, expected "
                         f"{checkpoint_format!r} ({expected})")
    return data


_TORCH_REFUSAL = "Weights only load failed"


def _refusal_reason(message: str) -> tuple[str | None, str]:
    """(the refused global, or None; what else was refused) from torch's weights-only message,
    without its advice to load unsafely."""
    import re

    found = re.search(r"GLOBAL ([\w.]+)", message)
    if found:
        return found[1], f"global {found[1]}"
    operand = re.search(r"Unsupported operand \d+", message)
    return None, operand[0] if operand else "content it does not accept"


__all__ = ["RefusedCheckpoint", "read_weights_only"]
