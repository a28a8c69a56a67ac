"""Checks for notebook 03_ddpg: returns-to-go, DDPG targets (eq. 4.6), critic loss (4.7),
actor loss (4.8), Ornstein-Uhlenbeck noise, and (in :mod:`rlcourse.checks.ddpg_step`) the
learning step assembled from them."""

from __future__ import annotations

import copy
import math
from typing import Any

import numpy as np
import torch

from rlcourse.agents.ddpg import actor_loss, critic_loss, ddpg_targets
from rlcourse.agents.reinforce import discounted_returns
from rlcourse.checks.ddpg_questions import (
    check_predict_broadcast_bug,
    check_predict_ou_correlation_time,
)
from rlcourse.checks.ddpg_step import check_ddpg_learn_step
from rlcourse.checks.dqn import (
    BROADCAST_HINT,
    _check_grad,
    _loss_value,
    _mse_variants,
    _run_terminated_dtypes,
    _t,
    dtype_note,
    wrong_loss,
)
from rlcourse.checks.feedback import (
    Check,
    Hint,
    Variant,
    describe_type,
    expect_values,
    fmt,
    match_variant,
    same,
    to_plain,
)
from rlcourse.checks.nets import CheckActor, CheckCritic
from rlcourse.checks.registry import exercise
from rlcourse.checks.values import GeneratorValue, TensorValue
from rlcourse.exploration import ou_noise_step

__all__ = [
    "check_discounted_returns",
    "check_ddpg_targets",
    "check_critic_loss",
    "check_actor_loss",
    "check_ou_noise_step",
    "check_ddpg_learn_step",
    "check_predict_broadcast_bug",
    "check_predict_ou_correlation_time",
]


# --------------------------------------------------------------------------- 3.1 returns-to-go


def _returns_variants(r: np.ndarray, g: float) -> list[Variant]:
    t = len(r)
    fwd = np.zeros(t)
    acc = 0.0
    for i in range(t):
        acc = r[i] + g * acc
        fwd[i] = acc
    ref = discounted_returns(r, g)
    from_start = np.array([sum(g**k * r[k] for k in range(i, t)) for i in range(t)])
    hint = "G_t = r_t + γ·G_{t+1}: sweep backwards from the last step (G after it is 0)."
    std = ref.std()
    v = [
        Variant(
            "accumulates forwards from the first step instead of backwards from the end", fwd, hint
        ),
        Variant("returns the returns in reverse order", ref[::-1], hint),
        Variant(
            "counts the discount exponent from the episode start, not from t: "
            "uses γ^k instead of γ^(k−t)",
            from_start,
            hint,
        ),
        Variant(
            "ignores the discount γ (plain sums of the remaining rewards)",
            np.cumsum(r[::-1])[::-1],
            hint,
        ),
        Variant("leaves out r_t: G_t must include the reward of step t itself", ref - r, hint),
        Variant("discounts r_t too: G_t = γ·r_t + …", g * ref, hint),
        Variant("gives every step the whole-episode return G_0", np.full(t, ref[0]), hint),
        Variant(
            "is shifted by one step: it returns G_{t+1} (the return after step t) as G_t",
            np.append(ref[1:], 0.0),
            "store G after adding r_t: G = r_t + γ·G, then G_t = G.",
        ),
        Variant(
            "skips the last step: the loop does not start at t = T − 1",
            np.append(discounted_returns(r[:-1], g), 0.0) if t > 1 else np.zeros(1),
            "sweep t = T−1, T−2, …, 0: for t in reversed(range(len(rewards))).",
        ),
        Variant(
            "discounts twice (γ² per step)",
            discounted_returns(r, g * g),
            "G_t = r_t + γ·G_{t+1}: one factor γ per step.",
        ),
    ]
    if std > 0:
        v.append(
            Variant(
                "normalises the returns (subtracts the mean, divides by the std)",
                (ref - ref.mean()) / std,
                "return the raw G_t; normalising is the agent's business.",
            )
        )
        v.append(
            Variant(
                "normalises the returns (subtracts the mean, divides by the std)",
                (ref - ref.mean()) / (std + 1e-8),
            )
        )
        v.append(Variant("subtracts the mean return (a baseline) from G_t", ref - ref.mean()))
    return v


