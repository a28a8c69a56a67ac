"""Plain data: what a call of the student's function comes back as.

The kernel side (:mod:`rlcourse.checks.calling`) encodes whatever the student's function
returned into record values; the grader side (:mod:`rlcourse.checks.decoding`) validates them
into the frozen records below. The checks compare only these, never the student's objects.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "CallResult",
    "ExceptionInfo",
    "TensorValue",
    "ModuleValue",
    "OptimizerValue",
    "GeneratorValue",
    "TransferFunctionValue",
    "StateSpaceValue",
    "OpaqueValue",
]

MAX_STDOUT = 2_000  # characters of captured output kept per call
MAX_STR = 2_000  # characters kept of any string in a result
MAX_ITEMS = 20_000  # items kept of a list / tuple / dict
MAX_ELEMENTS = 2_000_000  # elements of one array
MAX_DEPTH = 12  # nesting of containers
ARRAY_KINDS = "biufc"  # bool, int, uint, float, complex: the only array dtypes that travel


@dataclass(frozen=True)
class ExceptionInfo:
    """The exception the student's code raised: type name, message, the last traceback lines."""

    type: str
    message: str
    traceback: str = ""

    def __str__(self) -> str:
        return f"{self.type}: {self.message}" if self.message else self.type


@dataclass(frozen=True)
class TensorValue:
    """A torch tensor as data: values (numpy), dtype name ("torch.float32"), shape, grad info."""

    array: np.ndarray
    dtype: str
    shape: tuple[int, ...]
    requires_grad: bool = False
    grad_fn: str | None = None
    is_leaf: bool = True


@dataclass(frozen=True)
class ModuleValue:
    """An ``nn.Module`` as data: parameters and buffers by name, grad flags per parameter."""

    type: str
    params: dict[str, np.ndarray]
    buffers: dict[str, np.ndarray]
    requires_grad: dict[str, bool]
    is_leaf: dict[str, bool]
    grads: dict[str, np.ndarray | None] = field(default_factory=dict)
    """Each parameter's ``.grad`` after the call (None: no gradient)."""


@dataclass(frozen=True)
class OptimizerValue:
    """A torch optimizer as data: its class, each param group's hyper-parameters (``lr``,
    ``betas``, ...) and the indices of its parameters, and per parameter index the state the
    optimizer keeps (Adam: ``step``, ``exp_avg``, ``exp_avg_sq`` as arrays; empty before the
    first step). Parameters are numbered in the order of the param groups."""

    type: str
    hyper: tuple[dict[str, Any], ...]
    params: tuple[tuple[int, ...], ...]
    state: tuple[dict[str, np.ndarray], ...]

    def steps(self) -> list[int]:
        """How many steps the optimizer took on each parameter (0 where it has no state)."""
        return [int(s["step"]) if "step" in s else 0 for s in self.state]


@dataclass(frozen=True)
class GeneratorValue:
    """A ``np.random.Generator`` as data: its bit generator's state (a JSON-like dict)."""

    state: Any


@dataclass(frozen=True)
class TransferFunctionValue:
    """A ``control.TransferFunction``: num/den coefficient arrays per (output, input), and dt."""

    num: tuple[tuple[np.ndarray, ...], ...]
    den: tuple[tuple[np.ndarray, ...], ...]
    dt: Any


@dataclass(frozen=True)
class StateSpaceValue:
    """A ``control.StateSpace``: A, B, C, D matrices and dt."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    dt: Any


@dataclass(frozen=True)
class OpaqueValue:
    """Anything else: its type name and a short repr (never the object itself)."""

    type: str
    repr: str


@dataclass
class CallResult:
    """What one call of the student's function did, as plain data."""

    value: Any = None
    args: tuple[Any, ...] = ()
    kwargs: dict[str, Any] = field(default_factory=dict)
    grads: dict[str, np.ndarray | None] | None = None
    grad_error: str | None = None
    error: ExceptionInfo | None = None
    timed_out: bool = False
    stdout: str = ""
    stdout_chars: int = 0
    elapsed: float = 0.0
    skipped: str | None = None

    @property
    def ok(self) -> bool:
        """True when the call returned normally (no exception, no timeout, not skipped)."""
        return self.error is None and not self.timed_out and self.skipped is None
