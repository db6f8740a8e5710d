"""Single-sample evaluation of the trained torch MLPs with numpy, for the 400 Hz loop.

:class:`NumpyMLP` runs a Linear/ELU stack; :class:`StagedMLP` spreads one evaluation of a
wide-input network over several calls (the deployed robot encoder, see :mod:`gaitor.policy`).
"""

from __future__ import annotations

import numpy as np

_ELU = lambda x: np.maximum(x, 0) + np.expm1(np.minimum(x, 0))  # noqa: E731


class NumpyMLP:
    """A torch ``mlp`` (Linear/ELU stack) evaluated with numpy: fast for single samples.

    ``outputs`` (a slice or indices) keeps only those outputs of the last layer (the policy
    reads the next decoded state and the feet of the first few, not all twenty states).
    """

    def __init__(self, module, outputs: slice | np.ndarray | None = None):
        import torch

        self.layers = [(m.weight.detach().numpy().astype(np.float32).T.copy(),
                        m.bias.detach().numpy().astype(np.float32))
                       for m in module if isinstance(m, torch.nn.Linear)]
        if outputs is not None:
            self.layers = self.select(outputs).layers

    def select(self, outputs: slice | np.ndarray) -> "NumpyMLP":
        """The same network keeping only ``outputs`` of its last layer; the other layers'
        weights are shared, not copied."""
        out = object.__new__(NumpyMLP)
        w, b = self.layers[-1]
        out.layers = self.layers[:-1] + [(np.ascontiguousarray(w[:, outputs]), b[outputs].copy())]
        return out

    def __call__(self, x: np.ndarray) -> np.ndarray:
        for i, (w, b) in enumerate(self.layers):
            x = x @ w + b
            if i < len(self.layers) - 1:
                x = _ELU(x)
        return x


class StagedMLP:
    """A :class:`NumpyMLP` evaluated over ``stages`` calls: ``start(x)`` freezes the input, each
    ``step()`` computes one block of the first layer's units (the costly layer of a wide input)
    and the last one also the layers after it, returning the output; ``None`` before that.
    The output is the network's on the frozen input exactly; each call costs about
    1/``stages`` of a whole evaluation."""

    def __init__(self, mlp: NumpyMLP, stages: int):
        if not isinstance(stages, int) or stages < 1:
            raise ValueError(f"stages must be a positive int, got {stages!r}")
        w, b = mlp.layers[0]
        if stages > w.shape[1]:
            raise ValueError(f"stages must be at most the first layer's {w.shape[1]} units, "
                             f"got {stages}")
        self.stages = stages
        self._blocks = [(np.ascontiguousarray(w[:, cols]), b[cols], cols)
                        for cols in np.array_split(np.arange(w.shape[1]), stages)]
        self._rest = mlp.layers[1:]
        self._hidden = np.empty(w.shape[1], dtype=np.float32)
        self._x: np.ndarray | None = None
        self._stage = 0

    @property
    def busy(self) -> bool:
        """Whether an evaluation was started and has steps left."""
        return self._x is not None

    def start(self, x: np.ndarray) -> None:
        self._x, self._stage = np.asarray(x, dtype=np.float32).reshape(-1), 0

    def step(self) -> np.ndarray | None:
        if self._x is None:
            raise RuntimeError("StagedMLP.step() before start()")
        w, b, cols = self._blocks[self._stage]
        self._hidden[cols] = self._x @ w + b
        self._stage += 1
        if self._stage < self.stages:
            return None
        self._x = None
        x = self._hidden
        for w, b in self._rest:
            x = _ELU(x) @ w + b
        return x

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The whole evaluation at once."""
        self.start(x)
        out = None
        while out is None:
            out = self.step()
        return out


__all__ = ["NumpyMLP", "StagedMLP"]
