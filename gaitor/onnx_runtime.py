"""Gaitor's networks on onnxruntime, behind the calls :class:`gaitor.runtime.GaitorRuntime`
makes of its numpy networks (``GaitorPolicyConfig(runtime="onnx")``).

Each ONNX model of :mod:`gaitor.onnx_export` runs in its own ``InferenceSession`` on the CPU
with one intra-op and one inter-op thread. :class:`OnnxNetwork` takes the numpy network's flat
input (the named inputs side by side) and gives its outputs; :class:`OnnxStaged`
stands in for the staged robot encoder (the whole evaluation at its last stage), and
:func:`selected_outputs` trims the decoder to the outputs the policy reads.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from gaitor.checkpoint import GaitorBundle
from gaitor.numpy_mlp import Staged
from gaitor.onnx_export import NETWORKS, onnx_models, read_models, require
from gaitor.runtime import RuntimeNetworks, decoded_outputs
from gaitor.state import STATE_SLICES

if TYPE_CHECKING:  # an optional package, imported where it is used
    import onnxruntime


def session(model: bytes) -> onnxruntime.InferenceSession:
    """An onnxruntime ``InferenceSession`` of the serialised ``model``: CPU, one intra-op and
    one inter-op thread, sequential execution, all graph optimisations.

    Raises:
        ImportError: if onnxruntime is missing (it names the pip extra).
    """
    ort = require("onnxruntime")
    options = ort.SessionOptions()
    options.intra_op_num_threads = 1
    options.inter_op_num_threads = 1
    options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
    options.graph_optimization_level = ort.GraphOptimizationLevel.ORT_ENABLE_ALL
    return ort.InferenceSession(model, sess_options=options,
                                providers=["CPUExecutionProvider"])


@dataclasses.dataclass
class _Bound:
    """Buffers bound to a session for one number of rows: its inputs, views of one block, and
    its output (onnxruntime reads and writes them in place)."""

    block: np.ndarray  # (rows * inputs,) float32, the inputs one after the other
    inputs: list[np.ndarray]  # per input (rows, *its shape), views of block
    output: np.ndarray  # (rows, *the output's shape) float32
    binding: object  # the session's IOBinding of them


class OnnxNetwork:
    """A session called like a :class:`~expert.numpy_mlp.NumpyMLP`: ``(..., inputs)`` float32,
    the session's inputs side by side in the order of its graph, to ``(..., outputs)``, the
    output ``output`` flattened after the batch axis (a new array).

    The inputs are copied into buffers bound to the session once per number of rows (an
    ``IOBinding``: no arrays are made per call).

    Raises:
        ValueError: if a size after the batch axis of an input or of ``output`` is not fixed.
    """

    def __init__(self, session: onnxruntime.InferenceSession, output: str):
        self.session, self.output = session, output
        shapes = {v.name: tuple(v.shape[1:]) for v in (*session.get_inputs(),
                                                       *session.get_outputs())}
        if not all(isinstance(d, int) for shape in shapes.values() for d in shape):
            raise ValueError(f"expected fixed sizes after the batch axis, got {shapes}")
        self._inputs = [(i.name, shapes[i.name]) for i in session.get_inputs()]
        self._sizes = [int(np.prod(tail)) for _, tail in self._inputs]
        self._output_shape = shapes[output]
        self._block = sum(self._sizes)
        self.inputs = self._block  # the size of the call's input's last axis
        self._bound: dict[int, _Bound] = {}

    def _bind(self, rows: int) -> _Bound:
        """The buffers of ``rows`` rows, bound at their first use."""
        if rows not in self._bound:
            ort = require("onnxruntime")
            block = np.zeros(rows * self._block, dtype=np.float32)
            binding = self.session.io_binding()
            inputs, start = [], 0
            for (name, tail), size in zip(self._inputs, self._sizes, strict=True):
                inputs.append(block[rows * start:rows * (start + size)].reshape(rows, *tail))
                binding.bind_ortvalue_input(name, ort.OrtValue.ortvalue_from_numpy(inputs[-1]))
                start += size
            output = np.zeros((rows, *self._output_shape), dtype=np.float32)
            binding.bind_ortvalue_output(self.output, ort.OrtValue.ortvalue_from_numpy(output))
            self._bound[rows] = _Bound(block, inputs, output, binding)
        return self._bound[rows]

    def _fill(self, bound: _Bound, rows: np.ndarray) -> None:
        """Copy the flat inputs ``rows`` (rows, inputs) into the bound buffers."""
        if len(rows) == 1:  # the block's layout is the row's
            bound.block[:] = rows[0]
            return
        start = 0
        for buffer, size in zip(bound.inputs, self._sizes, strict=True):
            buffer.reshape(len(rows), size)[:] = rows[:, start:start + size]
            start += size

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The output (..., outputs) float32 for ``x`` (..., inputs)."""
        x = np.asarray(x, dtype=np.float32)
        if x.shape[-1] != self.inputs:
            raise ValueError(f"expected inputs of size {self.inputs} in the last axis, got an "
                             f"array of shape {x.shape}")
        rows = x.reshape(-1, self.inputs)
        bound = self._bind(len(rows))
        self._fill(bound, rows)
        self.session.run_with_iobinding(bound.binding)
        return bound.output.reshape(*x.shape[:-1], -1).copy()


