"""The kernel side of a call: run the student's function, time it, encode plain data.

:func:`run_calls` runs a batch of calls of the student's function in *this* process (the
notebook's, or the student's kernel when grading) and returns one record per call: JSON types
plus numpy arrays only, written by :func:`encode`. Each call runs under a time limit
(``signal.setitimer`` in the main thread; a traced worker thread elsewhere) with its output
captured and capped. Nothing here decides pass or fail: the grader side
(:mod:`rlcourse.checks.decoding`) validates the records and the check compares them.

Record format (one dict per call)::

    {"value": V, "args": [V, ...], "kwargs": {name: V}, "grads": {name: array|None}|None,
     "grad_error": str|None, "error": {"type", "message", "traceback"}|None,
     "timed_out": bool, "stdout": str, "stdout_chars": int, "elapsed": float,
     "skipped": str (only on calls not run: after a timeout, an error, or the batch budget)}

where a value V is None, bool, int, float, str, or a dict with a "kind" key: "ndarray" and
"npscalar" (``array``), "tensor", "module", "optimizer", "generator", "tf", "ss", "tuple",
"list", "dict", "object" (type name and a capped repr).

An optimiser (``torch.optim.Optimizer``) travels to the kernel inside the pickled batch with the
modules it steps (one pickle keeps it stepping the very parameters of those modules) and comes
back as an "optimizer" record: its class, each parameter group's hyper-parameters and the names
of the parameters it owns (``ARG.NAME`` after the module argument of the same call that owns
them, as in ``grads``), and its state per parameter (Adam's ``step`` as a float, its moment
estimates as arrays). See :class:`rlcourse.checks.values.OptimizerValue`.
"""

from __future__ import annotations

import contextlib
import io
import signal
import sys
import threading
import time
import traceback
import warnings
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from rlcourse.checks.values import (
    ARRAY_KINDS,
    MAX_DEPTH,
    MAX_ELEMENTS,
    MAX_ITEMS,
    MAX_STDOUT,
    MAX_STR,
)

__all__ = ["BATCH_BUDGET", "encode", "run_calls"]

BATCH_BUDGET = 10.0  # seconds for a whole batch; the rest of the batch is skipped after it

# --------------------------------------------------------------------------- encoding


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
    if array.dtype.kind not in ARRAY_KINDS or array.dtype.fields is not None:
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


# "ARG.NAME" of every parameter of the current call's module arguments, by id: set while a
# call's record is encoded, so that an optimiser can say which parameters it owns
_PARAM_NAMES: dict[int, str] = {}


@contextlib.contextmanager
def _naming(named: list[tuple[str, Any]]):
    """Name the parameters of the module arguments ``named`` while the record is encoded."""
    names: dict[int, str] = {}
    if "torch" in sys.modules:
        import torch

        for arg, a in named:
            if isinstance(a, torch.nn.Module):
                for pname, p in a.named_parameters(remove_duplicate=False):
                    names.setdefault(id(p), f"{arg}.{pname}")
    _PARAM_NAMES.clear()
    _PARAM_NAMES.update(names)
    try:
        yield
    finally:
        _PARAM_NAMES.clear()


def _optimizer_state_value(v: Any) -> Any:
    import torch

    if isinstance(v, torch.Tensor):
        if v.ndim == 0:
            return float(v.detach().cpu().item())
        arr = _plain_array(v.detach().cpu().numpy())
        if arr is None:
            raise TypeError("optimiser state too large")
        return {"kind": "ndarray", "array": arr}
    if type(v) in (int, float):
        return float(v)
    raise TypeError(f"unexpected {type(v).__name__} in optimiser state")


def _optimizer_record(opt: Any, depth: int) -> dict[str, Any]:
    groups, state = [], {}
    for g, group in enumerate(opt.param_groups):
        params = list(group["params"])
        names = [_PARAM_NAMES.get(id(p), f"?{g}.{k}") for k, p in enumerate(params)]
        hyper = {str(k): encode(v, depth + 1) for k, v in group.items() if k != "params"}
        groups.append({"hyper": hyper, "params": names})
        for name, p in zip(names, params, strict=True):
            entry = opt.state.get(p)
            if entry:
                state[name] = {str(k): _optimizer_state_value(v) for k, v in entry.items()}
    return {"kind": "optimizer", "type": _type_name(opt), "groups": groups, "state": state}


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


