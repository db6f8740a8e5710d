"""Gaitor's trained torch networks on the project's numpy runner (:mod:`expert.numpy_mlp`).

:func:`from_torch` converts a Linear/ELU ``nn.Sequential`` to a float32
:class:`~expert.numpy_mlp.NumpyMLP`; :class:`StagedMLP` spreads one evaluation of a wide-input
network over several calls (the deployed robot encoder, :mod:`gaitor.runtime`).
"""

from __future__ import annotations

import numpy as np

from expert.numpy_mlp import NumpyMLP


def from_torch(module, outputs: slice | np.ndarray | None = None) -> NumpyMLP:
    """A torch ``mlp`` (``nn.Sequential`` of Linear layers with ELU between) as a float32
    :class:`NumpyMLP` with contiguous (in, out) weights.

    ``outputs`` (a slice or indices) keeps only those outputs of the last layer (the policy
    reads the next decoded state and the feet of the first few, not all twenty states).
    """
    import torch

    mlp = NumpyMLP([(m.weight.detach().numpy().astype(np.float32).T.copy(),
                     m.bias.detach().numpy().astype(np.float32))
                    for m in module if isinstance(m, torch.nn.Linear)], "elu")
    return mlp if outputs is None else mlp.select(outputs)


class Staged:
    """The protocol of an evaluation spread over ``stages`` calls: ``start(x)`` freezes the
    input (flattened to float32), each ``step()`` (a subclass's) does one stage and the last
    one returns the output, ``None`` before that.

    Raises:
        ValueError: if ``stages`` is not a positive int.
    """

    def __init__(self, stages: int):
        if not isinstance(stages, int) or stages < 1:
            raise ValueError(f"stages must be a positive int, got {stages!r}")
        self.stages = stages
        self._x: np.ndarray | None = None
        self._stage = 0

    @property
    def busy(self) -> bool:
        """Whether an evaluation was started and has steps left."""
        return self._x is not None

    def reset(self) -> None:
        """Drop an evaluation in progress (the next call must be :meth:`start`)."""
        self._x, self._stage = None, 0

    def start(self, x: np.ndarray) -> None:
        """Freeze the input ``x`` (any shape with the network's input size) of an evaluation."""
        self._x, self._stage = np.asarray(x, dtype=np.float32).reshape(-1), 0

    def _frozen(self) -> np.ndarray:
        """The frozen input of the evaluation in progress.

        Raises:
            RuntimeError: if no evaluation was started.
        """
        if self._x is None:
            raise RuntimeError(f"{type(self).__name__}.step() before start()")
        return self._x


class StagedMLP(Staged):
    """A :class:`NumpyMLP` evaluated over ``stages`` calls (the :class:`Staged` protocol).

    ``start(x)`` freezes the input (flattened to float32), each ``step()`` computes one block
    of the first layer's units (the costly layer of a wide input) and the last one also the
    layers after it, returning the output; ``None`` before that. The output is the network's
    on the frozen input exactly; each call costs about 1/``stages`` of a whole evaluation.

    Raises:
        ValueError: if ``stages`` is not an int in 1 .. the first layer's width.
    """

    def __init__(self, mlp: NumpyMLP, stages: int):
        super().__init__(stages)
        w, b = mlp.layers[0]
        if stages > w.shape[1]:
            raise ValueError(f"stages must be at most the first layer's {w.shape[1]} units, "
                             f"got {stages}")
        self._blocks = [(np.ascontiguousarray(w[:, cols]), b[cols], cols)
                        for cols in (slice(c[0], c[-1] + 1)  # the stage's block of units
                                     for c in np.array_split(np.arange(w.shape[1]), stages))]
        self._rest = mlp.layers[1:]
        self._activate = mlp.activate
        self._hidden = np.empty(w.shape[1], dtype=np.float32)

    def step(self) -> np.ndarray | None:
        """One stage: the network's output (outputs,) at the last stage, else None.

        Raises:
            RuntimeError: if no evaluation was started.
        """
        x = self._frozen()
        w, b, cols = self._blocks[self._stage]
        self._hidden[cols] = x @ w + b
        self._stage += 1
        if self._stage < self.stages:
            return None
        self._x = None
        x = self._hidden
        for w, b in self._rest:
            x = self._activate(x) @ w + b
        return x

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The whole evaluation at once: (outputs,) for the input ``x``."""
        self.start(x)
        out = None
        while out is None:
            out = self.step()
        return out


__all__ = ["Staged", "StagedMLP", "from_torch"]
