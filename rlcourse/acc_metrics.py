"""How an ACC episode used the safe distance: time spent inside it and the deepest intrusion.

The return says how well the ego car tracked its reference; it does not say whether the car
kept its distance. These two numbers do, from the env's info dict (``d_rel``, ``d_safe``,
``time`` of every sample, ``AdaptiveCruiseControlEnv._measure``) of a simulated episode
(``rlcourse.training.simulate``)::

    intrusion(simulate(agent, env, options={"x0_lead": 41.0}))
    # {"time_inside_s": 3.2, "max_intrusion_m": 6.9}
"""

from __future__ import annotations

from typing import Any

from rlcourse.training import Trajectory

__all__ = ["intrusion", "INTRUSION_KEYS"]

INTRUSION_KEYS = ("time_inside_s", "max_intrusion_m")
"""The keys ``intrusion`` returns (and ``Task.evaluate`` adds, one list entry per episode)."""


def intrusion(trajectory: Trajectory) -> dict[str, Any]:
    """Seconds with d_rel < d_safe and the deepest max(d_safe − d_rel) (m, 0 if never inside).

    Time: each step counts its length t_k − t_{k−1} when the sample after it (the one its
    reward is computed on) is inside, so a 600-step episode has at most 60 s. Depth: over every
    sample, the start included (a lead car 41 m ahead starts 7 m inside the safe distance).
    """
    infos = trajectory.infos
    time_inside = sum(
        now["time"] - before["time"]  # s, t_k − t_{k−1}
        for before, now in zip(infos, infos[1:], strict=False)
        if now["d_rel"] < now["d_safe"]
    )
    depth = max(info["d_safe"] - info["d_rel"] for info in infos)  # m, d_safe − d_rel
    return {"time_inside_s": float(time_inside), "max_intrusion_m": float(max(depth, 0.0))}
