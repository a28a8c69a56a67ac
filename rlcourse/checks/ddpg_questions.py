"""Checked questions of notebook 03_ddpg: predictions the student commits to before the cell
that shows the answer (the broadcast bug in training, the OU noise's correlation time)."""

from __future__ import annotations

from typing import Any

from rlcourse.checks.feedback import Check
from rlcourse.checks.questions import expect_choice, expect_number
from rlcourse.checks.registry import exercise

__all__ = ["check_predict_broadcast_bug", "check_predict_ou_correlation_time"]

# --------------------------------------------------------------------------- 3.8

BROADCAST_CHOICES = {
    "same": "the returns improve about as much as with the right loss",
    "slower": "the returns improve, only more slowly than with the right loss",
    "fails": "the returns do not improve: they stay near those of doing nothing",
    "error": "training stops with a shape error",
}
BROADCAST_WHY_NOT = {
    "same": "tempting, because the loss still falls and nothing raises. But look at what the "
    "(B, B) matrix compares: every Q(S_i, A_i) with every target y_j, not only with its own "
    "y_i. What can a critic learn about one transition from the targets of all the others?",
    "slower": "tempting: the right pairs (the diagonal of the matrix) are still in the loss, "
    "so it looks like a diluted version of eq. 4.7. Work out the mean of (y_j − q_i)² over i "
    "and j: it splits into a term in (q_i − ȳ)² and a term that does not depend on the critic. "
    "Which value does every q_i then move towards?",
    "error": "a (B,) tensor minus a (B, 1) tensor is legal in PyTorch: broadcasting makes a "
    "(B, B) matrix, and its .mean() is a scalar like the right loss. Nothing complains, which "
    "is what makes this bug dangerous.",
}


def predict_broadcast_bug() -> str:
    """The answer of question 3.8 (the reference)."""
    return "fails"


@exercise(
    "predict_broadcast_bug",
    "03_ddpg",
    "3.8",
    "Prediction: the broadcast bug in training",
    predict_broadcast_bug,
)
def check_predict_broadcast_bug(fn: Any) -> None:
    """Check the prediction of what the (B, 1) − (B,) critic loss does to DDPG's training."""
    c = Check("predict_broadcast_bug", fn)
    expect_choice(c, BROADCAST_CHOICES, "fails", BROADCAST_WHY_NOT)


# --------------------------------------------------------------------------- 3.6

OU_THETA = 0.15  # MATLAB's mean attraction, 1/s
OU_DT = 0.05  # the pendulum's sample time, s


def predict_ou_correlation_time() -> float:
    """The answer of question 3.6 (the reference): 1/θ seconds."""
    return 1 / OU_THETA


@exercise(
    "predict_ou_correlation_time",
    "03_ddpg",
    "3.6",
    "Prediction: how long OU noise remembers",
    predict_ou_correlation_time,
)
def check_predict_ou_correlation_time(fn: Any) -> None:
    """Check the predicted 1/e correlation time of the OU noise, in seconds."""
    c = Check("predict_ou_correlation_time", fn)
    expect_number(
        c,
        1 / OU_THETA,
        rtol=0.06,  # the discrete process, (1 − θ·dt)^k = 1/e, gives 6.64 s; 1/θ = 6.67 s
        unit=" s",
        hint="leave the noise out: the drift alone pulls x − μ back by the fraction θ·Δt in "
        "every step of Δt seconds, so x − μ decays like an exponential with rate θ. After how "
        "many SECONDS (not steps) is it down to 1/e of its value? Δt does not matter.",
    )