def _as_vector(c: Check, value: Any, t: int, inputs: dict, expected: np.ndarray) -> np.ndarray:
    if isinstance(value, TensorValue):
        arr = value.array
    elif isinstance(value, np.ndarray):
        arr = value
    elif isinstance(value, list | tuple) and all(
        isinstance(x, int | float | np.integer | np.floating) and not isinstance(x, bool)
        for x in value
    ):
        arr = np.asarray(value, dtype=float)
    else:
        c.fail(
            f"returned {describe_type(value)}, expected an array of shape ({t},)",
            inputs=inputs,
            expected=expected,
            hint="return one G_t per step: an array as long as rewards.",
        )
    if arr.shape != (t,):
        c.fail(
            f"result has shape {arr.shape}, expected ({t},) — one return per step",
            inputs=inputs,
            expected=expected,
            got=value,
        )
    if arr.dtype.kind not in "f":
        c.fail(
            f"result has dtype {arr.dtype}, expected floats",
            inputs=inputs,
            expected=expected,
            got=value,
            hint=Hint(
                "returns are discounted sums, floats even when the rewards are integers; an "
                "array made like `rewards` inherits its integer dtype.",
                fix="returns = np.zeros(len(rewards))  # float64",
            ),
        )
    if not np.all(np.isfinite(arr)):
        c.fail("result contains NaN or inf", inputs=inputs, expected=expected, got=value)
    return arr


@exercise("discounted_returns", "03_ddpg", "3.1", "Returns-to-go", discounted_returns)
def check_discounted_returns(fn: Any) -> None:
    """Check ``discounted_returns(rewards, gamma) -> np.ndarray`` (returns-to-go G_t)."""
    c = Check("discounted_returns", fn)
    rng = c.rng
    g = round(float(rng.uniform(0.8, 0.97)), 2)
    cases = [
        (np.round(rng.uniform(-2.0, 2.0, size=6), 2), g),
        (np.array([round(float(rng.uniform(0.5, 2.0)), 2)]), g),
        (np.round(rng.uniform(-1.0, 3.0, size=4), 2), 0.0),
        (np.round(rng.uniform(-1.0, 3.0, size=5), 2), 1.0),
        (np.round(rng.uniform(-2.0, 2.0, size=4), 2).astype(np.float32), 0.5),
        (np.ones(7), 0.99),  # CartPole: +1 per step
    ]
    results = c.call_many(
        [((r, gm), {}) for r, gm in cases], lambda i: {"rewards": cases[i][0], "gamma": cases[i][1]}
    )
    for (r, gm), res in zip(cases, results, strict=True):
        c.n_cases += 1
        inputs = {"rewards": r, "gamma": gm}
        expected = discounted_returns(r, gm)
        got = _as_vector(c, res.value, len(r), inputs, expected)
        c.unchanged(r, res.args[0], "rewards", inputs)
        expect_values(
            c,
            got,
            expected,
            inputs,
            _returns_variants(r.astype(float), gm),
            hint="G_t = r_t + γ·G_{t+1}, G_T = 0.",
            wrong="returns the wrong G_t",
        )
    c.passed()


# --------------------------------------------------------------------------- 3.2 ddpg_targets


def _ddpg_cases(rng: np.random.Generator) -> list[dict]:
    cases = []
    for b, plan in ((5, "mix"), (4, "none"), (6, "mix")):
        done = np.zeros(b)
        if plan == "mix":
            done[rng.choice(b, size=2, replace=False)] = 1.0
        seeds = [int(s) for s in rng.integers(2**31, size=2)]
        cases.append(
            {
                "rewards": np.round(rng.uniform(-2.0, 2.0, size=b), 2),
                "next_obs": np.round(rng.uniform(-1.5, 1.5, size=(b, 3)), 2),
                "terminated": done,
                "gamma": round(float(rng.uniform(0.8, 0.99)), 2),
                "seeds": seeds,
            }
        )
    return cases


def _ddpg_inputs(case: dict, dt: torch.dtype) -> dict:
    return {
        "rewards": _t(case["rewards"]),
        "next_obs": _t(case["next_obs"]),
        "terminated": _t(case["terminated"], dt),
        "gamma": case["gamma"],
        "actor_target": CheckActor(seed=case["seeds"][0]),
        "critic_target": CheckCritic(seed=case["seeds"][1]),
    }


