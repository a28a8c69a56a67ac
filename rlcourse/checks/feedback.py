"""Feedback helpers shared by the checks: formatting, value comparison, shape reporting.

A check builds a :class:`Check` for the student's function, calls it through the sandbox,
and compares the plain results with the reference. On a mismatch it names the mistake: it
computes what the known wrong variants would return (:class:`Variant`) and reports the first
one that matches what the student returned. Every failure is an ``AssertionError`` whose first
line is ``Exercise N.M name: <symptom>``, followed by the input, expected and got values and a
hint tied to the lecture equation.
"""

from __future__ import annotations

import contextlib
import contextvars
import dataclasses
import math
import textwrap
import zlib
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, NoReturn

import numpy as np

from rlcourse.checks import sandbox
from rlcourse.checks.calling import encode
from rlcourse.checks.decoding import decode
from rlcourse.checks.values import (
    CallResult,
    GeneratorValue,
    ModuleValue,
    OpaqueValue,
    StateSpaceValue,
    TensorValue,
    TransferFunctionValue,
)

__all__ = [
    "Check",
    "Variant",
    "Hint",
    "CheckFailure",
    "case_rng",
    "grading_seed",
    "seeded",
    "fmt",
    "to_plain",
    "same",
    "as_number",
    "match_variant",
    "first_different_param",
    "headline",
    "split_message",
    "WIDTH",
]

RTOL = 1e-5
ATOL = 1e-6

WIDTH = 83
"""The longest line of a check message. nbgrader's validator, 90 columns wide, indents each
line of an error by 4 and cuts what passes column 87: no line of a message reaches that."""
_SHOWN_AS = "CheckFailure: "  # IPython shows this before the first line (_render_traceback_)
_FIRST = WIDTH - len(_SHOWN_AS)  # the first line, so that it fits after that prefix
_HEAD_INDENT = "    "  # a headline's continuation lines (a block's lines start with 2 or 12)
_BODY = 12  # the column where a block's text starts: "  expected  ..."


class CheckFailure(AssertionError):
    """The student's function does not pass: ``str(exc)`` is the whole message."""

    def __init__(self, message: str, symptom: str) -> None:
        super().__init__(message)
        self.symptom = symptom

    def _render_traceback_(self) -> list[str]:
        """What IPython shows instead of a traceback: the message, none of the checker's
        frames (a traceback of the student's own code is part of the message)."""
        head, rest = split_message(str(self))
        head[0] = f"{type(self).__name__}: {head[0]}"
        return [f"\x1b[1;31m{line}\x1b[0m" for line in head] + rest


def split_message(message: str) -> tuple[list[str], list[str]]:
    """A check message's headline lines (its first line and their continuation lines,
    indented by 4) and the lines after them (input, expected, got, note, hint)."""
    lines = str(message).strip("\n").splitlines() or [""]
    n = 1
    while n < len(lines) and lines[n].startswith(_HEAD_INDENT) and lines[n][4:5].strip():
        n += 1
    return lines[:n], lines[n:]


def headline(message: str) -> str:
    """The first line of a check message, ``Exercise N.M name: <symptom>``, in one piece: a
    long symptom is wrapped over several lines of the message (see :data:`WIDTH`)."""
    return " ".join(line.strip() for line in split_message(message)[0]).strip()


def _wrap(text: str, width: int, indent: int) -> list[str]:
    """``text`` (one line) cut at spaces into lines of at most ``width``; the lines after the
    first start with ``indent`` spaces. A word longer than a line is cut."""
    if len(text) <= width:
        return [text]
    return textwrap.wrap(
        text,
        width=width,
        subsequent_indent=" " * indent,
        break_long_words=True,
        break_on_hyphens=False,
        replace_whitespace=False,
    ) or [text]


