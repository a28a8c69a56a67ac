"""Torch optimisers across the kernel boundary: the grader's side.

A check hands an optimiser to the student's function like any other argument, in the same
call as the modules whose parameters it steps::

    critic = CheckCritic(seed=1)
    opt = torch.optim.Adam(critic.parameters(), lr=0.01)
    res = c.call((critic, opt, batch), {})        # the batch is pickled at once: the kernel's
                                                  # copy of opt steps the kernel's copy of critic
    after = res.args[1]                           # an OptimizerValue
    after.steps()        # {"0.hidden.weight": 1, ...}: steps per parameter, named ARG.NAME
    after.params()       # which parameters it owns: ("0.hidden.weight", ...)

:func:`optimizer_value` turns the grader's own optimiser (e.g. the reference's, after the
reference step) into the same plain value, named after the same argument positions, so the
two compare key by key; :func:`describe` is its line in a feedback message's inputs.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import torch

from rlcourse.checks.calling import _naming, encode
from rlcourse.checks.decoding import decode
from rlcourse.checks.values import OptimizerValue

__all__ = ["optimizer_value", "describe", "HYPER_KEYS"]

HYPER_KEYS = ("lr", "betas", "momentum", "weight_decay", "eps")
"""The hyper-parameters :func:`describe` shows, when the optimiser has them."""


def optimizer_value(
    opt: torch.optim.Optimizer, owners: Mapping[str, torch.nn.Module]
) -> OptimizerValue:
    """``opt`` as the plain value a call would bring back, its parameters named after
    ``owners`` (argument position or keyword → the module passed there), e.g.
    ``optimizer_value(ref_opt, {"1": ref_critic})``."""
    if not isinstance(opt, torch.optim.Optimizer):
        raise TypeError(f"expected a torch.optim.Optimizer, got {type(opt).__name__}")
    with _naming([(str(k), m) for k, m in owners.items()]):
        value = decode(encode(opt))
    if not isinstance(value, OptimizerValue):  # encode never raises: it fell back to a repr
        raise TypeError(f"could not encode the optimiser {type(opt).__name__}")
    return value


def describe(opt: Any, owner: str) -> str:
    """One line for the inputs of a message: ``Adam(lr=0.01) over the critic's parameters``."""
    if isinstance(opt, torch.optim.Optimizer):
        group, name = opt.param_groups[0], type(opt).__name__
    elif isinstance(opt, OptimizerValue):
        group, name = opt.groups[0], opt.type.rsplit(".", 1)[-1]
    else:
        raise TypeError(f"expected an optimiser, got {type(opt).__name__}")
    shown = ", ".join(f"{k}={group[k]!r}" for k in HYPER_KEYS if k in group and group[k])
    return f"{name}({shown}) over {owner}'s parameters"