@exercise("ddpg_targets", "03_ddpg", "3.2", "DDPG targets", ddpg_targets)
def check_ddpg_targets(fn: Any) -> None:
    """Check ``ddpg_targets(rewards, next_obs, terminated, gamma, actor_target, critic_target)``."""
    c = Check("ddpg_targets", fn)
    cases = _ddpg_cases(c.rng)
    runs = _run_terminated_dtypes(
        c, cases, lambda case, dt: tuple(_ddpg_inputs(case, dt).values()), _ddpg_inputs
    )
    for case, dt, res in runs:
        inputs = _ddpg_inputs(case, dt)
        b = len(case["rewards"])
        expected = ddpg_targets(*inputs.values()).numpy()
        with torch.no_grad():
            q_next = (
                inputs["critic_target"](
                    inputs["next_obs"], inputs["actor_target"](inputs["next_obs"])
                )
                .squeeze(-1)
                .numpy()
            )
        shape_hints = {
            (b, b): (
                f"result has shape ({b}, {b}), expected ({b},) — the critic's (B, 1) output "
                "was added to rewards (B,): [B,1] + [B] broadcast",
                BROADCAST_HINT,
            ),
            (b, 1): (
                f"result has shape ({b}, 1), expected ({b},) — the critic's (B, 1) output "
                "was not squeezed",
                "squeeze(-1) the critic's output to (B,).",
            ),
        }
        got = c.tensor(res.value, inputs, (b,), expected=expected, shape_hints=shape_hints)
        for k, name in enumerate(("rewards", "next_obs", "terminated")):
            c.unchanged(inputs[name], res.args[k], name, inputs)
        for k, name in ((4, "actor_target"), (5, "critic_target")):
            c.unchanged(
                inputs[name],
                res.args[k],
                name,
                inputs,
                hint="computing a target never changes the target networks.",
            )
        r, d, g = case["rewards"], case["terminated"], case["gamma"]
        nd = 1 - d
        hint_t = (
            "eq. 4.6: a terminal next state has no future value, so y = R there; "
            "multiply the bootstrap term by (1 − terminated)."
        )
        variants = [
            Variant("bootstraps from a terminal state", r + g * q_next, hint_t),
            Variant(
                "bootstraps only from terminal states: (1 − terminated) is inverted",
                r + g * d * q_next,
                hint_t,
            ),
            Variant(
                "drops the reward on terminal rows: R is multiplied by (1 − terminated) too",
                (r + g * q_next) * nd,
                "eq. 4.6: on a terminal row y = R, not 0.",
            ),
            Variant(
                "forgets the discount γ", r + nd * q_next, "eq. 4.6: y = R + γ·Q_t(S', π_t(S'))."
            ),
            Variant("discounts twice (γ²)", r + g * g * nd * q_next),
            Variant("forgets the reward R", g * nd * q_next, "eq. 4.6 starts with R."),
            Variant(
                "averages the critic's values over the batch: each row needs its own "
                "Q_t(S'_i, π_t(S'_i))",
                r + g * nd * q_next.mean(),
                "squeeze(-1) the critic's (B, 1) output; do not .mean() it.",
            ),
        ]
        expect_values(
            c,
            got,
            expected,
            inputs,
            variants,
            hint="eq. 4.6: y = R + γ·(1 − terminated)·Q_t(S', π_t(S')), with the "
            "TARGET actor choosing the next action and the TARGET critic scoring it.",
        )
        if got.requires_grad:
            c.fail(
                "the targets carry a gradient (requires_grad=True): they were not detached",
                inputs=inputs,
                expected=f"{fmt(expected)} with requires_grad=False",
                got=got,
                hint="compute y under `with torch.no_grad():` — eq. 4.6's y is a fixed "
                "regression target for the critic, no gradient may flow into the target nets.",
            )
    c.passed(f"all {len(cases)} cases pass{dtype_note(runs)}")


# --------------------------------------------------------------------------- 3.3 critic_loss


def _critic_cases(rng: np.random.Generator) -> list[dict]:
    cases = []
    for b in (5, 4, 6):
        cases.append(
            {
                "seed": int(rng.integers(2**31)),
                "obs": np.round(rng.uniform(-1.5, 1.5, size=(b, 3)), 2),
                "actions": np.round(rng.uniform(-2.0, 2.0, size=(b, 1)), 2),
                "targets": np.round(rng.uniform(-3.0, 1.0, size=b), 2),
            }
        )
    return cases


def _critic_inputs(case: dict) -> dict:
    return {
        "critic": CheckCritic(seed=case["seed"]),
        "obs": _t(case["obs"]),
        "actions": _t(case["actions"]),
        "targets": _t(case["targets"]),
    }