def _wrap_headline(text: str) -> list[str]:
    """``Exercise N.M name: <symptom>`` in lines that fit: the first after IPython's
    ``CheckFailure: ``, the others indented by 4 (:func:`headline` joins them again)."""
    options = {"break_on_hyphens": False, "break_long_words": True}
    first, *more = textwrap.wrap(text, width=_FIRST, **options) or [""]
    if not more:
        return [first]
    indent = {"initial_indent": _HEAD_INDENT, "subsequent_indent": _HEAD_INDENT}
    return [first, *textwrap.wrap(" ".join(more), width=WIDTH, **options, **indent)]


def _fit(line: str) -> list[str]:
    """A message line longer than :data:`WIDTH` wrapped under its own text: under a block's
    text column for a block's first line, else under the line's own indentation."""
    if len(line) <= WIDTH:
        return [line]
    lead = len(line) - len(line.lstrip(" "))
    return _wrap(line, WIDTH, _BODY if lead == 2 else lead)


# --------------------------------------------------------------------------- case randomness


_GRADING_SEED: contextvars.ContextVar[int | None] = contextvars.ContextVar(
    "rlcourse_grading_seed", default=None
)


@contextlib.contextmanager
def seeded(seed: int | None) -> Iterator[None]:
    """Within this block the checks draw their cases from the grading ``seed`` (None: the
    fixed cases a notebook shows). The grader passes its seed here; it never travels through
    the environment, so a student's kernel cannot read it."""
    token = _GRADING_SEED.set(None if seed is None else int(seed) & 0xFFFFFFFFFFFF)
    try:
        yield
    finally:
        _GRADING_SEED.reset(token)


def grading_seed() -> int | None:
    """The grading seed of the enclosing :func:`seeded` block (None outside one)."""
    return _GRADING_SEED.get()


def case_rng(name: str) -> np.random.Generator:
    """The generator a check draws its cases from: fixed per exercise, or from the grading seed
    inside :func:`seeded` (so values shown in notebook feedback differ)."""
    seed = grading_seed()
    stream = zlib.crc32(name.encode())
    return np.random.default_rng([stream, 20240 if seed is None else 1 + seed])


# --------------------------------------------------------------------------- plain values


def to_plain(obj: Any) -> Any:
    """Our own (trusted) object converted exactly as the sandbox converts the student's."""
    return decode(encode(obj))


def _arrays_equal(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.dtype == b.dtype and np.array_equal(a, b, equal_nan=True)


def same(a: Any, b: Any) -> bool:
    """Exact equality of two plain values (arrays compared element-wise, NaN equal to NaN)."""
    if type(a) is not type(b):
        return False
    if isinstance(a, np.ndarray):
        return _arrays_equal(a, b)
    if isinstance(a, TensorValue):
        return a.dtype == b.dtype and _arrays_equal(a.array, b.array)
    if isinstance(a, ModuleValue):
        return (
            a.params.keys() == b.params.keys()
            and all(_arrays_equal(a.params[k], b.params[k]) for k in a.params)
            and a.buffers.keys() == b.buffers.keys()
            and all(_arrays_equal(a.buffers[k], b.buffers[k]) for k in a.buffers)
            and a.requires_grad == b.requires_grad
        )
    if isinstance(a, GeneratorValue):
        return same(a.state, b.state)
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, list | tuple):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    return bool(a == b)


def as_number(value: Any) -> tuple[float | None, str | None]:
    """Convert a plain result to a float: Python/numpy scalars, 0-d or 1-element arrays and
    tensors. Returns ``(number, None)`` or ``(None, what is wrong)``."""
    if value is None:
        return None, "returned None (is a `return` statement missing?)"
    if isinstance(value, bool | np.bool_):
        return None, f"returned a bool ({value}), expected a number"
    if isinstance(value, int | float | np.integer | np.floating):
        return float(value), None
    if isinstance(value, TensorValue | np.ndarray):
        arr = value.array if isinstance(value, TensorValue) else value
        kind = "tensor" if isinstance(value, TensorValue) else "array"
        if arr.size != 1:
            return None, f"returned a {kind} of shape {tuple(arr.shape)}, expected a single number"
        if arr.dtype.kind not in "iuf":
            return None, f"returned a {kind} of dtype {arr.dtype}, expected a number"
        return float(arr.reshape(-1)[0]), None
    return None, f"returned {describe_type(value)}, expected a number"


