"""Call student code and get back plain data only.

Every check calls the student's function through :func:`call` or :func:`call_many`. A call
returns a :class:`CallResult` holding *plain data*: the result and the arguments as they are
after the call, converted to numpy arrays, Python scalars, strings, tuples, dicts and a few
small frozen records (:class:`TensorValue`, :class:`ModuleValue`, ...), plus the exception the
function raised, a timeout flag, the gradients the check asked for and the (capped) output.

Two ways to run:

* **In-process** (a notebook): the arguments are deep-copied as one batch (so a random
  generator shared by several calls stays shared), each call runs under a time limit
  (``signal.setitimer`` in the main thread; a traced worker thread elsewhere) with its output
  captured and capped.
* **Remote** (the grader): when ``fn`` has a method ``__rlcourse_remote_call__(calls, timeout)``
  the whole batch goes to it. In the other process :func:`run_calls` produces the records (JSON
  types plus numpy arrays, see :func:`dumps_records` for a wire format); back here
  :func:`records_to_results` validates them. Nothing from the other process is executed or
  unpickled: arrays are loaded with ``allow_pickle=False`` and every record is type-checked.

Record format (what :func:`run_calls` returns, one dict per call)::

    {"value": V, "args": [V, ...], "kwargs": {name: V}, "grads": {name: array|None}|None,
     "grad_error": str|None, "error": {"type", "message", "traceback"}|None,
     "timed_out": bool, "stdout": str, "stdout_chars": int, "elapsed": float,
     "skipped": str (only on calls not run: after a timeout, an error, or the batch budget)}

where a value V is None, bool, int, float, str, or a dict with a "kind" key: "ndarray" and
"npscalar" (``array``), "tensor", "module", "generator", "tf", "ss", "tuple", "list", "dict",
"object" (type name and a capped repr).
"""

from __future__ import annotations

import contextlib
import copy
import gc
import io
import json
import math
import os
import pickle
import signal
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "CallResult",
    "ExceptionInfo",
    "TensorValue",
    "ModuleValue",
    "GeneratorValue",
    "TransferFunctionValue",
    "StateSpaceValue",
    "OpaqueValue",
    "DEFAULT_TIMEOUT",
    "call",
    "call_many",
    "run_calls",
    "records_to_results",
    "dumps_records",
    "loads_records",
    "default_timeout",
    "call_with",
]

DEFAULT_TIMEOUT = 2.0  # seconds per call; env RLCOURSE_CHECK_TIMEOUT overrides
BATCH_BUDGET = 10.0  # seconds for a whole batch; the rest of the batch is skipped after it
MAX_STDOUT = 2_000  # characters of captured output kept per call
MAX_STR = 2_000  # characters kept of any string in a result
MAX_ITEMS = 20_000  # items kept of a list / tuple / dict
MAX_ELEMENTS = 2_000_000  # elements of one array
MAX_DEPTH = 12  # nesting of containers
_ARRAY_KINDS = "biufc"  # bool, int, uint, float, complex: the only array dtypes that travel


def default_timeout() -> float:
    """The per-call time limit in seconds (env ``RLCOURSE_CHECK_TIMEOUT`` overrides 2 s)."""
    try:
        value = float(os.environ.get("RLCOURSE_CHECK_TIMEOUT", DEFAULT_TIMEOUT))
    except ValueError:
        return DEFAULT_TIMEOUT
    return value if math.isfinite(value) and value > 0 else DEFAULT_TIMEOUT


# --------------------------------------------------------------------------- plain values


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


# --------------------------------------------------------------------------- encoding (child)


def _short(text: str, limit: int = MAX_STR) -> str:
    return text if len(text) <= limit else text[:limit] + f"… [{len(text) - limit} more chars]"


def _type_name(obj: Any) -> str:
    t = type(obj)
    module = getattr(t, "__module__", "") or ""
    name = getattr(t, "__qualname__", getattr(t, "__name__", "object"))
    return name if module in ("builtins", "") else f"{module}.{name}"


