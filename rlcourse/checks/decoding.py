"""The grader side of a call: decode and validate the kernel's records into CallResults.

Records come from :func:`rlcourse.checks.calling.run_calls`, possibly in another process that
the student controls. Nothing in them is ever executed or unpickled: every value is
type-checked and turned into plain data (:mod:`rlcourse.checks.values`); anything malformed
becomes a :class:`CallResult` with an ``InvalidResult`` error, so the check fails.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rlcourse.checks.values import (
    ARRAY_KINDS,
    MAX_DEPTH,
    MAX_ELEMENTS,
    MAX_ITEMS,
    MAX_STDOUT,
    MAX_STR,
    CallResult,
    ExceptionInfo,
    GeneratorValue,
    ModuleValue,
    OpaqueValue,
    OptimizerValue,
    StateSpaceValue,
    TensorValue,
    TransferFunctionValue,
)

__all__ = ["decode", "records_to_results"]


class _Invalid(Exception):
    pass


def _need(cond: bool, what: str) -> None:
    if not cond:
        raise _Invalid(what)


def _array(obj: Any) -> np.ndarray:
    _need(type(obj) is np.ndarray, "expected a numpy array")
    _need(obj.dtype.kind in ARRAY_KINDS and obj.dtype.fields is None, "bad array dtype")
    _need(obj.dtype.hasobject is False, "object array")
    _need(obj.size <= MAX_ELEMENTS, "array too large")
    return obj


def _str(obj: Any, limit: int = MAX_STR + 100) -> str:
    _need(type(obj) is str, "expected a string")
    return obj[:limit]


def _bool(obj: Any) -> bool:
    _need(type(obj) is bool, "expected a bool")
    return obj


def _state(obj: Any, depth: int = 0) -> Any:
    _need(depth <= 7, "generator state nested too deeply")
    if obj is None or type(obj) in (bool, int, float, str):
        return obj
    if type(obj) is dict and obj.get("kind") == "ndarray" and set(obj) == {"kind", "array"}:
        return _array(obj["array"]).copy()
    _need(type(obj) is dict, "bad generator state")
    return {_str(k, 100): _state(v, depth + 1) for k, v in obj.items()}


def decode(obj: Any, depth: int = 0) -> Any:
    """Turn one untrusted record value into plain data (raises _Invalid on anything unexpected)."""
    _need(depth <= MAX_DEPTH + 1, "nested too deeply")
    if obj is None or type(obj) in (bool, int, float):
        return obj
    if type(obj) is str:
        return _str(obj)
    _need(type(obj) is dict, f"unexpected {type(obj).__name__}")
    kind = obj.get("kind")
    if kind == "ndarray":
        return _array(obj["array"]).copy()
    if kind == "npscalar":
        arr = _array(obj["array"])
        _need(arr.ndim == 0, "numpy scalar with a shape")
        return arr[()]
    if kind in ("tuple", "list"):
        items = obj["items"]
        _need(type(items) is list and len(items) <= MAX_ITEMS, "bad items")
        seq = [decode(x, depth + 1) for x in items]
        return tuple(seq) if kind == "tuple" else seq
    if kind == "dict":
        items = obj["items"]
        _need(type(items) is list and len(items) <= MAX_ITEMS, "bad items")
        out = {}
        for pair in items:
            _need(type(pair) is list and len(pair) == 2, "bad dict item")
            key = decode(pair[0], depth + 1)
            _need(key is None or type(key) in (bool, int, float, str, tuple), "bad dict key")
            out[key] = decode(pair[1], depth + 1)
        return out
    if kind == "tensor":
        arr = _array(obj["array"]).copy()
        shape = obj["shape"]
        _need(type(shape) is list and all(type(s) is int and s >= 0 for s in shape), "shape")
        _need(tuple(shape) == arr.shape, "tensor shape does not match its data")
        grad_fn = obj["grad_fn"]
        _need(grad_fn is None or type(grad_fn) is str, "grad_fn")
        return TensorValue(
            array=arr,
            dtype=_str(obj["dtype"], 40),
            shape=tuple(shape),
            requires_grad=_bool(obj["requires_grad"]),
            grad_fn=None if grad_fn is None else _str(grad_fn, 100),
            is_leaf=_bool(obj["is_leaf"]),
        )
    if kind == "module":
        params = _array_dict(obj["params"])
        flags = {_str(k, 300): _bool(v) for k, v in _dict(obj["requires_grad"]).items()}
        leaf = {_str(k, 300): _bool(v) for k, v in _dict(obj["is_leaf"]).items()}
        grads = {
            _str(k, 300): (None if v is None else _array(v).copy())
            for k, v in _dict(obj.get("grads", {})).items()
        }
        _need(grads.keys() <= params.keys(), "gradient of an unknown parameter")
        return ModuleValue(
            type=_str(obj["type"], 200),
            params=params,
            buffers=_array_dict(obj["buffers"]),
            requires_grad=flags,
            is_leaf=leaf,
            grads=grads,
        )
    if kind == "optimizer":
        return _optimizer(obj)
    if kind == "generator":
        return GeneratorValue(state=_state(obj["state"]))
    if kind == "tf":
        return TransferFunctionValue(
            num=_coeff_table(obj["num"]), den=_coeff_table(obj["den"]), dt=_dt(obj["dt"])
        )
    if kind == "ss":
        mats = {k: _array(obj[k]).copy() for k in "ABCD"}
        return StateSpaceValue(**mats, dt=_dt(obj["dt"]))
    if kind == "object":
        return OpaqueValue(type=_str(obj["type"], 200), repr=_str(obj["repr"], 400))
    raise _Invalid(f"unknown value kind {str(kind)[:40]!r}")


def _hyper(obj: Any, depth: int = 0) -> Any:
    _need(depth <= 1, "hyper-parameter nested too deeply")
    if obj is None or type(obj) in (bool, int, float):
        return obj
    if type(obj) is str:
        return _str(obj, 200)
    _need(type(obj) is list and len(obj) <= 8, "bad hyper-parameter")
    return tuple(_hyper(x, depth + 1) for x in obj)


def _optimizer(obj: Any) -> OptimizerValue:
    groups, state = obj["groups"], obj["state"]
    _need(type(groups) is list and len(groups) <= 64, "optimizer groups")
    _need(type(state) is list and len(state) <= MAX_ITEMS, "optimizer state")
    hyper, params = [], []
    for group in groups:
        g = _dict(group)
        hyper.append({_str(k, 100): _hyper(v) for k, v in _dict(g["hyper"]).items()})
        idx = g["params"]
        _need(type(idx) is list and all(type(i) is int for i in idx), "optimizer params")
        params.append(tuple(idx))
    flat = [i for group in params for i in group]
    _need(flat == list(range(len(state))), "optimizer parameters are not numbered in order")
    return OptimizerValue(
        type=_str(obj["type"], 200),
        hyper=tuple(hyper),
        params=tuple(params),
        state=tuple(_array_dict(s) for s in state),
    )


def _dict(obj: Any) -> dict:
    _need(type(obj) is dict and len(obj) <= MAX_ITEMS, "expected a dict")
    return obj


def _array_dict(obj: Any) -> dict[str, np.ndarray]:
    return {_str(k, 300): _array(v).copy() for k, v in _dict(obj).items()}


def _coeff_table(obj: Any) -> tuple[tuple[np.ndarray, ...], ...]:
    _need(type(obj) is list and len(obj) <= 64, "coefficient table")
    rows = []
    for row in obj:
        _need(type(row) is list and len(row) <= 64, "coefficient row")
        rows.append(tuple(_array(c).astype(float) for c in row))
    return tuple(rows)


def _dt(obj: Any) -> Any:
    _need(obj is None or type(obj) in (bool, float, int), "dt")
    return obj


_RECORD_KEYS = frozenset(
    (
        "value",
        "args",
        "kwargs",
        "grads",
        "grad_error",
        "error",
        "timed_out",
        "stdout",
        "stdout_chars",
        "elapsed",
        "skipped",
    )
)


def _result_from_record(rec: Any) -> CallResult:
    _need(type(rec) is dict and rec.keys() <= _RECORD_KEYS, "record is not a record dict")
    skipped = rec.get("skipped")
    error = rec.get("error")
    if error is not None:
        e = _dict(error)
        error = ExceptionInfo(_str(e["type"], 120), _str(e["message"], 600), _str(e["traceback"]))
    grads = rec.get("grads")
    if grads is not None:
        grads = {
            _str(k, 300): (None if v is None else _array(v).copy()) for k, v in _dict(grads).items()
        }
    grad_error = rec.get("grad_error")
    args = rec.get("args") or []
    kwargs = rec.get("kwargs") or {}
    _need(type(args) is list and type(kwargs) is dict, "args")
    stdout_chars = rec.get("stdout_chars", 0)
    elapsed = rec.get("elapsed", 0.0)
    _need(type(stdout_chars) is int and type(elapsed) in (int, float), "counters")
    return CallResult(
        value=decode(rec.get("value")),
        args=tuple([decode(a) for a in args]),
        kwargs={_str(k, 100): decode(v) for k, v in kwargs.items()} if kwargs else {},
        grads=grads,
        grad_error=None if grad_error is None else _str(grad_error, 600),
        error=error,
        timed_out=_bool(rec.get("timed_out", False)),
        stdout=_str(rec.get("stdout", ""), MAX_STDOUT + 100),
        stdout_chars=stdout_chars,
        elapsed=float(elapsed),
        skipped=None if skipped is None else _str(skipped, 200),
    )


def _invalid_result(reason: str) -> CallResult:
    return CallResult(
        error=ExceptionInfo(
            "InvalidResult", f"the grading process sent back an invalid record ({reason})"
        )
    )


def records_to_results(records: Any, n_calls: int) -> list[CallResult]:
    """Validate untrusted records (from :func:`run_calls` in another process) into CallResults.

    Anything malformed becomes a CallResult with an ``InvalidResult`` error (so the check
    fails); nothing is ever executed or unpickled.
    """
    if type(records) is not list or len(records) != n_calls:
        return [_invalid_result("wrong number of records") for _ in range(n_calls)]
    results = []
    for rec in records:
        try:
            results.append(_result_from_record(rec))
        except (_Invalid, KeyError, TypeError, ValueError, AttributeError) as exc:
            results.append(_invalid_result(str(exc)[:200]))
    return results