def describe_type(value: Any) -> str:
    """A short phrase naming the type of a plain result: "a str", "a tuple of 2 items"."""
    if value is None:
        return "None"
    if isinstance(value, OpaqueValue):
        return f"an object of type {value.type}"
    if isinstance(value, TensorValue):
        return f"a tensor of shape {value.shape} ({value.dtype})"
    if isinstance(value, np.ndarray):
        return f"a numpy array of shape {value.shape} ({value.dtype})"
    if isinstance(value, tuple | list):
        return f"a {type(value).__name__} of {len(value)} items"
    if isinstance(value, ModuleValue):
        return f"a module ({value.type})"
    if isinstance(value, GeneratorValue):
        return "a random generator"
    if isinstance(value, TransferFunctionValue):
        return "a TransferFunction"
    if isinstance(value, StateSpaceValue):
        return "a StateSpace"
    name = type(value).__name__
    article = "an" if name[:1] in "aeiou" else "a"
    return f"{article} {name} ({fmt(value)})"


# --------------------------------------------------------------------------- formatting


def _fmt_float(x: float) -> str:
    if math.isnan(x) or math.isinf(x):
        return str(x)
    text = f"{x:.6g}"
    return text if ("." in text or "e" in text or "n" in text) else text + ".0"


def _fmt_array(arr: np.ndarray, prefix: str = "", width: int = 0, tail: str = "") -> str:
    """The array's values after ``prefix``, its rows cut to ``width`` columns counting the
    prefix; then ``tail`` (``) float32 shape (5,)``), on a line of its own if it does not fit."""
    width = max(width or WIDTH - _BODY, 30)
    options: dict[str, Any] = {"separator": ", ", "threshold": 60, "max_line_width": width}
    if arr.dtype.kind == "f":
        options.update(precision=6, floatmode="maxprec")
    body = np.array2string(arr, prefix=" " * len(prefix), **options)
    last = len(prefix) + len(body) if "\n" not in body else len(body.rsplit("\n", 1)[1])
    if not tail or last + len(tail) <= width:
        return body + tail
    closing, _, rest = tail.partition(" ")  # ")" stays with the values, the rest goes below
    return f"{body}{closing}\n{' ' * len(prefix)}{rest}"


def fmt(value: Any, width: int = WIDTH - _BODY) -> str:
    """Format a plain value (or one of our own objects) for a feedback message, rounded;
    arrays and tensors are cut into lines of at most ``width`` columns."""
    if isinstance(value, float | np.floating):
        return _fmt_float(float(value))
    if isinstance(value, bool | int | np.integer | np.bool_ | str) or value is None:
        return repr(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, np.ndarray):
        tail = f") {value.dtype} shape {value.shape}"
        return f"array({_fmt_array(value, 'array(', width, tail)}"
    if isinstance(value, TensorValue):
        flags = ", requires_grad" if value.requires_grad else ""
        dtype = value.dtype.replace("torch.", "")
        tail = f") {dtype} shape {value.shape}{flags}"
        return f"tensor({_fmt_array(value.array, 'tensor(', width, tail)}"
    if isinstance(value, ModuleValue):
        shapes = ", ".join(f"{k} {tuple(v.shape)}" for k, v in value.params.items())
        return f"{value.type.rsplit('.', 1)[-1]}({shapes})"
    if isinstance(value, GeneratorValue):
        return "np.random.Generator"
    if isinstance(value, TransferFunctionValue):
        if len(value.num) == 1 and len(value.num[0]) == 1:
            num, den = value.num[0][0], value.den[0][0]
            num_den = f"num={_fmt_array(num, width=width)}, den={_fmt_array(den, width=width)}"
            return f"TransferFunction({num_den}, dt={value.dt})"
        return f"TransferFunction({len(value.num)}×{len(value.num[0])} MIMO)"
    if isinstance(value, StateSpaceValue):
        return f"StateSpace(A {value.A.shape}, dt={value.dt})"
    if isinstance(value, OpaqueValue):
        return f"{value.repr} ({value.type})"
    if isinstance(value, tuple | list):
        inner = ", ".join(fmt(v) for v in value[:8])
        more = ", …" if len(value) > 8 else ""
        return f"({inner}{more})" if isinstance(value, tuple) else f"[{inner}{more}]"
    if isinstance(value, dict):
        inner = ", ".join(f"{fmt(k)}: {fmt(v)}" for k, v in list(value.items())[:8])
        return "{" + inner + "}"
    return fmt(to_plain(value), width)