def _safe_repr(obj: Any) -> str:
    try:
        return _short(repr(obj), 300)
    except BaseException as exc:  # noqa: BLE001 - a student's __repr__ may do anything
        if isinstance(exc, _Deadline):
            raise
        return f"<{_type_name(obj)} (repr failed)>"


def _plain_array(array: np.ndarray) -> np.ndarray | None:
    if array.dtype.kind not in _ARRAY_KINDS or array.dtype.fields is not None:
        return None
    if array.size > MAX_ELEMENTS:
        return None
    return np.array(array, copy=True, order="C")


def _tensor_record(t: Any) -> dict[str, Any]:
    import torch

    d = t.detach()
    if d.layout != torch.strided or d.device.type == "meta":
        raise TypeError("unsupported tensor layout")
    d = d.cpu()
    if d.dtype == torch.bfloat16 or d.dtype == torch.float16:
        arr = d.to(torch.float32).numpy()
    else:
        arr = d.resolve_conj().resolve_neg().numpy()
    plain = _plain_array(arr)
    if plain is None:
        raise TypeError("tensor too large or of an unsupported dtype")
    return {
        "kind": "tensor",
        "array": plain,
        "dtype": str(t.dtype),
        "shape": [int(s) for s in t.shape],
        "requires_grad": bool(t.requires_grad),
        "grad_fn": None if t.grad_fn is None else type(t.grad_fn).__name__,
        "is_leaf": bool(t.is_leaf),
    }


def _module_record(m: Any) -> dict[str, Any]:
    params, flags, leaf = {}, {}, {}
    for name, p in m.named_parameters(recurse=True, remove_duplicate=False):
        params[name] = _plain_array(p.detach().cpu().numpy())
        flags[name] = bool(p.requires_grad)
        leaf[name] = bool(p.is_leaf)
    buffers = {}
    for name, b in m.named_buffers(recurse=True, remove_duplicate=False):
        if b is not None:
            buffers[name] = _plain_array(b.detach().cpu().numpy())
    if any(v is None for v in params.values()) or any(v is None for v in buffers.values()):
        raise TypeError("module state too large or of an unsupported dtype")
    return {
        "kind": "module",
        "type": _type_name(m),
        "params": params,
        "buffers": buffers,
        "requires_grad": flags,
        "is_leaf": leaf,
    }


def _json_like(obj: Any, depth: int = 0) -> Any:
    """Generator states are dicts of str/int; keep exactly that, nothing else."""
    if depth > 6:
        raise TypeError("state nested too deeply")
    if obj is None or isinstance(obj, bool | int | float | str):
        return obj
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.ndarray):
        return {"kind": "ndarray", "array": _plain_array(obj)}
    if isinstance(obj, dict):
        return {str(k): _json_like(v, depth + 1) for k, v in obj.items()}
    raise TypeError(f"unexpected {type(obj).__name__} in generator state")


def _encode(obj: Any, depth: int = 0) -> Any:
    """Convert any object to a record value (JSON types + numpy arrays)."""
    if depth > MAX_DEPTH:
        return {"kind": "object", "type": _type_name(obj), "repr": "<nested too deeply>"}
    try:
        return _encode_inner(obj, depth)
    except _Deadline:
        raise
    except BaseException:  # noqa: BLE001 - conversion of untrusted objects must not fail
        return {"kind": "object", "type": _unplain_type(obj), "repr": _safe_repr(obj)}


def _unplain_type(obj: Any) -> str:
    """The type name of an object that could not be converted; arrays and tensors too large
    (or of a dtype) to travel say their shape and dtype."""
    name = _type_name(obj)
    try:
        if type(obj) is np.ndarray or name == "torch.Tensor":
            shape = tuple(int(n) for n in obj.shape)
            return f"{name} of shape {shape} ({str(obj.dtype).replace('torch.', '')})"[:200]
    except BaseException as exc:  # noqa: BLE001
        if isinstance(exc, _Deadline):
            raise
    return name


