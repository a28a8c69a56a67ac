"""Generic bad student code: each must end as an AssertionError, never another exception."""

from __future__ import annotations

import sys
import time


def raises(*args, **kwargs):
    raise ValueError("boom from the student")


def returns_none(*args, **kwargs):
    return None


def returns_str(*args, **kwargs):
    return "forty-two"


def returns_nan(*args, **kwargs):
    return float("nan")


def returns_object(*args, **kwargs):
    return object()


def loops_forever(*args, **kwargs):
    while True:
        pass


def sleeps_forever(*args, **kwargs):
    time.sleep(1000)


def swallows_everything(*args, **kwargs):
    n = 0
    for _ in range(10**9):  # catches the first timeout alarm, then keeps going
        try:
            while True:
                n += 1
        except BaseException:  # noqa: BLE001, S112
            if n > 0:
                break
    return None


def prints_a_lot(*args, **kwargs):
    print("x" * 3_000_000)
    for i in range(2_000):
        print("line", i, file=sys.stderr)
    return "done"


def exits(*args, **kwargs):
    sys.exit(3)


def not_implemented(*args, **kwargs):
    raise NotImplementedError("Exercise: replace this line with your code")


def recursion(*args, **kwargs):
    return recursion(*args, **kwargs)


def keyboard_interrupt(*args, **kwargs):
    raise KeyboardInterrupt


class _BadRepr:
    def __repr__(self):
        raise RuntimeError("repr exploded")

    def __float__(self):
        raise RuntimeError("float exploded")


def returns_bad_repr(*args, **kwargs):
    return _BadRepr()


# (function, substring of the first line of the AssertionError message; "" = any message)
BAD = [
    (raises, "raised ValueError: boom from the student"),
    (returns_none, ""),
    (returns_str, ""),
    (returns_nan, ""),
    (returns_object, ""),
    (loops_forever, "did not return within"),
    (prints_a_lot, ""),
    (exits, "raised SystemExit"),
    (not_implemented, "not implemented yet"),
    (recursion, "RecursionError"),
    (keyboard_interrupt, "raised KeyboardInterrupt"),
    (returns_bad_repr, ""),
]