def _block(label: str, text: str, wrap: bool = False) -> list[str]:
    """``  label     text``: the text from column 12 on, a prose ``text`` wrapped to fit
    :data:`WIDTH` (other lines that do not fit are wrapped by ``Check.fail``)."""
    if wrap:
        lines = textwrap.wrap(text, width=WIDTH - _BODY, break_on_hyphens=False) or [""]
    else:
        lines = text.splitlines() or [""]
    pad = " " * _BODY
    out = [f"  {label:<10}{lines[0]}"]
    out += [pad + line for line in lines[1:]]
    return out


# --------------------------------------------------------------------------- variants


class Hint(str):
    """A hint in two steps. The text, which a failing check shows, names the idea and the
    lecture's equation; ``fix``, the exact code, is shown only when the student asks for it
    with ``rlcourse.checks.hint(name, 2)``. A plain ``str`` hint has no second step."""

    fix: str

    def __new__(cls, idea: str, fix: str) -> Hint:
        self = super().__new__(cls, idea)
        self.fix = fix
        return self

    def __add__(self, more: str) -> Hint:
        """``hint + " more text"`` keeps the fix."""
        return Hint(str(self) + more, self.fix)


LAST_HINTS: dict[str, str] = {}
"""Exercise name → the hint (a ``str`` or a :class:`Hint`) of its last failed check in this
process; cleared when the check passes. ``rlcourse.checks.hint`` reads it."""


@dataclass(frozen=True)
class Variant:
    """A known wrong implementation: what it returns on a case, the symptom and a hint."""

    symptom: str
    value: Any
    hint: str = ""  # or a Hint, whose exact fix is shown only on a second ask


def _close(a: Any, b: Any, rtol: float = RTOL, atol: float = ATOL) -> bool:
    try:
        x = np.asarray(a, dtype=float)
        y = np.asarray(b, dtype=float)
    except (TypeError, ValueError):
        return False
    return x.shape == y.shape and bool(np.allclose(x, y, rtol=rtol, atol=atol, equal_nan=False))


def first_different_param(
    got: Mapping[str, Any], want: Mapping[str, Any], rtol: float = RTOL, atol: float = ATOL
) -> str | None:
    """The first parameter name of ``want`` that ``got`` lacks or holds a different array for
    (shape, or values beyond rtol/atol); None when every parameter is close."""
    for k in want:
        if (
            k not in got
            or got[k].shape != want[k].shape
            or not np.allclose(got[k], want[k], rtol=rtol, atol=atol)
        ):
            return k
    return None


def match_variant(
    got: Any, expected: Any, variants: Iterable[Variant], rtol: float = RTOL, atol: float = ATOL
) -> Variant | None:
    """The first variant whose value matches ``got`` (and differs from ``expected``)."""
    for v in variants:
        if v.value is None:
            continue
        if _close(got, v.value, rtol, atol) and not _close(expected, v.value, rtol, atol):
            return v
    return None