def _encode_inner(obj: Any, depth: int) -> Any:
    if obj is None or type(obj) in (bool, int, str):
        return _short(obj) if type(obj) is str else obj
    if type(obj) is float:
        return obj
    if isinstance(obj, np.str_):  # e.g. rng.choice(["forward", "rotate"])
        return _short(str(obj))
    if isinstance(obj, np.generic):
        arr = _plain_array(np.asarray(obj))
        if arr is None:
            raise TypeError("unsupported numpy scalar")
        return {"kind": "npscalar", "array": arr}
    if type(obj) is np.ndarray:
        arr = _plain_array(obj)
        if arr is None:
            raise TypeError("unsupported array")
        return {"kind": "ndarray", "array": arr}
    if type(obj) in (tuple, list) or (
        isinstance(obj, tuple) and isinstance(getattr(type(obj), "_fields", None), tuple)
    ):  # a namedtuple travels as a plain tuple
        kind = "list" if type(obj) is list else "tuple"
        items = [_encode(x, depth + 1) for x in list(obj)[:MAX_ITEMS]]
        return {"kind": kind, "items": items, "truncated": len(obj) > MAX_ITEMS}
    if type(obj) is dict:
        pairs = list(obj.items())[:MAX_ITEMS]
        items = [[_encode(k, depth + 1), _encode(v, depth + 1)] for k, v in pairs]
        return {"kind": "dict", "items": items, "truncated": len(obj) > MAX_ITEMS}
    if type(obj) is np.random.Generator:
        return {"kind": "generator", "state": _json_like(obj.bit_generator.state)}
    mod = type(obj).__module__ or ""
    if mod.startswith("torch"):
        import torch

        if isinstance(obj, torch.Tensor):
            return _tensor_record(obj)
    if "torch" in sys.modules:
        import torch

        if isinstance(obj, torch.nn.Module):
            return _module_record(obj)
        if isinstance(obj, torch.Tensor):
            return _tensor_record(obj)
    if "control" in sys.modules:
        import control

        if isinstance(obj, control.TransferFunction):
            num = [[_plain_array(np.asarray(c, dtype=float)) for c in row] for row in obj.num]
            den = [[_plain_array(np.asarray(c, dtype=float)) for c in row] for row in obj.den]
            return {"kind": "tf", "num": num, "den": den, "dt": _encode_dt(obj.dt)}
        if isinstance(obj, control.StateSpace):
            mats = {k: _plain_array(np.asarray(getattr(obj, k), dtype=float)) for k in "ABCD"}
            return {"kind": "ss", **mats, "dt": _encode_dt(obj.dt)}
    return {"kind": "object", "type": _type_name(obj), "repr": _safe_repr(obj)}


def _encode_dt(dt: Any) -> Any:
    if dt is None or isinstance(dt, bool):
        return dt
    return float(dt)


# --------------------------------------------------------------------------- time limit


class _Deadline(BaseException):
    """Raised inside the student's code when the time limit is reached (not an Exception, so
    ``except Exception`` in student code does not swallow it)."""


class _CappedWriter(io.TextIOBase):
    """A stdout/stderr stand-in that keeps the first MAX_STDOUT characters and counts the rest."""

    def __init__(self, cap: int = MAX_STDOUT) -> None:
        self.cap, self.parts, self.kept, self.total = cap, [], 0, 0

    def write(self, s: Any) -> int:
        s = s if isinstance(s, str) else str(s)
        self.total += len(s)
        if self.kept < self.cap:
            piece = s[: self.cap - self.kept]
            self.parts.append(piece)
            self.kept += len(piece)
        return len(s)

    def writable(self) -> bool:
        return True

    def isatty(self) -> bool:
        return False

    def getvalue(self) -> str:
        return "".join(self.parts)


def _signal_usable() -> bool:
    return hasattr(signal, "setitimer") and threading.current_thread() is threading.main_thread()


_ALARMS = {"fired": 0}  # how often the deadline fired during the current call
_THIS_FILE = __file__