def _param_grads(module: torch.nn.Module) -> dict[str, np.ndarray]:
    return {
        k: (np.zeros(tuple(p.shape), np.float32) if p.grad is None else p.grad.numpy().copy())
        for k, p in module.named_parameters()
    }


@exercise("critic_loss", "03_ddpg", "3.3", "Critic loss", critic_loss)
def check_critic_loss(fn: Any) -> None:
    """Check ``critic_loss(critic, obs, actions, targets) -> Tensor[]``, value and gradient."""
    c = Check("critic_loss", fn)
    cases = _critic_cases(c.rng)
    results = c.call_many(
        [(tuple(_critic_inputs(case).values()), {}, {"backward": True}) for case in cases],
        lambda i: _critic_inputs(cases[i]),
    )
    for case, res in zip(cases, results, strict=True):
        c.n_cases += 1
        inputs = _critic_inputs(case)
        work = copy.deepcopy(inputs["critic"])
        loss = critic_loss(work, inputs["obs"], inputs["actions"], inputs["targets"])
        loss.backward()
        expected = loss.item()
        y = case["targets"]
        with torch.no_grad():
            q = inputs["critic"](inputs["obs"], inputs["actions"]).squeeze(-1).numpy()
        got = _loss_value(c, res, inputs, expected, len(y), "eq. 4.7", "the critic")
        for k, name in enumerate(("critic", "obs", "actions", "targets")):
            c.unchanged(inputs[name], res.args[k], name, inputs)
        if not np.isclose(got, expected, rtol=1e-5, atol=1e-6):
            v = match_variant(got, expected, _mse_variants(q, y, "eq. 4.7"))
            c.fail(
                v.symptom if v else wrong_loss(got, expected),
                inputs=inputs,
                expected=expected,
                got=res.value,
                hint=v.hint
                if v
                else "eq. 4.7: L = (1/M)·Σ (y_i − Q(S_i, A_i))² with "
                "Q(S_i, A_i) = critic(obs, actions).squeeze(-1).",
            )
        _check_grad(c, res, "0", _param_grads(work), inputs, "the critic")
    c.passed()


# --------------------------------------------------------------------------- 3.4 actor_loss


@exercise("actor_loss", "03_ddpg", "3.4", "Actor loss", actor_loss)
def check_actor_loss(fn: Any) -> None:
    """Check ``actor_loss(actor, critic, obs) -> Tensor[]``: −mean Q(S, π(S)), gradient to π."""
    c = Check("actor_loss", fn)
    cases = []
    for b in (5, 4, 6):
        seeds = [int(s) for s in c.rng.integers(2**31, size=2)]
        cases.append({"seeds": seeds, "obs": np.round(c.rng.uniform(-1.5, 1.5, size=(b, 3)), 2)})

    def inputs_of(case: dict) -> dict:
        return {
            "actor": CheckActor(seed=case["seeds"][0]),
            "critic": CheckCritic(seed=case["seeds"][1]),
            "obs": _t(case["obs"]),
        }

    results = c.call_many(
        [(tuple(inputs_of(case).values()), {}, {"backward": True}) for case in cases],
        lambda i: inputs_of(cases[i]),
    )
    for case, res in zip(cases, results, strict=True):
        c.n_cases += 1
        inputs = inputs_of(case)
        actor, critic = copy.deepcopy(inputs["actor"]), copy.deepcopy(inputs["critic"])
        loss = actor_loss(actor, critic, inputs["obs"])
        loss.backward()
        expected = loss.item()
        with torch.no_grad():
            q = critic(inputs["obs"], actor(inputs["obs"])).squeeze(-1).numpy()
        b = len(q)
        got = _loss_value(c, res, inputs, expected, b, "eq. 4.8", "the actor")
        for k, name in enumerate(("actor", "critic", "obs")):
            c.unchanged(inputs[name], res.args[k], name, inputs)
        if not np.isclose(got, expected, rtol=1e-5, atol=1e-6):
            variants = [
                Variant(
                    "has the wrong sign: minimising +mean Q drives the actor to LOW values",
                    q.mean(),
                    "eq. 4.8 ascends Q; an optimiser descends, so the loss is "
                    "−(1/M)·Σ Q(S_i, π(S_i)).",
                ),
                Variant(
                    "sums over the batch instead of averaging: eq. 4.8 has 1/M",
                    -q.sum(),
                    "use .mean() over the batch.",
                ),
                Variant("has the wrong sign and sums instead of averaging", q.sum()),
                Variant("squares Q: eq. 4.8 uses Q itself", -(q**2).mean()),
                Variant("has the wrong sign and squares Q", (q**2).mean()),
            ]
            v = match_variant(got, expected, variants)
            c.fail(
                v.symptom if v else wrong_loss(got, expected),
                inputs=inputs,
                expected=expected,
                got=res.value,
                hint=v.hint if v else "eq. 4.8 as a loss: −critic(obs, actor(obs)).mean().",
            )
        _check_grad(c, res, "0", _param_grads(actor), inputs, "the actor")
    c.passed()


