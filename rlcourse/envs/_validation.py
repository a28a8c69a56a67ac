"""Action checks shared by the environments: clear errors for bad actions, cheap for good ones."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["scalar_action", "discrete_action"]


def scalar_action(action: Any, low: float, high: float) -> float:
    """Turn a one-dimensional Box action into a float clipped to ``[low, high]``.

    Accepts an array of shape (1,) (what ``action_space.sample()`` and the agents give) or a
    scalar (a Python float, numpy scalar or 0-d array, as a classical controller may return).

    Raises
    ------
    ValueError
        If the action is not numeric, has another shape, or is NaN or infinite.
    """
    # Fast path: the float32 (1,) array an agent hands over. Plain floats are cheaper than numpy.
    if type(action) is np.ndarray and action.shape == (1,):
        u = float(action[0])
    elif type(action) is float:
        u = action
    else:
        try:
            arr = np.asarray(action, dtype=np.float64)
        except (TypeError, ValueError):
            raise ValueError(
                f"action {action!r} is not a number: expected a float array of shape (1,) "
                f"with a value in [{low:g}, {high:g}]"
            ) from None
        if arr.shape not in ((1,), ()):
            raise ValueError(
                f"action has shape {arr.shape}, expected (1,) (one value in [{low:g}, {high:g}])"
            )
        u = float(arr.reshape(-1)[0])
    if not math.isfinite(u):
        raise ValueError(f"action is {u}, expected a finite value in [{low:g}, {high:g}]")
    # Out-of-range actions are saturated, as the MATLAB models' Saturation blocks do.
    return high if u > high else (low if u < low else u)


def discrete_action(action: Any, n: int) -> int:
    """Turn a ``Discrete(n)`` action (int, numpy integer, 0-d or (1,) array) into an int.

    Raises
    ------
    ValueError
        If the action is not an integer in ``0..n-1`` (NaN, 1.5, 3 for n = 3, a (2,) array ...).
    """
    if type(action) is int or isinstance(action, np.integer):
        index = int(action)
    else:
        try:
            arr = np.asarray(action)
        except (TypeError, ValueError):
            arr = np.asarray(None)
        if arr.shape not in ((), (1,)):
            raise ValueError(
                f"action has shape {arr.shape}, expected a single integer in 0..{n - 1}"
            )
        value = arr.reshape(-1)[0]
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
            raise ValueError(f"action {action!r} is not an integer: expected one of 0..{n - 1}")
        if not (math.isfinite(float(value)) and float(value).is_integer()):
            raise ValueError(f"action is {value}, expected an integer in 0..{n - 1}")
        index = int(value)
    if not 0 <= index < n:
        raise ValueError(f"action {index} is out of range: expected an integer in 0..{n - 1}")
    return index