def _escalation_tracer(frame: Any, event: str, arg: Any) -> Any:
    """After a swallowed deadline: raise again at every line of the student's code, so even an
    ``except BaseException: pass`` inside a loop cannot keep the call running."""
    if frame.f_code.co_filename == _THIS_FILE:
        return None
    if event in ("call", "line"):
        raise _Deadline
    return _escalation_tracer


def _escalate(frame: Any) -> None:
    sys.settrace(_escalation_tracer)
    while frame is not None and frame.f_code.co_filename != _THIS_FILE:
        frame.f_trace_lines = True
        frame.f_trace = _escalation_tracer
        frame = frame.f_back


def _on_alarm(signum: int, frame: Any) -> None:
    _ALARMS["fired"] += 1
    if _ALARMS["fired"] > 1:  # the first deadline was caught by the student's code
        _escalate(frame)
    raise _Deadline


@contextlib.contextmanager
def _alarm_handler():
    """Install the SIGALRM handler once for a batch; give back any timer that was running."""
    previous = signal.signal(signal.SIGALRM, _on_alarm)
    outer_delay, outer_interval = signal.setitimer(signal.ITIMER_REAL, 0)
    start = time.monotonic()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, signal.SIG_DFL if previous is None else previous)
        if outer_delay > 0:  # someone else's timer was running: give it back what is left
            left = max(outer_delay - (time.monotonic() - start), 1e-3)
            signal.setitimer(signal.ITIMER_REAL, left, outer_interval)


def _run_traced(target: Callable[[], None], seconds: float) -> bool:
    """Fallback away from the main thread: run ``target`` in a daemon thread whose tracer raises
    the deadline when time is up. Returns True when it timed out."""
    deadline = time.monotonic() + seconds

    def tracer(frame: Any, event: str, arg: Any) -> Any:
        if time.monotonic() > deadline:
            raise _Deadline
        return tracer

    def body() -> None:
        sys.settrace(tracer)
        try:
            target()
        except _Deadline:
            pass
        finally:
            sys.settrace(None)

    worker = threading.Thread(target=body, daemon=True, name="rlcourse-check-call")
    worker.start()
    worker.join(seconds + 0.1)
    return worker.is_alive()


# --------------------------------------------------------------------------- running (child)


def _exception_record(exc: BaseException) -> dict[str, str]:
    try:
        message = _short(str(exc), 500)
    except BaseException:  # noqa: BLE001
        message = "<message could not be shown>"
    try:
        lines = traceback.format_exception(type(exc), exc, exc.__traceback__)
        tb = _short("".join(lines[-4:]), 1500)
    except BaseException:  # noqa: BLE001
        tb = ""
    return {"type": _short(type(exc).__name__, 100), "message": message, "traceback": tb}


def _named_args(args: Sequence[Any], kwargs: dict[str, Any]) -> list[tuple[str, Any]]:
    return [(str(i), a) for i, a in enumerate(args)] + [(str(k), v) for k, v in kwargs.items()]


def _clear_grads(named: list[tuple[str, Any]]) -> None:
    import torch

    for _, a in named:
        if isinstance(a, torch.nn.Module):
            for p in a.parameters():
                p.grad = None
        elif isinstance(a, torch.Tensor) and a.is_leaf and a.requires_grad:
            a.grad = None


def _collect_grads(named: list[tuple[str, Any]]) -> dict[str, Any]:
    import torch

    grads: dict[str, Any] = {}
    for name, a in named:
        if isinstance(a, torch.nn.Module):
            for pname, p in a.named_parameters():
                grads[f"{name}.{pname}"] = (
                    None if p.grad is None else _plain_array(p.grad.detach().cpu().numpy())
                )
        elif isinstance(a, torch.Tensor) and a.is_leaf and a.requires_grad:
            grads[name] = None if a.grad is None else _plain_array(a.grad.detach().cpu().numpy())
    return grads