# --------------------------------------------------------------------------- 3.5 OU noise


def _ou_array(c: Check, value: Any, shape: tuple, inputs: dict, expected: Any = None) -> np.ndarray:
    if isinstance(value, TensorValue):
        c.fail(
            "returned a torch tensor, expected a numpy array",
            inputs=inputs,
            got=value,
            hint="the noise is added to a numpy action: keep it in numpy.",
        )
    if not isinstance(value, np.ndarray):
        c.fail(
            f"returned {describe_type(value)}, expected a numpy array of shape {shape}",
            inputs=inputs,
            expected=expected,
            got=value,
            hint="return the new state x + θ(μ − x)dt + σ√dt·N(0, 1) as an array like x.",
        )
    if value.shape != shape:
        c.fail(
            f"result has shape {value.shape}, expected {shape} (the shape of x)",
            inputs=inputs,
            expected=expected,
            got=value,
            hint=Hint(
                "each element of x gets its own N(0, 1) draw: the noise has the shape of x.",
                fix="rng.standard_normal(x.shape)",
            ),
        )
    if value.dtype.kind != "f":
        c.fail(f"result has dtype {value.dtype}, expected floats", inputs=inputs, got=value)
    if not np.all(np.isfinite(value)):
        c.fail("result contains NaN or inf", inputs=inputs, expected=expected, got=value)
    return value