# --------------------------------------------------------------------------- the check context


class Check:
    """One run of one check: calls the student's function and raises readable failures."""

    def __init__(self, name: str, fn: Any) -> None:
        from rlcourse.checks.registry import EXERCISES

        info = EXERCISES.get(name)
        self.name = name
        self.label = f"Exercise {info.number} {name}" if info else name
        self.fn = fn
        self.rng = case_rng(name)
        self.n_cases = 0
        if fn is None or not (callable(fn) or hasattr(type(fn), "__rlcourse_remote_call__")):
            self.fail(
                f"expected your function, got {describe_type(to_plain(fn))}",
                hint=f"pass the function itself: check_{name}({name}), without calling it.",
            )

    # ----------------------------------------------------------------- failing and passing

    def fail(
        self,
        symptom: str,
        *,
        inputs: Mapping[str, Any] | None = None,
        expected: Any = None,
        got: Any = None,
        hint: str = "",
        note: str = "",
        show_expected: bool = True,
        show_got: bool = True,
    ) -> NoReturn:
        """Raise the AssertionError: symptom, input, expected, got, hint (each optional)."""
        lines = _wrap_headline(f"{self.label}: {symptom}")
        if inputs:
            width = max(len(k) for k in inputs)
            room = WIDTH - _BODY - width - 3  # the columns right of "name = "
            rows = []
            for k, v in inputs.items():
                shown = _fmt_input(v, room).splitlines() or [""]
                first = f"{k:<{width}} = {shown[0]}"
                rows += _wrap(first, WIDTH - _BODY, width + 3)
                rows += [" " * (width + 3) + more for more in shown[1:]]
            lines += _block("input", "\n".join(rows))
        if show_expected and expected is not None:
            lines += _block("expected", expected if isinstance(expected, str) else fmt(expected))
        if show_got and got is not None:
            lines += _block("got", got if isinstance(got, str) else fmt(got))
        if note:
            lines += _block("note", note)
        if hint:
            lines += _block("hint", hint, wrap=True)
            if isinstance(hint, Hint):
                ask = f'rlcourse.checks.hint("{self.name}", 2)'
                still = f"still stuck? {ask} shows the exact fix"
                if _BODY + len(still) > WIDTH:  # the call stays whole, to copy
                    still = f"still stuck? this shows the exact fix:\n{ask}"
                lines += _block("", still)
        LAST_HINTS[self.name] = hint
        raise CheckFailure("\n".join(fitted for line in lines for fitted in _fit(line)), symptom)

    def passed(self, detail: str | None = None) -> None:
        """Print the one success line."""
        detail = detail or f"all {self.n_cases} cases pass"
        LAST_HINTS.pop(self.name, None)
        print(f"✓ {self.label}: {detail}")

    # ----------------------------------------------------------------- calling

    def call(
        self,
        args: tuple,
        kwargs: Mapping[str, Any] | None = None,
        *,
        inputs: Mapping | None = None,
        **options: Any,
    ) -> CallResult:
        """Call the student's function once; fail on exception or timeout."""
        res = sandbox.call_many(self.fn, [(args, dict(kwargs or {}), options)])[0]
        self.n_cases += 1
        self.require_ok(res, inputs)
        return res

    def call_many(
        self,
        calls: Sequence[tuple[tuple, dict] | tuple[tuple, dict, dict]],
        inputs_for: Callable[[int], Mapping[str, Any]] | None = None,
    ) -> list[CallResult]:
        """Call the student's function on a batch; fail on the first exception or timeout
        (the rest of the batch is skipped after the first one)."""
        batch = [
            (c[0], c[1], {**(c[2] if len(c) > 2 else {}), "stop_on_error": True}) for c in calls
        ]
        results = sandbox.call_many(self.fn, batch)
        for i, res in enumerate(results):
            if not res.ok:
                self.require_ok(res, inputs_for(i) if inputs_for else None)
        return results

    def require_ok(self, res: CallResult, inputs: Mapping | None) -> None:
        """Fail with the student's exception or a timeout message when the call did not return."""
        if res.skipped and not res.timed_out and res.error is None:
            if "longer than" in res.skipped:
                self.fail(
                    f"is too slow: {res.skipped}",
                    inputs=inputs,
                    hint="one call should take well under a millisecond here; look for "
                    "heavy work (printing, building big arrays or tensors) inside it.",
                )
            self.fail(f"could not be checked: {res.skipped}", inputs=inputs)
        if res.timed_out:
            limit = sandbox.default_timeout()
            self.fail(
                f"did not return within {limit:g} s (an endless loop?) — the call was stopped",
                inputs=inputs,
                hint="look for a loop whose condition never becomes false, or a very slow step.",
            )
        if res.error is not None:
            if res.error.type == "NotImplementedError":
                self.fail(
                    "not implemented yet (your function raises NotImplementedError)",
                    hint="replace the `raise NotImplementedError(...)` line with your code.",
                )
            self.fail(
                f"your function raised {res.error.type}: {res.error.message}".rstrip(": "),
                inputs=inputs,
                note=_tail(res.error.traceback),
            )

    # ----------------------------------------------------------------- comparing results

    def number(self, value: Any, inputs: Mapping | None, *, expected: Any = None) -> float:
        """The result as a float, or a failure saying why it is not a number / is NaN."""
        x, problem = as_number(value)
        if problem:
            self.fail(problem, inputs=inputs, expected=expected, got=None)
        assert x is not None
        if math.isnan(x) or math.isinf(x):
            self.fail(f"returned {x}", inputs=inputs, expected=expected, got=value)
        return x

    def expect_number(
        self,
        value: Any,
        expected: float,
        inputs: Mapping[str, Any],
        variants: Sequence[Variant] = (),
        *,
        hint: str = "",
        rtol: float = RTOL,
        atol: float = ATOL,
        wrong: str = "returns the wrong value",
        what: str = "",
    ) -> float:
        """Fail unless the result converts to a number close to ``expected``; ``what`` names the
        quantity in the message (e.g. "Q[2, 1] after the update")."""
        x = self.number(value, inputs, expected=float(expected))
        if _close(x, expected, rtol, atol):
            return x
        v = match_variant(x, expected, variants, rtol, atol)
        prefix = f"{what} = " if what else ""
        self.fail(
            v.symptom if v else wrong,
            inputs=inputs,
            expected=prefix + fmt(float(expected)),
            got=prefix + fmt(value),
            hint=(v.hint if v and v.hint else hint),
        )

    def tensor(
        self,
        value: Any,
        inputs: Mapping[str, Any],
        shape: tuple[int, ...],
        *,
        expected: Any = None,
        shape_hints: Mapping[tuple[int, ...], tuple[str, str]] | None = None,
        what: str = "the result",
    ) -> TensorValue:
        """Require a floating torch tensor of ``shape`` without NaN; return it."""
        if isinstance(expected, np.ndarray):
            expected = _like(TensorValue(expected, "", expected.shape), expected)
        if not isinstance(value, TensorValue):
            if isinstance(value, np.ndarray | float | int) and not isinstance(value, bool):
                self.fail(
                    f"{what} is {describe_type(value)}, expected a torch tensor",
                    inputs=inputs,
                    expected=expected,
                    got=value,
                    hint="keep the computation in torch (no .item(), .numpy() or np.*), so the "
                    "agent can use the result in its update.",
                )
            self.fail(
                f"{what} is {describe_type(value)}, expected a tensor of shape {shape}",
                inputs=inputs,
                expected=expected,
            )
        if value.shape != tuple(shape):
            symptom, hint = (shape_hints or {}).get(
                value.shape,
                (f"{what} has shape {value.shape}, expected {tuple(shape)}", ""),
            )
            self.fail(symptom, inputs=inputs, expected=expected, got=value, hint=hint)
        if not value.dtype.startswith("torch.float"):
            self.fail(
                f"{what} has dtype {value.dtype}, expected a floating tensor (torch.float32)",
                inputs=inputs,
                expected=expected,
                got=value,
                hint="an integer or bool tensor loses the fractional part; convert with .float().",
            )
        if not np.all(np.isfinite(value.array)):
            self.fail(f"{what} contains NaN or inf", inputs=inputs, expected=expected, got=value)
        return value

    def unchanged(
        self, before: Any, after: Any, what: str, inputs: Mapping[str, Any] | None, hint: str = ""
    ) -> None:
        """Fail when an argument that must only be read was changed by the call."""
        plain = to_plain(before)
        if not same(plain, after):
            if (
                isinstance(plain, ModuleValue)
                and isinstance(after, ModuleValue)
                and plain.requires_grad != after.requires_grad
                and same(plain, dataclasses.replace(after, requires_grad=plain.requires_grad))
            ):
                flags = plain.requires_grad
                off = [k for k, v in after.requires_grad.items() if not v and flags.get(k)]
                self.fail(
                    f"switched off the gradients of {what} and left them off"
                    if off
                    else f"changed requires_grad of {what}'s parameters",
                    inputs=inputs,
                    note=f"requires_grad is now False for {', '.join(off[:4])}" if off else "",
                    hint=f"{what} is trained elsewhere: if you freeze it here "
                    "(requires_grad_(False)), switch it back before returning — or simply "
                    "leave it alone; the optimiser only steps the parameters it owns.",
                )
            shown_before, shown_after = fmt(before), fmt(after)
            if isinstance(plain, ModuleValue) and isinstance(after, ModuleValue):
                changed = [
                    k
                    for k in plain.params
                    if k not in after.params or not _arrays_equal(plain.params[k], after.params[k])
                ]
                if changed and changed[0] in after.params:
                    k = changed[0]
                    shown_before = f"{k} = {fmt(plain.params[k])}"
                    shown_after = f"{k} = {fmt(after.params[k])}"
            self.fail(
                f"changed its input {what} in place",
                inputs=inputs,
                expected=f"{what} left as it was: {shown_before}",
                got=f"{what} after the call: {shown_after}",
                hint=hint
                or f"{what} should only be read: compute a new value instead of writing into it "
                "(avoid +=, [...] = and *_ methods on it).",
            )