def _backward(value: Any, args: Sequence[Any], kwargs: dict[str, Any], rec: dict) -> None:
    import torch

    if not isinstance(value, torch.Tensor):
        rec["grad_error"] = "the result is not a tensor"
        return
    if not value.requires_grad or value.grad_fn is None:
        rec["grad_error"] = "the result does not require grad (no autograd graph behind it)"
        return
    if value.numel() != 1:
        rec["grad_error"] = f"the result has {value.numel()} elements, not one"
        return
    named = _named_args(args, kwargs)
    try:
        with torch.enable_grad():
            value.reshape(()).backward()
    except _Deadline:
        raise
    except BaseException as exc:  # noqa: BLE001
        rec["grad_error"] = f"backward() failed: {_exception_record(exc)['message']}"
        return
    rec["grads"] = _collect_grads(named)


def _one_call(
    fn: Callable[..., Any], args: Sequence[Any], kwargs: dict[str, Any], options: dict
) -> dict[str, Any]:
    """Run one call and fill its record (the caller provides the time limit)."""
    rec: dict[str, Any] = {"value": None, "args": [], "kwargs": {}, "grads": None}
    rec.update(grad_error=None, error=None, timed_out=False)
    torch_state = _torch_state()
    try:
        if options.get("backward"):
            _clear_grads(_named_args(args, kwargs))
        value = fn(*args, **kwargs)
        if options.get("backward"):
            _backward(value, args, kwargs, rec)
        rec["value"] = _encode(value)
        if options.get("record_args", True):
            rec["args"] = [_encode(a) for a in args]
            rec["kwargs"] = {str(k): _encode(v) for k, v in kwargs.items()}
    except _Deadline:
        raise
    except BaseException as exc:  # noqa: BLE001 - student code may raise anything, even SystemExit
        rec["error"] = _exception_record(exc)
    finally:
        _restore_torch_state(torch_state)
    return rec


def _torch_state() -> Any:
    if "torch" not in sys.modules:
        return None
    import torch

    return (torch.is_grad_enabled(), torch.get_default_dtype())


def _restore_torch_state(state: Any) -> None:
    if state is None:
        return
    import torch

    if torch.is_grad_enabled() != state[0]:
        torch.set_grad_enabled(state[0])
    if torch.get_default_dtype() != state[1]:
        torch.set_default_dtype(state[1])


def _timed_call(
    fn: Callable[..., Any],
    args: Sequence[Any],
    kwargs: dict,
    options: dict,
    timeout: float,
    use_signal: bool,
) -> dict[str, Any]:
    out = _CappedWriter()
    holder: dict[str, Any] = {}
    start = time.perf_counter()

    def target() -> None:
        saved = sys.stdout, sys.stderr
        sys.stdout = sys.stderr = out
        try:
            holder["rec"] = _one_call(fn, args, kwargs, options)
        finally:
            sys.stdout, sys.stderr = saved

    timed_out = False
    if use_signal:
        _ALARMS["fired"] = 0
        outer_trace = sys.gettrace()
        try:
            try:
                # Re-arm every 50 ms in case the student's code swallows the first alarm; from
                # the second alarm on, every line of the student's code raises (_escalate).
                signal.setitimer(signal.ITIMER_REAL, timeout, 0.05)
                target()
            finally:
                signal.setitimer(signal.ITIMER_REAL, 0)
                if _ALARMS["fired"] > 1:
                    sys.settrace(outer_trace)
        except _Deadline:
            timed_out = True
        if _ALARMS["fired"] > 0:
            # the deadline was reached, even if the student's code caught it and returned or
            # raised something else: it is a timeout
            timed_out = True
    else:
        timed_out = _run_traced(target, timeout) or "rec" not in holder
    rec = holder.get("rec") if not timed_out else None
    if rec is None:
        rec = {"value": None, "args": [], "kwargs": {}, "grads": None, "grad_error": None}
        rec.update(error=None, timed_out=True)
    rec["stdout"] = out.getvalue()
    rec["stdout_chars"] = out.total
    rec["elapsed"] = time.perf_counter() - start
    return rec


def _skipped_record(reason: str) -> dict[str, Any]:
    return {
        "value": None,
        "args": [],
        "kwargs": {},
        "grads": None,
        "grad_error": None,
        "error": None,
        "timed_out": False,
        "stdout": "",
        "stdout_chars": 0,
        "elapsed": 0.0,
        "skipped": reason,
    }