@exercise("ou_noise_step", "03_ddpg", "3.5", "Ornstein-Uhlenbeck noise step", ou_noise_step)
def check_ou_noise_step(fn: Any) -> None:
    """Check ``ou_noise_step(x, mu, theta, sigma, dt, rng) -> np.ndarray``: drift exactly,
    the noise's scale statistically, rng use and reproducibility."""
    c = Check("ou_noise_step", fn)
    rng = c.rng
    theta = round(float(rng.uniform(0.15, 0.6)), 2)
    mu = round(float(rng.uniform(-0.5, 0.5)), 2)
    sigma = round(float(rng.uniform(0.2, 0.5)), 2)
    dt = 0.05
    seeds = [int(s) for s in rng.integers(2**31, size=4)]
    x_det = np.round(rng.uniform(-1.5, 1.5, size=5), 2)
    n = 4000
    x_big = np.full(n, round(float(rng.uniform(-1.0, 1.0)), 2))
    dt_big = 0.01
    twin = [np.random.default_rng(seeds[2]), np.random.default_rng(seeds[2])]
    x_small = np.array([0.3, -0.4])
    calls = [
        ((x_det, mu, theta, 0.0, dt, np.random.default_rng(seeds[0])), {}),
        ((x_big, mu, theta, sigma, dt_big, np.random.default_rng(seeds[1])), {}),
        ((x_small, mu, theta, sigma, dt, twin[0]), {}),
        ((x_small, mu, theta, sigma, dt, twin[1]), {}),
    ]
    names = ("x", "mu", "theta", "sigma", "dt", "rng")

    def inputs(i: int) -> dict:
        args = calls[i][0]
        shown = dict(zip(names, args, strict=True))
        shown["rng"] = f"np.random.default_rng({seeds[[0, 1, 2, 2][i]]})"
        return shown

    results = c.call_many(calls, inputs)
    c.n_cases = len(calls)
    for i, res in enumerate(results):
        c.unchanged(
            calls[i][0][0],
            res.args[0],
            "x",
            inputs(i),
            hint="return a new array (x + ...), do not add into x with +=.",
        )

    # 1. Drift with σ = 0: exactly x + θ(μ − x)dt.
    want = ou_noise_step(x_det, mu, theta, 0.0, dt, np.random.default_rng(0))
    got = _ou_array(c, results[0].value, x_det.shape, inputs(0), want)
    hint = "one step of dx = θ(μ − x)dt + σ dW: x + θ(μ − x)·dt + σ·√dt·N(0, 1)."
    variants = [
        Variant(
            "the drift has the wrong sign: θ(x − μ) pushes x away from μ",
            x_det + theta * (x_det - mu) * dt,
            hint,
        ),
        Variant(
            "the drift is missing dt: θ(μ − x) must be multiplied by the time step",
            x_det + theta * (mu - x_det),
            hint,
        ),
        Variant(
            "returns only the increment, not the new state x + increment",
            theta * (mu - x_det) * dt,
            hint,
        ),
        Variant("drops the drift term θ(μ − x)dt", x_det, hint),
        Variant("uses θ·μ·dt without −θ·x·dt", x_det + theta * mu * dt, hint),
    ]
    expect_values(
        c,
        got,
        want,
        inputs(0),
        variants,
        hint=hint,
        atol=1e-7,
        wrong="with σ = 0 the result is not the drift step x + θ(μ − x)dt",
    )

    # 2. Noise scale: (x' − drift) ~ N(0, σ²dt) elementwise.
    got = _ou_array(c, results[1].value, x_big.shape, inputs(1))
    drift = x_big + theta * (mu - x_big) * dt_big
    noise = got - drift
    scale = sigma * math.sqrt(dt_big)
    sd = float(noise.std())
    mean = float(noise.mean())
    # sample sd has relative standard error ≈ 1/√(2n) = 1.1 %: ±8 % is 7 standard errors.
    if float(np.ptp(noise)) == 0.0:
        c.fail(
            "every element got the same noise draw",
            inputs=inputs(1),
            hint=Hint(
                "each element of x gets its own N(0, 1) draw: the noise has the shape of x.",
                fix="rng.standard_normal(x.shape)",
            ),
        )
    if abs(sd / scale - 1.0) > 0.08:
        ratio = sd / scale
        candidates = [
            ("the noise is missing √dt: its scale is σ instead of σ√dt", 1 / math.sqrt(dt_big)),
            ("the noise uses dt where √dt belongs: scale σ·dt", math.sqrt(dt_big)),
            (
                "the noise scale is σ²·dt (a variance) where σ√dt (a standard deviation) belongs",
                sigma * math.sqrt(dt_big),
            ),
            ("the noise scale is σ·√dt·σ: σ is applied twice", sigma),
            ("the noise is uniform on [−1, 1) instead of standard normal", 1 / math.sqrt(3)),
            (
                "the noise is uniform on [0, 1) (rng.random) instead of standard normal",
                1 / math.sqrt(12),
            ),
            ("the noise is missing σ: its scale is √dt", 1 / sigma),
        ]
        symptom = next(
            (s for s, want_ratio in candidates if abs(ratio / want_ratio - 1) < 0.1),
            "the noise has the wrong size",
        )
        c.fail(
            symptom,
            inputs=inputs(1),
            expected=f"x' − (x + θ(μ − x)dt) with std σ·√dt = {scale:.4g} over {n} elements",
            got=f"std {sd:.4g}",
            hint="the increment of a Wiener process over dt has std √dt: σ·√dt·N(0, 1).",
        )
    if abs(mean) > 6 * scale / math.sqrt(n):
        c.fail(
            "the noise is not centred on 0 (or the drift is wrong)",
            inputs=inputs(1),
            expected=f"x' − (x + θ(μ − x)dt) with mean ≈ 0 (±{6 * scale / math.sqrt(n):.2g})",
            got=f"mean {mean:.4g}",
            hint=Hint(
                "the Wiener increment is normal with mean 0, N(0, 1), not uniform on [0, 1).",
                fix="rng.standard_normal(x.shape)",
            ),
        )
    after = results[1].args[5] if len(results[1].args) > 5 else None
    if not isinstance(after, GeneratorValue) or same(
        after, to_plain(np.random.default_rng(seeds[1]))
    ):
        c.fail(
            "does not draw from the rng argument",
            inputs=inputs(1),
            hint="use the generator you are given (rng.standard_normal(x.shape)), not "
            "np.random.* : then a seed reproduces the noise.",
        )
    # 3. Reproducible: the same seed gives the same step.
    a = _ou_array(c, results[2].value, x_small.shape, inputs(2))
    b = _ou_array(c, results[3].value, x_small.shape, inputs(3))
    if not np.array_equal(a, b):
        c.fail(
            "is not reproducible: two generators with the same seed gave different noise",
            inputs=inputs(2),
            got=f"{fmt(a)} and {fmt(b)}",
            hint="draw every random number from rng, never from np.random or random.",
        )
    c.passed("drift, noise scale σ√dt, rng use and reproducibility pass")