def encode(obj: Any, depth: int = 0) -> Any:
    """Convert any object to a record value (JSON types + numpy arrays); never raises."""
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
        items = [encode(x, depth + 1) for x in list(obj)[:MAX_ITEMS]]
        return {"kind": kind, "items": items, "truncated": len(obj) > MAX_ITEMS}
    if type(obj) is dict:
        pairs = list(obj.items())[:MAX_ITEMS]
        items = [[encode(k, depth + 1), encode(v, depth + 1)] for k, v in pairs]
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
        if isinstance(obj, torch.optim.Optimizer):
            return _optimizer_record(obj, depth)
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


# how often the deadline fired during the current call, and whether a call is under way (an
# alarm delivered just after the call ended must neither count nor escalate)
_ALARMS = {"fired": 0, "armed": False}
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
    if not _ALARMS["armed"]:
        return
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


# --------------------------------------------------------------------------- running


def _exception_record(exc: BaseException) -> dict[str, str]:
    try:
        message = _short(str(exc), 500)
    except BaseException:  # noqa: BLE001
        message = "<message could not be shown>"
    try:
        # only the last frames are shown: formatting all of them (a RecursionError has a
        # thousand) would spend the call's time limit on our own work
        lines = traceback.format_exception(type(exc), exc, exc.__traceback__, limit=-3)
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
        named = _named_args(args, kwargs)
        if options.get("backward"):
            _backward(value, args, kwargs, rec)
        elif options.get("record_grads"):
            rec["grads"] = _collect_grads(named)
        with _naming(named):
            rec["value"] = encode(value)
            if options.get("record_args", True):
                rec["args"] = [encode(a) for a in args]
                rec["kwargs"] = {str(k): encode(v) for k, v in kwargs.items()}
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
                _ALARMS["armed"] = True
                signal.setitimer(signal.ITIMER_REAL, timeout, 0.05)
                target()
            finally:
                _ALARMS["armed"] = False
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


def _warm_optimizers(calls: Sequence[tuple[tuple, dict, dict]]) -> None:
    """Step a throwaway copy of each kind of torch optimizer among the arguments once, before
    any time limit runs: an optimizer's first step in a process imports parts of torch for
    seconds, which is not the student's time."""
    if "torch" not in sys.modules:
        return
    import torch

    kinds = {
        type(a)
        for args, kwargs, _ in calls
        for a in [*args, *kwargs.values()]
        if isinstance(a, torch.optim.Optimizer)
    }
    for kind in kinds - _WARM:
        try:
            p = torch.zeros(1, requires_grad=True)
            p.grad = torch.ones(1)
            kind([p]).step()
        except Exception:  # noqa: BLE001 - an optimizer that needs other arguments: no warm-up
            pass
        _WARM.add(kind)


_WARM: set[type] = set()


def run_calls(
    fn: Callable[..., Any], calls: Sequence[tuple[tuple, dict, dict]], timeout: float
) -> list[dict[str, Any]]:
    """Run a batch of calls of ``fn`` here and return one plain record per call.

    This is what the grader's child process runs for a remote proxy. ``calls`` is a list of
    ``(args, kwargs, options)``; options: ``backward`` (call ``.backward()`` on a scalar tensor
    result and record the gradients of module parameters and leaf tensors that require grad),
    ``record_grads`` (record those gradients as the call left them, without a backward) and
    ``record_args`` (default True: record the arguments after the call). After a timeout the
    rest of the batch is skipped (``"skipped"`` says why); so it is after an exception in a
    call whose options have ``stop_on_error``, and once the batch has run BATCH_BUDGET
    seconds. Records hold only JSON types and numpy arrays (they travel as
    :mod:`rlcourse.grading.plaindata`).
    """
    records: list[dict[str, Any]] = []
    _warm_optimizers(calls)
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