def run_calls(
    fn: Callable[..., Any], calls: Sequence[tuple[tuple, dict, dict]], timeout: float
) -> list[dict[str, Any]]:
    """Run a batch of calls of ``fn`` here and return one plain record per call.

    This is what the grader's child process runs for a remote proxy. ``calls`` is a list of
    ``(args, kwargs, options)``; options: ``backward`` (call ``.backward()`` on a scalar tensor
    result and record the gradients of module parameters and leaf tensors that require grad)
    and ``record_args`` (default True: record the arguments after the call). After a timeout the
    rest of the batch is skipped (``"skipped"`` says why); so it is after an exception in a
    call whose options have ``stop_on_error``, and once the batch has run BATCH_BUDGET
    seconds. Records hold only JSON types and numpy arrays (see :func:`dumps_records`).
    """
    records: list[dict[str, Any]] = []
    use_signal = _signal_usable()
    with (
        _alarm_handler() if use_signal else contextlib.nullcontext(),
        warnings.catch_warnings(),  # the student's warnings would only clutter the feedback
    ):
        warnings.simplefilter("ignore")
        budget_end = time.monotonic() + BATCH_BUDGET
        stopped: str | None = None
        for args, kwargs, options in calls:
            if stopped is None and time.monotonic() > budget_end:
                stopped = f"the batch of {len(calls)} calls ran longer than {BATCH_BUDGET:g} s"
            if stopped is not None:
                records.append(_skipped_record(stopped))
                continue
            options = dict(options or {})
            rec = _timed_call(fn, tuple(args), dict(kwargs), options, timeout, use_signal)
            if rec["timed_out"]:
                stopped = "an earlier call timed out"
            elif rec["error"] is not None and options.get("stop_on_error"):
                stopped = "an earlier call raised an exception"
            records.append(rec)
    return records


# --------------------------------------------------------------------------- validation (parent)


class _Invalid(Exception):
    pass


def _need(cond: bool, what: str) -> None:
    if not cond:
        raise _Invalid(what)


def _array(obj: Any) -> np.ndarray:
    _need(type(obj) is np.ndarray, "expected a numpy array")
    _need(obj.dtype.kind in _ARRAY_KINDS and obj.dtype.fields is None, "bad array dtype")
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


def _decode(obj: Any, depth: int = 0) -> Any:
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
        seq = [_decode(x, depth + 1) for x in items]
        return tuple(seq) if kind == "tuple" else seq
    if kind == "dict":
        items = obj["items"]
        _need(type(items) is list and len(items) <= MAX_ITEMS, "bad items")
        out = {}
        for pair in items:
            _need(type(pair) is list and len(pair) == 2, "bad dict item")
            key = _decode(pair[0], depth + 1)
            _need(key is None or type(key) in (bool, int, float, str, tuple), "bad dict key")
            out[key] = _decode(pair[1], depth + 1)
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
        return ModuleValue(
            type=_str(obj["type"], 200),
            params=params,
            buffers=_array_dict(obj["buffers"]),
            requires_grad=flags,
            is_leaf=leaf,
        )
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
        value=_decode(rec.get("value")),
        args=tuple([_decode(a) for a in args]),
        kwargs={_str(k, 100): _decode(v) for k, v in kwargs.items()} if kwargs else {},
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


# --------------------------------------------------------------------------- wire format


def _strip_arrays(obj: Any, arrays: dict[str, np.ndarray]) -> Any:
    if isinstance(obj, np.ndarray):
        key = f"a{len(arrays)}"
        arrays[key] = obj
        return {"__array__": key}
    if isinstance(obj, dict):
        return {k: _strip_arrays(v, arrays) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_strip_arrays(v, arrays) for v in obj]
    return obj


def _put_arrays(obj: Any, arrays: Any) -> Any:
    if type(obj) is dict:
        if set(obj) == {"__array__"}:
            return arrays[_str(obj["__array__"], 20)]
        return {k: _put_arrays(v, arrays) for k, v in obj.items()}
    if type(obj) is list:
        return [_put_arrays(v, arrays) for v in obj]
    return obj


