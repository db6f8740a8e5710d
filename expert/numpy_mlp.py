"""The project's one numpy runner of trained multi-layer perceptrons, for the 400 Hz loop.

A network is a list of ``(weight (in, out), bias (out,))`` layers with one activation between
them: ``x @ weight + bias``, the activation after every layer but the last. The expert's RL
footstep planner (tanh) and Gaitor's networks (ELU, built from torch modules in
:mod:`gaitor.numpy_mlp`) both run on it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Literal

import numpy as np

Activation = Literal["elu", "tanh"]


def elu(x: np.ndarray) -> np.ndarray:
    """ELU with alpha 1: ``x`` where positive, ``exp(x) - 1`` elsewhere (same shape)."""
    return np.maximum(x, 0) + np.expm1(np.minimum(x, 0))


ACTIVATIONS: dict[str, Callable[[np.ndarray], np.ndarray]] = {"elu": elu, "tanh": np.tanh}


class NumpyMLP:
    """A Linear/activation stack evaluated with numpy: fast for single samples and small batches.

    Args:
        layers: ``(weight (in, out), bias (out,))`` per layer, applied as ``x @ weight + bias``
            in the arrays' own dtype (views are kept as they are, not copied).
        activation: the activation between the layers ("elu" or "tanh").

    Raises:
        ValueError: for an unknown activation, no layers, or layers whose sizes do not chain.
    """

    def __init__(self, layers: list[tuple[np.ndarray, np.ndarray]], activation: Activation):
        if activation not in ACTIVATIONS:
            raise ValueError(f"activation must be one of {sorted(ACTIVATIONS)}, "
                             f"got {activation!r}")
        layers = list(layers)
        if not layers:
            raise ValueError("a NumpyMLP needs at least one (weight, bias) layer")
        for i, (w, b) in enumerate(layers):
            if w.ndim != 2 or b.shape != (w.shape[1],):
                raise ValueError(f"layer {i}: expected weight (in, out) and bias (out,), got "
                                 f"{w.shape} and {b.shape}")
            if i and w.shape[0] != layers[i - 1][0].shape[1]:
                raise ValueError(f"layer {i} takes {w.shape[0]} inputs, the layer before "
                                 f"gives {layers[i - 1][0].shape[1]}")
        self.layers = layers
        self.activation = activation
        self.activate = ACTIVATIONS[activation]

    @classmethod
    def from_linear(cls, layers: list[tuple[np.ndarray, np.ndarray]],
                    activation: Activation) -> NumpyMLP:
        """From layers in torch's ``nn.Linear`` layout, ``(weight (out, in), bias (out,))``: the
        weights are used transposed (as views: ``x @ weight.T + bias``)."""
        return cls([(w.T, b) for w, b in layers], activation)

    @property
    def inputs(self) -> int:
        """The size of the input's last axis."""
        return self.layers[0][0].shape[0]

    @property
    def outputs(self) -> int:
        """The size of the output's last axis."""
        return self.layers[-1][0].shape[1]

    def select(self, outputs: slice | np.ndarray) -> NumpyMLP:
        """The same network keeping only ``outputs`` (a slice or indices) of its last layer;
        the other layers' weights are shared, not copied."""
        w, b = self.layers[-1]
        last = (np.ascontiguousarray(w[:, outputs]), b[outputs].copy())
        return NumpyMLP(self.layers[:-1] + [last], self.activation)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The output (..., outputs) for the input ``x`` (..., inputs)."""
        last = len(self.layers) - 1
        for i, (w, b) in enumerate(self.layers):
            x = x @ w + b
            if i < last:
                x = self.activate(x)
        return x


__all__ = ["ACTIVATIONS", "Activation", "NumpyMLP", "elu"]
