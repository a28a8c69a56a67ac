"""Instructor tools: build the student notebooks from the solutions, grade submissions.

- ``rlcourse.grading.build``: ``python -m rlcourse build-course`` writes ``course/`` from
  ``solutions/`` (solution regions removed, outputs cleared, cells tagged for grading).
- ``rlcourse.grading.grade``: ``python -m rlcourse grade`` grades a class into a gradebook.
"""
