"""The numpy MLP runner (expert.numpy_mlp), Gaitor's torch conversion and the staged
evaluation (gaitor.numpy_mlp)."""

import numpy as np
import pytest
import torch

from expert.numpy_mlp import NumpyMLP, elu
from gaitor.model import mlp
from gaitor.numpy_mlp import StagedMLP, from_torch


def two_layers(activation="elu"):
    w1 = np.array([[1.0, -1.0], [2.0, 0.0]])  # (in 2, out 2)
    w2 = np.array([[1.0], [3.0]])  # (in 2, out 1)
    return NumpyMLP([(w1, np.array([0.0, -1.0])), (w2, np.array([0.5]))], activation)


def test_layers_apply_x_at_w_plus_b_with_the_activation_between():
    net = two_layers()
    # hidden = [1*1 + 2*1, -1*1 - 1] = [3, -2]; elu -> [3, e^-2 - 1]; out = 3 + 3(e^-2 - 1) + 0.5
    assert net(np.array([1.0, 1.0]))[0] == pytest.approx(3 + 3 * np.expm1(-2.0) + 0.5)
    tanh = two_layers("tanh")(np.array([1.0, 1.0]))[0]
    assert tanh == pytest.approx(np.tanh(3.0) + 3 * np.tanh(-2.0) + 0.5)
    batch = net(np.array([[1.0, 1.0], [0.0, 0.0]]))
    assert batch.shape == (2, 1) and batch[1, 0] == pytest.approx(3 * np.expm1(-1.0) + 0.5)
    assert (net.inputs, net.outputs) == (2, 1)
    np.testing.assert_allclose(elu(np.array([-1.0, 0.0, 2.0])), [np.expm1(-1.0), 0.0, 2.0])


def test_from_linear_takes_torch_s_layout_and_select_keeps_outputs():
    rng = np.random.default_rng(0)
    w1, b1, w2, b2 = (rng.standard_normal(s) for s in ((4, 3), (4,), (5, 4), (5,)))
    net = NumpyMLP.from_linear([(w1, b1), (w2, b2)], "tanh")
    x = rng.standard_normal((2, 3))
    np.testing.assert_array_equal(net(x), np.tanh(x @ w1.T + b1) @ w2.T + b2)
    np.testing.assert_array_equal(net.select([4, 1])(x), net(x)[:, [4, 1]])
    assert net.select(slice(0, 2)).layers[0][0] is net.layers[0][0]  # shared, not copied


def test_bad_networks_are_refused():
    w = np.zeros((2, 3))
    with pytest.raises(ValueError, match="activation must be one of"):
        NumpyMLP([(w, np.zeros(3))], "relu")
    with pytest.raises(ValueError, match="layer 1 takes 2 inputs, the layer before gives 3"):
        NumpyMLP([(w, np.zeros(3)), (w, np.zeros(3))], "elu")
    with pytest.raises(ValueError, match=r"bias \(out,\)"):
        NumpyMLP([(w, np.zeros(2))], "elu")


def test_from_torch_evaluates_the_torch_module():
    torch.manual_seed(0)
    module = mlp(6, 5, 16, 3)
    x = torch.randn(3, 6)
    with torch.no_grad():
        expected = module(x).numpy()
    net = from_torch(module)
    assert net.layers[0][0].dtype == np.float32 and net.layers[0][0].shape == (6, 16)
    np.testing.assert_allclose(net(x.numpy()), expected, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(from_torch(module, slice(1, 3))(x.numpy()), expected[:, 1:3],
                               rtol=1e-5, atol=1e-6)


def test_staged_mlp_spreads_one_evaluation_exactly():
    torch.manual_seed(1)
    full = from_torch(mlp(40, 7, 32, 3))
    staged = StagedMLP(full, 8)
    x = np.random.default_rng(0).standard_normal(40).astype(np.float32)
    staged.start(x)
    outputs = [staged.step() for _ in range(8)]
    assert all(o is None for o in outputs[:7]) and not staged.busy
    np.testing.assert_allclose(outputs[7], full(x[None])[0], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(staged(x), outputs[7], rtol=0, atol=0)
    staged.start(x)
    staged.step()
    assert staged.busy
    staged.reset()
    assert not staged.busy
    with pytest.raises(RuntimeError, match="start"):
        staged.step()
    with pytest.raises(ValueError, match="stages"):
        StagedMLP(full, 0)
    with pytest.raises(ValueError, match="at most the first layer's 32 units"):
        StagedMLP(full, 33)