def _fmt_input(value: Any, width: int = WIDTH - _BODY) -> str:
    if isinstance(value, str):
        return repr(value)
    return fmt(value, max(width, 30))


def _tail(tb: str, lines: int = 3) -> str:
    rows = [r for r in tb.strip().splitlines() if r.strip()]
    return "\n".join(rows[-lines:]) if rows else ""


def named_inputs(names: Sequence[str], args: tuple, kwargs: Mapping[str, Any]) -> dict[str, Any]:
    """The call's arguments by parameter name, for the "input" block of a message."""
    out = dict(zip(names, args, strict=False))
    out.update(kwargs)
    return out


def scalar_cases(
    c: Check,
    names: Sequence[str],
    reference: Callable[..., Any],
    cases: Sequence[tuple[tuple, dict]],
    variants: Callable[..., Sequence[Variant]],
    hint: str,
) -> None:
    """Run deterministic cases of a function returning one number; fail on the first mismatch.

    ``variants(*args, **kwargs)`` lists what the known wrong implementations return there.
    When several variants explain the first wrong case, the one that explains the most cases
    is named.
    """
    results = sandbox.call_many(
        c.fn, [(args, kwargs, {"stop_on_error": True}) for args, kwargs in cases]
    )
    expected = [float(reference(*args, **kwargs)) for args, kwargs in cases]
    got: list[float] = []
    for case, res, want in zip(cases, results, expected, strict=True):
        if not res.ok:  # cases run in order: a wrong value before the error is named first
            bad = [i for i, g in enumerate(got) if not _close(g, expected[i])]
            if not bad:
                c.require_ok(res, named_inputs(names, *case))
            break
        got.append(c.number(res.value, named_inputs(names, *case), expected=want))
    c.n_cases += len(cases)
    wrong = [i for i in range(len(got)) if not _close(got[i], expected[i])]
    if not wrong:
        return
    first = wrong[0]
    table = [variants(*args, **kwargs) for args, kwargs in cases]

    def explains(symptom: str, i: int) -> bool:
        return any(
            v.symptom == symptom and v.value is not None and _close(got[i], v.value)
            for v in table[i]
        )

    candidates = [
        v
        for v in table[first]
        if v.value is not None
        and _close(got[first], v.value)
        and not _close(expected[first], v.value)
    ]
    best = max(
        candidates, key=lambda v: sum(explains(v.symptom, i) for i in range(len(got))), default=None
    )
    args, kwargs = cases[first]
    c.fail(
        best.symptom if best else _pattern(got, expected[: len(got)]) or "returns the wrong value",
        inputs=named_inputs(names, args, kwargs),
        expected=expected[first],
        got=results[first].value,
        hint=best.hint if best and best.hint else hint,
        note=f"{len(wrong)} of {len(got)} cases are wrong" if len(wrong) > 1 else "",
    )


