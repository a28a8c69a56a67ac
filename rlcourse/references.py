"""Reference returns the course holds its agents against, measured by this project.

Every value is rounded from an artefact in the repository, ``benchmarks/results/optimum.json``
(``tests/test_references.py`` checks that they agree); ``docs/reference.md`` says how each was
measured and by which command. Read them from here, never type them again.
"""

from __future__ import annotations

__all__ = [
    "PENDULUM_BEST_KNOWN",
    "PENDULUM_DISCOUNTED",
    "ACC_BEST_KNOWN",
    "ACC_BEST_KNOWN_MEAN",
    "ACC_POLICY_SEARCH_MEAN",
    "ACC_BEST_FEEDBACK_LAW",
]

PENDULUM_BEST_KNOWN = -680.2
"""Swing-up from hanging, 400 samples: the best torque sequence found by trajectory optimisation
(``python -m benchmarks.optimum_pendulum``). A lower bound on the optimum, not the optimum."""

PENDULUM_DISCOUNTED: dict[float, dict[str, float]] = {
    0.99: {"best_known": -459.6, "best_for_gamma": -464.6, "best_for_gamma_return": -712.1},
    0.995: {"best_known": -554.1, "best_for_gamma": -566.2, "best_for_gamma_return": -706.7},
    0.998: {"best_known": -625.3, "best_for_gamma": -627.5, "best_for_gamma_return": -683.2},
}
"""Swing-up, γ -> the discounted return Σ γ^t·r_t from hanging of two swing-ups: the best known
one ("best_known", the sequence of ``PENDULUM_BEST_KNOWN``) and the best the same optimiser
finds, from the same starting guesses, when it maximises the discounted return itself
("best_for_gamma"; its undiscounted return is "best_for_gamma_return"), by
``python -m benchmarks.optimum_pendulum --gamma 0.99`` (and ``0.995``, ``0.998``). Under γ the
best known one stays ahead, by a percent or two; undiscounted, by some tens for 0.99 and 0.995,
while under 0.998 the optimiser's own choice is a swing-up of the same kind as the best."""

ACC_BEST_KNOWN: dict[float, float] = {
    41.0: 364.8,
    50.0: 126.4,
    60.0: 65.0,
    70.0: 44.1,
    80.0: 29.0,
    90.0: 47.4,
    100.0: 77.0,
}
"""ACC, lead-car start (m) -> the best sequence of 600 accelerations found for that start
(``python -m benchmarks.optimum_acc``); the starts are ``rlcourse.tasks.ACC_LEAD_STARTS``."""

ACC_BEST_KNOWN_MEAN = 107.7
"""Mean of ``ACC_BEST_KNOWN`` over the seven starts."""

ACC_POLICY_SEARCH_MEAN = 18.0
"""ACC: mean over the seven starts of the best feedback law of the agent's observation found by
direct search, no learning (``python -m benchmarks.policy_search_acc``)."""

ACC_BEST_FEEDBACK_LAW: dict[str, float] = {"matlab": 30.3, "radar": 49.6}
"""ACC, for each ``observation`` of the env ("matlab": [e, ∫e, v_ego]; "radar": with
d_rel − d_safe and v_lead − v_ego): the mean over the seven starts of the best feedback law
found, the cross-entropy search's best network improved by policy gradients through the car
model (``python -m benchmarks.policy_search_acc --observation ...``, then
``python -m benchmarks.policy_gradient_acc --observation ...``). The yardstick for an agent of
that observation: unlike ``ACC_BEST_KNOWN``, it does not know where the lead car starts."""
