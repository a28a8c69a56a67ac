"""rlcourse: a reinforcement-learning course on PyTorch, Gymnasium and python-control."""

from rlcourse import envs as envs  # registers the Gymnasium environments

__version__ = "0.1.0"