def _pattern(got: Sequence[float], expected: Sequence[float]) -> str | None:
    """Name a systematic error (a constant factor or offset) when no known variant matched."""
    g, e = np.asarray(got, float), np.asarray(expected, float)
    if g.size < 2 or g.shape != e.shape:
        return None
    diff = g - e
    if np.ptp(diff) < 1e-6 * (1 + np.abs(e).max()) and abs(diff[0]) > 1e-6:
        return f"is off by {diff[0]:+.4g} in every case (a missing or extra constant term?)"
    nonzero = np.abs(e) > 1e-9
    if nonzero.sum() >= 2 and np.allclose(g[~nonzero], 0.0, atol=1e-9):
        ratio = g[nonzero] / e[nonzero]
        if np.ptp(ratio) < 1e-6 * abs(ratio[0]) and abs(ratio[0] - 1) > 1e-6:
            return (
                f"returns {ratio[0]:.4g} × the expected value in every case "
                "(a missing or extra factor?)"
            )
    return None


def expect_values(
    c: Check,
    got: TensorValue | np.ndarray,
    expected: np.ndarray,
    inputs: Mapping[str, Any],
    variants: Sequence[Variant] = (),
    *,
    hint: str = "",
    wrong: str = "returns the wrong values",
    rtol: float = RTOL,
    atol: float = 1e-5,
) -> None:
    """Fail unless the values of ``got`` match ``expected`` (shape already checked)."""
    arr = got.array if isinstance(got, TensorValue) else np.asarray(got)
    if _close(arr, expected, rtol, atol):
        return
    v = match_variant(arr, expected, variants, rtol, atol)
    diff = ~np.isclose(np.asarray(arr, float), expected, rtol=rtol, atol=atol)
    note = ""
    if diff.ndim == 1 and diff.size > 1:
        rows = np.flatnonzero(diff).tolist()
        note = f"wrong at index {rows[:8]}" + (" …" if len(rows) > 8 else "")
    pattern = None if v else _pattern(np.ravel(arr).tolist(), np.ravel(expected).tolist())
    c.fail(
        v.symptom if v else pattern or wrong,
        inputs=inputs,
        expected=_like(got, expected),
        got=got,
        hint=v.hint if v and v.hint else hint,
        note=note,
    )


def _like(got: Any, expected: np.ndarray) -> Any:
    """Show the expected array the way the student's result is shown (tensor or array)."""
    if isinstance(got, TensorValue):
        return TensorValue(expected.astype(np.float32), "torch.float32", tuple(expected.shape))
    return np.asarray(expected)