class OnnxPlanner(OnnxNetwork):
    """The planner's session called with the numpy planner's input (..., 2 + z_g):
    (sin phi, cos phi, z_g), of which phi = atan2(sin, cos) [rad] is the model's ``phase``;
    gives the logits (..., C)."""

    def __init__(self, session: onnxruntime.InferenceSession):
        super().__init__(session, "logits")
        self.inputs += 1  # sin, cos for the phase

    def _fill(self, bound: _Bound, rows: np.ndarray) -> None:
        phase, z_g = bound.inputs
        np.arctan2(rows[:, 0], rows[:, 1], out=phase)
        z_g[:] = rows[:, 2:]


class OnnxStaged(Staged):
    """The robot encoder's session with :class:`gaitor.numpy_mlp.StagedMLP`'s calls: ``start``
    freezes the input, the ``stages``-th ``step`` evaluates it whole and returns the output
    (the earlier ones return None), so the output arrives at the tick the staged numpy
    encoder's does.

    Raises:
        ValueError: if ``stages`` is not a positive int.
    """

    def __init__(self, network: OnnxNetwork, stages: int):
        super().__init__(stages)
        self.network = network

    def step(self) -> np.ndarray | None:
        """The output (outputs,) at the last stage, else None.

        Raises:
            RuntimeError: if no evaluation was started.
        """
        x = self._frozen()
        self._stage += 1
        if self._stage < self.stages:
            return None
        self._x = None
        return self.network(x)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        """The whole evaluation at once: (outputs,) for the input ``x``."""
        self.start(x)
        self._stage = self.stages - 1
        return self.step()


def selected_outputs(model: bytes, output: str, outputs: np.ndarray) -> bytes:
    """``model`` with only the entries ``outputs`` (indices into the flattened ``output``
    after the batch axis) of its output ``output``, which becomes (batch, len(outputs)): the
    last ``Gemm`` keeps only their rows, as the numpy runtime's ``NumpyMLP.select`` does
    (the decoder's rest of the horizon is not evaluated).

    Raises:
        ValueError: if ``output`` is not a ``Reshape`` of a ``Gemm`` with ``transB=1`` and
            constant weights (the graph ``torch.onnx.export`` writes for a ``view`` of a
            ``Linear``).
    """
    onnx = require("onnx")
    from onnx import numpy_helper

    m = onnx.load_from_string(model)
    nodes = {out: node for node in m.graph.node for out in node.output}
    reshape = nodes.get(output)
    gemm = nodes.get(reshape.input[0]) if reshape is not None else None
    weights = {i.name: i for i in m.graph.initializer}
    if (reshape is None or reshape.op_type != "Reshape" or gemm is None
            or gemm.op_type != "Gemm" or not set(gemm.input[1:]) <= set(weights)
            or {a.name: a.i for a in gemm.attribute}.get("transB") != 1):
        raise ValueError(f"{output!r} is not the Reshape of a Linear's Gemm (transB=1) in "
                         f"{m.graph.name!r}: expected a model of gaitor.onnx_export")
    for name in gemm.input[1:]:  # weight (out, in) and bias (out,): keep the rows
        kept = numpy_helper.to_array(weights[name])[outputs]
        weights[name].CopyFrom(numpy_helper.from_array(np.ascontiguousarray(kept), name))
    gemm.output[0] = output
    m.graph.node.remove(reshape)
    shape = nodes.get(reshape.input[1])  # the reshape's shape, a Constant of its own
    if shape is not None and not any(reshape.input[1] in n.input for n in m.graph.node):
        m.graph.node.remove(shape)
    value = next(v for v in m.graph.output if v.name == output)
    dims = value.type.tensor_type.shape.dim
    while len(dims) > 2:
        dims.pop()
    dims[1].dim_value = len(outputs)
    return m.SerializeToString()


def onnx_sessions(bundle: GaitorBundle, onnx_dir: str | Path = "") -> dict:
    """A session per network: of the files in ``onnx_dir`` (:func:`gaitor.onnx_export.
    read_models`), or, for ``""``, of the models exported from ``bundle`` in memory."""
    models = read_models(onnx_dir, bundle) if str(onnx_dir) else onnx_models(bundle)
    return {name: session(model) for name, model in models.items()}


def onnx_networks(bundle: GaitorBundle, encoder_stages: int,
                  onnx_dir: str | Path = "") -> RuntimeNetworks:
    """The runtime's networks on onnxruntime (the ONNX files in ``onnx_dir``, or exported from
    ``bundle`` at once for ``""``), with the numpy networks' inputs and outputs; the decoder
    in two sessions, each with the outputs of its numpy counterpart only
    (:func:`selected_outputs`)."""
    models = read_models(onnx_dir, bundle) if str(onnx_dir) else onnx_models(bundle)
    s = {name: session(models[name]) for name in NETWORKS if name != "decoder"}
    c = bundle.vae.config
    decoder = models["decoder"]
    decoders = {name: session(selected_outputs(decoder, "states", outputs)) for name, outputs in
                (("decoded", decoded_outputs(c.state_dim)),
                 ("feet", np.arange(c.state_dim)[STATE_SLICES["ee"]]))}  # of the next state
    return RuntimeNetworks(
        encoder=OnnxStaged(OnnxNetwork(s["robot_encoder"], "z_r_mean"), encoder_stages),
        terrain_encoder=OnnxNetwork(s["terrain_encoder"], "z_g"),
        decoder=OnnxNetwork(decoders["decoded"], "states"),
        foot_decoder=OnnxNetwork(decoders["feet"], "states"),
        predictor=OnnxNetwork(s["performance_predictor"], "contact_logits"),
        planner=OnnxPlanner(s["planner"]))


__all__ = ["OnnxNetwork", "OnnxPlanner", "OnnxStaged", "onnx_networks", "onnx_sessions",
           "session"]