def dumps_records(records: list[dict[str, Any]]) -> bytes:
    """Serialise :func:`run_calls` records: one ``.npz`` blob, JSON text plus plain arrays."""
    arrays: dict[str, np.ndarray] = {}
    skeleton = _strip_arrays(records, arrays)
    text = json.dumps(skeleton, allow_nan=True)
    arrays["__json__"] = np.frombuffer(text.encode("utf-8"), dtype=np.uint8)
    buffer = io.BytesIO()
    np.savez(buffer, **arrays)
    return buffer.getvalue()


def loads_records(blob: bytes) -> Any:
    """Inverse of :func:`dumps_records`, safe on untrusted bytes (``allow_pickle=False``).

    Raises ``ValueError`` on a malformed blob; pass the result to :func:`records_to_results`
    (``call_many`` does that for a remote proxy's return value).
    """
    try:
        with np.load(io.BytesIO(blob), allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
        text = arrays.pop("__json__").tobytes().decode("utf-8")
        return _put_arrays(json.loads(text), arrays)
    except Exception as exc:  # noqa: BLE001
        raise ValueError(f"malformed records blob: {exc}") from None


# --------------------------------------------------------------------------- public API


def call_many(
    fn: Any,
    calls: Sequence[tuple[tuple, dict] | tuple[tuple, dict, dict]],
    timeout: float | None = None,
) -> list[CallResult]:
    """Run ``fn`` on each ``(args, kwargs[, options])`` of ``calls``; one CallResult per call.

    The whole batch is deep-copied at once (locally) or pickled at once (remotely), so an
    object shared by several calls, e.g. one ``np.random.Generator``, stays shared and the
    caller's own objects are never changed.
    """
    timeout = default_timeout() if timeout is None else float(timeout)
    paused = gc.isenabled()
    gc.disable()  # a batch makes many small records; full collections would dominate its time
    try:
        return _call_many(fn, calls, timeout)
    finally:
        if paused:
            gc.enable()


def _call_many(fn: Any, calls: Sequence, timeout: float) -> list[CallResult]:
    batch = [(tuple(c[0]), dict(c[1]), dict(c[2]) if len(c) > 2 else {}) for c in calls]
    remote = getattr(type(fn), "__rlcourse_remote_call__", None)
    if remote is not None:
        try:
            records = fn.__rlcourse_remote_call__(batch, timeout)
        except Exception as exc:  # noqa: BLE001 - the proxy failing means the call failed
            info = ExceptionInfo("RemoteCallError", _short(f"{type(exc).__name__}: {exc}", 500))
            return [CallResult(error=info) for _ in batch]
        return records_to_results(records, len(batch))
    try:
        batch = _copy_batch(batch)
    except Exception as exc:  # noqa: BLE001
        info = ExceptionInfo("CopyError", f"could not copy the arguments: {exc}")
        return [CallResult(error=info) for _ in batch]
    return records_to_results(run_calls(fn, batch, timeout), len(batch))


def _copy_batch(batch: list) -> list:
    """Copy the batch at once (pickle round trip, like a remote call; deepcopy as fallback)."""
    try:
        return pickle.loads(pickle.dumps(batch, protocol=pickle.HIGHEST_PROTOCOL))
    except Exception:  # noqa: BLE001 - e.g. a lambda among our own arguments
        return copy.deepcopy(batch)


def call(fn: Any, *args: Any, **kwargs: Any) -> CallResult:
    """Call ``fn(*args, **kwargs)`` once through the sandbox (see :func:`call_many`)."""
    return call_many(fn, [(args, kwargs, {})])[0]


def call_with(fn: Any, args: tuple, kwargs: dict | None = None, **options: Any) -> CallResult:
    """Like :func:`call` with options, e.g. ``call_with(fn, (a, b), backward=True)``."""
    return call_many(fn, [(args, kwargs or {}, options)])[0]
