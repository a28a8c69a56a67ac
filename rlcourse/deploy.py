"""Deploy a trained policy: the lecture's last workflow step, like MATLAB's
``generatePolicyFunction`` (which writes ``evaluatePolicy.m`` + ``agentData.mat``).

``export_policy(agent, directory)`` writes two files that need numpy only, not torch:

- ``policy_data.npz``: the weights and the layer recipe (linear, relu, tanh, scale);
- ``evaluate_policy.py``: ``evaluate_policy(observation) -> action`` computing the forward
  pass with numpy (greedy argmax for a DQN critic; tanh and scaling to the action bounds for a
  DDPG actor).

``load_policy(directory)`` imports that module and returns its ``evaluate_policy``.
Agents describe their policy with ``agent.policy_network()`` (see ``rlcourse.agents.base``).
"""

from __future__ import annotations

import importlib.util
import itertools
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from torch import nn

from rlcourse.agents.base import PolicyNetwork
from rlcourse.agents.networks import ScalingLayer

__all__ = ["export_policy", "load_policy", "MODULE_NAME", "DATA_NAME"]

MODULE_NAME = "evaluate_policy.py"
DATA_NAME = "policy_data.npz"

_MODULE_SOURCE = '''"""Policy exported by rlcourse.deploy.export_policy; needs numpy only.

    from evaluate_policy import evaluate_policy
    action = evaluate_policy(observation)

The layer recipe and weights are in policy_data.npz next to this file.
"""

import os

import numpy as np

_HERE = os.path.dirname(os.path.abspath(__file__))
with np.load(os.path.join(_HERE, "policy_data.npz"), allow_pickle=False) as _data:
    DATA = {key: _data[key] for key in _data.files}
LAYERS = [str(name) for name in DATA["layers"]]
KIND = str(DATA["kind"])


def forward(observation):
    """The network's output for one observation (Q values or the action)."""
    x = np.asarray(observation, dtype=np.float64).reshape(-1)
    for i, layer in enumerate(LAYERS):
        if layer == "linear":
            x = DATA[f"weight_{i}"] @ x + DATA[f"bias_{i}"]
        elif layer == "relu":
            x = np.maximum(x, 0.0)
        elif layer == "tanh":
            x = np.tanh(x)
        elif layer == "scale":
            x = x * DATA[f"scale_{i}"] + DATA[f"bias_{i}"]
        else:
            raise ValueError(f"unknown layer {layer!r} in policy_data.npz")
    return x


def evaluate_policy(observation):
    """The action of the exported policy for one observation."""
    y = forward(observation)
    if KIND == "greedy":
        return int(np.argmax(y)) + int(DATA["action_start"])  # argmax_A Q(S, A)
    action = np.clip(y, DATA["action_low"], DATA["action_high"])
    return action.astype(np.float32).reshape(DATA["action_shape"])
'''


def _flatten(module: nn.Module) -> Iterator[nn.Module]:
    if isinstance(module, nn.Sequential):
        for child in module:
            yield from _flatten(child)
    elif not isinstance(module, nn.Identity):
        yield module


def _recipe(network: nn.Module) -> tuple[list[str], dict[str, np.ndarray]]:
    layers: list[str] = []
    arrays: dict[str, np.ndarray] = {}
    for i, module in enumerate(_flatten(network)):
        if isinstance(module, nn.Linear):
            layers.append("linear")
            arrays[f"weight_{i}"] = module.weight.detach().double().numpy()
            bias = module.bias
            arrays[f"bias_{i}"] = (
                bias.detach().double().numpy()
                if bias is not None
                else np.zeros(module.out_features)
            )
        elif isinstance(module, nn.ReLU):
            layers.append("relu")
        elif isinstance(module, nn.Tanh):
            layers.append("tanh")
        elif isinstance(module, ScalingLayer):
            layers.append("scale")
            arrays[f"scale_{i}"] = module.scale.detach().double().numpy()
            arrays[f"bias_{i}"] = module.bias.detach().double().numpy()
        else:
            raise TypeError(
                f"cannot export a {type(module).__name__} layer: policy networks may contain "
                "Linear, ReLU, Tanh and ScalingLayer only"
            )
    return layers, arrays


def export_policy(agent: Any, directory: str | os.PathLike) -> Path:
    """Write ``evaluate_policy.py`` and ``policy_data.npz`` for ``agent`` into ``directory``.

    ``agent`` must provide ``policy_network() -> PolicyNetwork`` (DQNAgent, DDPGAgent,
    ReinforceAgent). Returns the directory.
    """
    if not callable(getattr(agent, "policy_network", None)):
        raise TypeError(f"{type(agent).__name__} has no policy_network(): it cannot be exported")
    spec: PolicyNetwork = agent.policy_network()
    if spec.kind not in ("greedy", "deterministic"):
        raise ValueError(f"unknown policy kind {spec.kind!r}")
    layers, arrays = _recipe(spec.network)
    space = agent.action_space
    if spec.kind == "greedy":
        if not isinstance(space, gym.spaces.Discrete):
            raise TypeError("a greedy (argmax) policy needs a Discrete action space")
        extra = {"action_start": np.array(int(space.start))}
    else:
        extra = {
            "action_low": np.asarray(space.low, dtype=np.float64),
            "action_high": np.asarray(space.high, dtype=np.float64),
            "action_shape": np.asarray(space.shape, dtype=np.int64),
        }
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    np.savez(
        directory / DATA_NAME,
        layers=np.array(layers),
        kind=np.array(spec.kind),
        **arrays,
        **extra,
    )
    (directory / MODULE_NAME).write_text(_MODULE_SOURCE)
    return directory


_counter = itertools.count()


def load_policy(directory: str | os.PathLike) -> Callable[[np.ndarray], Any]:
    """Import the exported ``evaluate_policy`` from ``directory`` (numpy only)."""
    path = Path(directory) / MODULE_NAME
    if not path.is_file() or not (Path(directory) / DATA_NAME).is_file():
        raise FileNotFoundError(
            f"{directory} has no exported policy ({MODULE_NAME} + {DATA_NAME}): "
            "run rlcourse.deploy.export_policy(agent, directory) first"
        )
    spec = importlib.util.spec_from_file_location(f"_rlcourse_policy_{next(_counter)}", path)
    assert spec is not None and spec.loader is not None  # a .py file always has a loader
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.evaluate_policy
