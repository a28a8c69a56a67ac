"""Implementations the check tests run: per exercise, correct alternatives that must pass and
realistic wrong ones that must fail naming their mistake.

Each notebook module defines ``CORRECT: dict[name, list[fn]]`` and
``WRONG: dict[name, list[tuple[fn, expected substring of the message's first line]]]``.
``bad.py`` holds generic bad code (raises, None, NaN, endless loop, huge print, ...).
"""
