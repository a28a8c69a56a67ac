"""Command-line entry points (``python -m rlcourse ...``)."""
