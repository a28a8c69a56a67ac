"""Gymnasium environments of the course, registered on import.

=====================================  ==========================================  =========
id                                     class                                       steps
=====================================  ==========================================  =========
``rlcourse/PendulumSwingUp-v0``        ``pendulum.PendulumSwingUpEnv``             400
``rlcourse/PendulumSwingUpDiscrete-v0`` ``pendulum.PendulumSwingUpDiscreteEnv``    400
``rlcourse/AdaptiveCruiseControl-v0``  ``acc.AdaptiveCruiseControlEnv``            600
``rlcourse/VacuumRoom-v0``             ``vacuum.VacuumRoomEnv``                    1800
=====================================  ==========================================  =========

The classes are imported lazily (``from rlcourse.envs import AdaptiveCruiseControlEnv``
works), so ``import rlcourse`` does not pay for python-control until an ACC env is made.
"""

from __future__ import annotations

import importlib
from typing import Any

from gymnasium.envs.registration import register, registry

__all__ = [
    "ENV_IDS",
    "PendulumSwingUpEnv",
    "PendulumSwingUpDiscreteEnv",
    "AdaptiveCruiseControlEnv",
    "VacuumRoomEnv",
]

# id → (entry point, max_episode_steps)
_ENVS: dict[str, tuple[str, int]] = {
    "rlcourse/PendulumSwingUp-v0": ("rlcourse.envs.pendulum:PendulumSwingUpEnv", 400),
    "rlcourse/PendulumSwingUpDiscrete-v0": (
        "rlcourse.envs.pendulum:PendulumSwingUpDiscreteEnv",
        400,
    ),
    "rlcourse/AdaptiveCruiseControl-v0": ("rlcourse.envs.acc:AdaptiveCruiseControlEnv", 600),
    "rlcourse/VacuumRoom-v0": ("rlcourse.envs.vacuum:VacuumRoomEnv", 1800),
}
ENV_IDS: tuple[str, ...] = tuple(_ENVS)

for _env_id, (_entry_point, _steps) in _ENVS.items():
    if _env_id not in registry:  # importing twice (e.g. importlib.reload) must not warn
        register(id=_env_id, entry_point=_entry_point, max_episode_steps=_steps)

_LAZY = {
    "PendulumSwingUpEnv": "rlcourse.envs.pendulum",
    "PendulumSwingUpDiscreteEnv": "rlcourse.envs.pendulum",
    "AdaptiveCruiseControlEnv": "rlcourse.envs.acc",
    "VacuumRoomEnv": "rlcourse.envs.vacuum",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'rlcourse.envs' has no attribute {name!r}")
