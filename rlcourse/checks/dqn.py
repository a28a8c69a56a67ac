"""Checks for notebook 02_dqn: ε decay (eq. 4.5), targets (4.2), loss (4.3), soft update (4.4)
and the learning step that puts them together (steps 5–7 of the algorithm)."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
import torch

from rlcourse.agents.dqn import dqn_learn_step, dqn_loss, dqn_targets
from rlcourse.agents.networks import soft_update
from rlcourse.checks import sandbox
from rlcourse.checks.feedback import (
    Check,
    Hint,
    Variant,
    expect_values,
    first_different_param,
    fmt,
    match_variant,
    same,
    scalar_cases,
    to_plain,
)
from rlcourse.checks.nets import CheckMLP
from rlcourse.checks.registry import exercise
from rlcourse.checks.values import CallResult, ExceptionInfo, ModuleValue, TensorValue
from rlcourse.exploration import decay_epsilon

__all__ = [
    "check_decay_epsilon",
    "check_dqn_targets",
    "check_dqn_loss",
    "check_soft_update",
    "check_dqn_learn_step",
    "check_predict_epsilon_floor",
    "epsilon_floor_steps",
]

BROADCAST_HINT = (
    "a (B, 1) column minus a (B,) row broadcasts to (B, B) without any error; keep every "
    "per-sample quantity 1-D: .squeeze(-1) a (B, 1) tensor, or use .max(dim=1).values."
)


def _t(values: Any, dtype: torch.dtype = torch.float32) -> torch.Tensor:
    return torch.tensor(np.asarray(values), dtype=dtype)


# --------------------------------------------------------------------------- 2.1 decay_epsilon


def _decay_variants(eps: float, r: float, eps_min: float) -> list[Variant]:
    hint = "eq. 4.5: ε ← max(ε·(1 − r), ε_min): shrink by the fraction r, never below ε_min."
    return [
        Variant("multiplies by r instead of (1 − r): ε·r", max(eps * r, eps_min), hint),
        Variant("multiplies by r instead of (1 − r) and has no floor", eps * r, hint),
        Variant("goes below ε_min: the floor max(…, ε_min) is missing", eps * (1 - r), hint),
        Variant(
            "uses min where max belongs, so ε never stays above ε_min",
            min(eps * (1 - r), eps_min),
            hint,
        ),
        Variant("subtracts r instead of multiplying by (1 − r)", max(eps - r, eps_min), hint),
        Variant("uses ε·exp(−r) instead of ε·(1 − r)", max(eps * np.exp(-r), eps_min), hint),
        Variant(
            "divides by (1 + r) instead of multiplying by (1 − r)",
            max(eps / (1 + r), eps_min),
            hint,
        ),
        Variant(
            "applies the floor before decaying: max(ε, ε_min)·(1 − r)",
            max(eps, eps_min) * (1 - r),
            hint,
        ),
        Variant("returns ε unchanged", eps, hint),
        Variant("always returns ε_min", eps_min, hint),
    ]


@exercise("decay_epsilon", "02_dqn", "2.1", "ε decay", decay_epsilon)
def check_decay_epsilon(fn: Any) -> None:
    """Check ``decay_epsilon(epsilon, decay_rate, epsilon_min) -> float``."""
    c = Check("decay_epsilon", fn)
    rng = c.rng
    eps_min = round(float(rng.uniform(0.01, 0.1)), 3)
    r = round(float(rng.uniform(0.05, 0.3)), 3)
    cases = [
        ((1.0, 0.01, 0.01), {}),  # MATLAB-like first step: 0.99
        ((round(float(rng.uniform(0.4, 0.9)), 3), r, eps_min), {}),
        ((round(eps_min * (1 + r / 2), 5), r, eps_min), {}),  # one step would cross the floor
        ((eps_min, r, eps_min), {}),  # at the floor: stays there
        ((round(float(rng.uniform(0.3, 0.6)), 3), 0.0, eps_min), {}),  # r = 0: unchanged
        ((np.float64(0.5), np.float64(r), np.float64(eps_min)), {}),
    ]
    names = ("epsilon", "decay_rate", "epsilon_min")
    hint = "eq. 4.5: ε ← max(ε·(1 − r), ε_min)."
    scalar_cases(c, names, decay_epsilon, cases, _decay_variants, hint)
    c.passed()


# --------------------------------------------------------------------------- 2.2 dqn_targets


def _run_terminated_dtypes(
    c: Check,
    cases: list[dict],
    make_args: Callable[[dict, torch.dtype], tuple],
    inputs_of: Callable[[dict, torch.dtype], dict],
) -> list[tuple[dict, torch.dtype, CallResult]]:
    """Run every case with ``terminated`` as bool and as float 0/1; keep the dtypes that run.

    Both conventions are common and both are correct; an implementation that works with one
    of them (on every case) is judged on that one.
    """
    dtypes = (torch.bool, torch.float32)
    calls = [(make_args(case, dt), {}) for dt in dtypes for case in cases]
    results = sandbox.call_many(c.fn, calls)
    runs = []
    per_dtype = {}
    for k, dt in enumerate(dtypes):
        chunk = results[k * len(cases) : (k + 1) * len(cases)]
        per_dtype[dt] = chunk
        if all(r.ok for r in chunk):
            runs += [(case, dt, r) for case, r in zip(cases, chunk, strict=True)]
    if not runs:
        for i, r in enumerate(per_dtype[torch.bool]):
            if not r.ok:
                other = next((x for x in per_dtype[torch.float32] if not x.ok), None)
                if other is not None and other.error is not None and r.error is not None:
                    r.error = ExceptionInfo(
                        r.error.type,
                        f"{r.error.message} (with terminated as float 0/1 it raised "
                        f"{other.error.type}: {other.error.message})",
                        r.error.traceback,
                    )
                c.require_ok(r, inputs_of(cases[i], torch.bool))
    c.n_cases = len(runs)
    return runs


def _targets_variants(r: np.ndarray, nq: np.ndarray, d: np.ndarray, g: float) -> list[Variant]:
    nd = 1.0 - d
    mx = nq.max(axis=1)
    hint_t = (
        "eq. 4.2: a terminal next state has no future value, so y = R there; multiply the "
        "bootstrap term by (1 − terminated)."
    )
    return [
        Variant("bootstraps from a terminal state", r + g * mx, hint_t),
        Variant(
            "bootstraps only from terminal states: (1 − terminated) is inverted",
            r + g * d * mx,
            hint_t,
        ),
        Variant(
            "drops the reward on terminal rows: R is multiplied by (1 − terminated) too",
            (r + g * mx) * nd,
            "eq. 4.2: on a terminal row y = R, not 0.",
        ),
        Variant(
            "uses min over the next actions where max belongs",
            r + g * nd * nq.min(axis=1),
            "eq. 4.2: the best next action, max_a' Q_t(S', a').",
        ),
        Variant(
            "uses the mean over the next actions where max belongs",
            r + g * nd * nq.mean(axis=1),
            "eq. 4.2: max_a' Q_t(S', a'), not the average.",
        ),
        Variant(
            "sums over the next actions where max belongs",
            r + g * nd * nq.sum(axis=1),
            "eq. 4.2: max_a' Q_t(S', a').",
        ),
        Variant(
            "uses the index of the best action (argmax) instead of its value (max)",
            r + g * nd * nq.argmax(axis=1),
            "use .max(dim=1).values, not .argmax(dim=1).",
        ),
        Variant("uses the first action's value instead of the max", r + g * nd * nq[:, 0]),
        Variant("forgets the discount γ", r + nd * mx, "eq. 4.2: y = R + γ·max_a' Q_t(S', a')."),
        Variant("discounts twice (γ²)", r + g * g * nd * mx),
        Variant("forgets the reward R", g * nd * mx, "eq. 4.2 starts with R."),
    ]


def _targets_cases(rng: np.random.Generator) -> list[dict]:
    cases = []
    for b, n, plan in ((5, 3, "mix"), (4, 2, "none"), (6, 4, "mix")):
        while True:
            nq = np.round(rng.uniform(-3.0, 3.0, size=(b, n)), 2)
            if np.all(np.ptp(nq, axis=1) > 0.3):
                break
        if plan == "none":
            done = np.zeros(b)
        else:
            done = np.zeros(b)
            done[rng.choice(b, size=2, replace=False)] = 1.0
        cases.append(
            {
                "rewards": np.round(rng.uniform(-2.0, 2.0, size=b), 2),
                "next_q_target": nq,
                "terminated": done,
                "gamma": round(float(rng.uniform(0.8, 0.99)), 2),
            }
        )
    return cases


def _targets_inputs(case: dict, dt: torch.dtype) -> dict:
    return {
        "rewards": _t(case["rewards"]),
        "next_q_target": _t(case["next_q_target"]),
        "terminated": _t(case["terminated"], dt),
        "gamma": case["gamma"],
    }


@exercise("dqn_targets", "02_dqn", "2.3", "DQN targets", dqn_targets)
def check_dqn_targets(fn: Any) -> None:
    """Check ``dqn_targets(rewards, next_q_target, terminated, gamma) -> Tensor[B]``."""
    c = Check("dqn_targets", fn)
    cases = _targets_cases(c.rng)
    runs = _run_terminated_dtypes(
        c, cases, lambda case, dt: tuple(_targets_inputs(case, dt).values()), _targets_inputs
    )
    for case, dt, res in runs:
        inputs = _targets_inputs(case, dt)
        b, n = case["next_q_target"].shape
        expected = dqn_targets(*inputs.values()).numpy()
        shape_hints = {
            (b, b): (
                f"result has shape ({b}, {b}), expected ({b},) — [B,1] + [B] broadcast",
                BROADCAST_HINT,
            ),
            (b, 1): (
                f"result has shape ({b}, 1), expected ({b},)",
                "use .max(dim=1).values (no keepdim) so y stays 1-D.",
            ),
            (n,): (
                f"result has shape ({n},), expected ({b},) — the max was taken over the "
                "batch (dim 0) instead of the actions (dim 1)",
                "next_q_target.max(dim=1).",
            ),
        }
        got = c.tensor(res.value, inputs, (b,), expected=expected, shape_hints=shape_hints)
        for k, name in enumerate(("rewards", "next_q_target", "terminated")):
            c.unchanged(inputs[name], res.args[k], name, inputs)
        variants = _targets_variants(
            case["rewards"], case["next_q_target"], case["terminated"], case["gamma"]
        )
        expect_values(
            c,
            got,
            expected,
            inputs,
            variants,
            hint="eq. 4.2: y = R + γ·(1 − terminated)·max_a' Q_t(S', a').",
        )
    c.passed(f"all {len(cases)} cases pass{dtype_note(runs)}")


def dtype_note(runs: list) -> str:
    """The success line's note on which ``terminated`` dtypes the function accepts."""
    kinds = {dt for _, dt, _ in runs}
    if len(kinds) == 2:
        return " (terminated as bool or float 0/1)"
    if torch.bool in kinds:
        return (
            " with terminated as bool — note: it raises for float 0/1, which the replay buffer "
            "passes; (1 - terminated.float()) accepts both"
        )
    return " with terminated as float 0/1 — note: it raises for a bool tensor"


# --------------------------------------------------------------------------- 2.3 dqn_loss


def _loss_cases(rng: np.random.Generator) -> list[dict]:
    cases = []
    for b, n in ((5, 3), (4, 4), (6, 2)):
        q = np.round(rng.uniform(-2.0, 2.0, size=(b, n)), 2)
        actions = rng.integers(n, size=b)
        actions[0] = (int(np.argmax(q[0])) + 1) % n  # a taken action that is not the greedy one
        cases.append(
            {
                "q_values": q,
                "actions": actions,
                "targets": np.round(rng.uniform(-2.0, 2.0, size=b), 2),
            }
        )
    return cases


def _loss_inputs(case: dict) -> dict:
    return {
        "q_values": _t(case["q_values"]).requires_grad_(True),
        "actions": _t(case["actions"], torch.int64),
        "targets": _t(case["targets"]),
    }


def _mse_variants(qa: np.ndarray, y: np.ndarray, eq: str) -> list[Variant]:
    d = y - qa
    huber = np.where(np.abs(d) < 1, 0.5 * d**2, np.abs(d) - 0.5).mean()
    b = len(y)
    return [
        Variant(
            f"sums over the batch instead of averaging: {eq} has 1/M",
            (d**2).sum(),
            f"{eq}: L = (1/M)·Σ (y_i − Q(S_i, A_i))², i.e. .mean(), not .sum().",
        ),
        Variant(
            f"subtracts a ({b}, 1) column from the ({b},) targets, so the mean runs over a "
            f"({b}, {b}) grid — [B,1] − [B] broadcast",
            ((y[None, :] - qa[:, None]) ** 2).mean(),
            BROADCAST_HINT,
        ),
        Variant(
            "takes the square root of the mean squared error (RMSE)",
            np.sqrt((d**2).mean()),
            f"{eq} is the mean squared error itself.",
        ),
        Variant("halves the mean squared error", 0.5 * (d**2).mean(), f"{eq} has no factor ½."),
        Variant(
            "uses the absolute error instead of the squared error",
            np.abs(d).mean(),
            f"{eq} squares the error.",
        ),
        Variant(
            "uses the Huber (smooth L1) loss instead of the squared error",
            huber,
            f"{eq} is the plain mean squared error.",
        ),
        Variant(
            "forgets to square the error: the mean of (y − Q) is not a loss",
            d.mean(),
            f"{eq} squares each error before averaging, so positive and negative errors "
            "cannot cancel.",
        ),
        Variant("forgets to square the error: the mean of (Q − y) is not a loss", -d.mean()),
    ]


@exercise("dqn_loss", "02_dqn", "2.4", "DQN loss", dqn_loss)
def check_dqn_loss(fn: Any) -> None:
    """Check ``dqn_loss(q_values, actions, targets) -> Tensor[]``, its value and gradient."""
    c = Check("dqn_loss", fn)
    cases = _loss_cases(c.rng)
    results = c.call_many(
        [(tuple(_loss_inputs(case).values()), {}, {"backward": True}) for case in cases],
        lambda i: _loss_inputs(cases[i]),
    )
    for case, res in zip(cases, results, strict=True):
        c.n_cases += 1
        inputs = _loss_inputs(case)
        q, a, y = case["q_values"], case["actions"], case["targets"]
        b = len(y)
        loss = dqn_loss(*inputs.values())
        loss.backward()
        expected = loss.item()
        qa = q[np.arange(b), a]
        got = _loss_value(c, res, inputs, expected, b, "eq. 4.3", "q_values")
        for k, name in enumerate(("q_values", "actions", "targets")):
            c.unchanged(inputs[name], res.args[k], name, inputs)
        variants = [
            Variant(
                "uses max_a Q(S, a) where the taken action's value Q(S, A) belongs",
                ((y - q.max(axis=1)) ** 2).mean(),
                Hint(
                    "eq. 4.3 compares y_i with Q(S_i, A_i) of the action actually taken: one "
                    "entry per row of q_values, in column A_i.",
                    fix="q_values.gather(1, actions.unsqueeze(1)).squeeze(1)",
                ),
            ),
            Variant(
                "uses every action's value, not just the taken action's",
                ((y[:, None] - q) ** 2).mean(),
                Hint(
                    "eq. 4.3 compares y_i with Q(S_i, A_i) of the action actually taken: one "
                    "entry per row of q_values, in column A_i.",
                    fix="q_values.gather(1, actions.unsqueeze(1)).squeeze(1)",
                ),
            ),
            Variant(
                "indexes q_values[:, actions] (a B×B matrix) instead of one entry per row",
                ((y[None, :] - q[:, a]) ** 2).mean(),
                Hint(
                    "eq. 4.3 compares y_i with Q(S_i, A_i) of the action actually taken: one "
                    "entry per row of q_values, in column A_i.",
                    fix="q_values.gather(1, actions.unsqueeze(1)).squeeze(1)",
                ),
            ),
            Variant(
                "indexes q_values[:, actions] (a B×B matrix) instead of one entry per row",
                ((y[:, None] - q[:, a]) ** 2).mean(),
                Hint(
                    "eq. 4.3 compares y_i with Q(S_i, A_i) of the action actually taken: one "
                    "entry per row of q_values, in column A_i.",
                    fix="q_values.gather(1, actions.unsqueeze(1)).squeeze(1)",
                ),
            ),
        ] + _mse_variants(qa, y, "eq. 4.3")
        v = match_variant(got, expected, variants)
        if not np.isclose(got, expected, rtol=1e-5, atol=1e-6):
            c.fail(
                v.symptom if v else wrong_loss(got, expected),
                inputs=inputs,
                expected=expected,
                got=res.value,
                hint=v.hint if v else "eq. 4.3: L = mean over the batch of (y_i − Q(S_i, A_i))².",
            )
        _check_grad(c, res, "0", inputs["q_values"].grad.numpy(), inputs, "q_values")
    c.passed()


def wrong_loss(got: float, expected: float) -> str:
    """The generic symptom for a wrong loss, naming a simple factor (2×, ½×, ...) if it is one."""
    from fractions import Fraction

    if abs(expected) > 1e-9:
        ratio = got / expected
        simple = Fraction(ratio).limit_denominator(10)
        if abs(float(simple) - ratio) < 1e-5 * abs(ratio) and simple not in (0, 1):
            return f"returns {simple} × the expected loss (a missing or extra factor?)"
    return "returns the wrong loss"


def _loss_value(
    c: Check, res: CallResult, inputs: dict, expected: float, b: int, eq: str, what: str
) -> float:
    """The scalar loss a student returned; fail on non-tensors, per-sample losses, no grad."""
    value = res.value
    if not isinstance(value, TensorValue):
        c.number(value, inputs, expected=expected)
        c.fail(
            "returned a plain number, not a tensor (was .item() or float() used?)",
            inputs=inputs,
            expected=f"a 0-d tensor ≈ {fmt(expected)} with requires_grad=True",
            got=value,
            hint="return the loss tensor itself so loss.backward() can train the network.",
        )
    if value.array.size != 1:
        if value.shape in ((b,), (b, 1)):
            symptom = f"returns one loss per sample, shape {value.shape}: average them"
        elif value.shape == (b, b):
            symptom = f"result has shape ({b}, {b}), not a scalar — [B,1] − [B] broadcast"
        else:
            symptom = f"result has shape {value.shape}, expected a scalar (shape ())"
        c.fail(
            symptom,
            inputs=inputs,
            expected=expected,
            got=value,
            hint=f"{eq}: L = (1/M)·Σ (...)² is one number: finish with .mean().",
        )
    got = c.number(value, inputs, expected=expected)
    if value.requires_grad and res.grad_error and "second time" in res.grad_error:
        c.fail(
            "calls .backward() itself: the loss function must only compute and return the loss",
            inputs=inputs,
            note=res.grad_error.split(" (or ", 1)[0],
            hint="the agent calls optimizer.zero_grad(), loss.backward() and optimizer.step() "
            "on the tensor you return; remove the .backward() call from your function.",
        )
    if value.requires_grad and res.grad_error:
        c.fail(
            f"no gradient reaches {what}: the loss has no autograd graph behind it",
            inputs=inputs,
            expected=f"a tensor ≈ {fmt(expected)} computed from {what} with torch operations",
            got=value,
            note=res.grad_error,
            hint="a tensor rebuilt from numbers (torch.tensor(...), .item(), numpy) is not "
            f"connected to {what}; compute the loss with torch operations.",
        )
    if not value.requires_grad or res.grad_error:
        c.fail(
            "the loss carries no gradient (requires_grad=False): nothing would be trained",
            inputs=inputs,
            expected=f"a tensor ≈ {fmt(expected)} with requires_grad=True",
            got=value,
            hint="do not detach the network's output or rebuild the loss from numbers "
            "(torch.tensor(...), .item(), numpy); compute it with torch operations.",
        )
    return got


def _check_grad(
    c: Check, res: CallResult, prefix: str, expected: Any, inputs: dict, what: str
) -> None:
    """Compare the gradients behind the loss with the reference's (one tensor or a module)."""
    grads = res.grads or {}
    items = (
        [(prefix, expected)]
        if isinstance(expected, np.ndarray)
        else [(f"{prefix}.{k}", v) for k, v in expected.items()]
    )
    for key, want in items:
        have = grads.get(key)
        if have is None:
            if not np.any(want):
                continue
            c.fail(
                f"no gradient reaches {what}: it was detached from the loss",
                inputs=inputs,
                hint="remove .detach() / torch.no_grad() / .data on the path from "
                f"{what} to the loss.",
            )
        if have.shape != want.shape or not np.allclose(have, want, rtol=1e-4, atol=1e-6):
            if have.shape == want.shape and np.allclose(have, 2 * want, rtol=1e-4, atol=1e-6):
                c.fail(
                    f"the gradient reaching {what} is doubled: does your function call "
                    ".backward() itself?",
                    inputs=inputs,
                    expected=f"∂L/∂{key.split('.', 1)[-1]} = {fmt(want)}",
                    got=f"{fmt(have)}",
                    hint="the agent calls loss.backward() on the tensor you return; a "
                    ".backward() inside the function adds the same gradient a second time.",
                )
            zero = not np.any(have)
            c.fail(
                f"no gradient reaches {what}: it was detached from the loss"
                if zero
                else f"the gradient of the loss with respect to {what} is wrong",
                inputs=inputs,
                expected=f"∂L/∂{key.split('.', 1)[-1]} = {fmt(want)}",
                got=f"{fmt(have)}",
                hint="the value may be right while the graph is not: avoid .detach(), "
                ".data and numpy on the path to the loss.",
            )


# --------------------------------------------------------------------------- 2.4 soft_update


def _net_params(net: torch.nn.Module) -> dict[str, np.ndarray]:
    return {k: v.detach().numpy().copy() for k, v in net.named_parameters()}


def _blend(a: dict, b: dict, w: float) -> dict:
    return {k: w * a[k] + (1 - w) * b[k] for k in a}


def _params_close(got: dict, want: dict) -> bool:
    return got.keys() == want.keys() and all(
        got[k].shape == want[k].shape and np.allclose(got[k], want[k], rtol=1e-5, atol=1e-6)
        for k in want
    )


@exercise("soft_update", "02_dqn", "2.5", "Soft target update", soft_update)
def check_soft_update(fn: Any) -> None:
    """Check ``soft_update(target, online, tau) -> None``: φ_t ← τφ + (1 − τ)φ_t in place."""
    c = Check("soft_update", fn)
    taus = [0.005, 0.9, round(float(c.rng.uniform(0.2, 0.5)), 2), 1.0]
    seeds = [int(s) for s in c.rng.integers(2**31, size=2 * len(taus))]
    pairs = [
        (CheckMLP(seed=seeds[2 * i]), CheckMLP(seed=seeds[2 * i + 1]), tau)
        for i, tau in enumerate(taus)
    ]
    results = c.call_many(
        [((t, o, tau), {}) for t, o, tau in pairs],
        lambda i: {"target": pairs[i][0], "online": pairs[i][1], "tau": pairs[i][2]},
    )
    for (target, online, tau), res in zip(pairs, results, strict=True):
        c.n_cases += 1
        inputs = {"target": target, "online": online, "tau": tau}
        phi_t, phi = _net_params(target), _net_params(online)
        want = _blend(phi, phi_t, tau)  # eq. 4.4: φ_t ← τφ + (1 − τ)φ_t
        t_after, o_after = res.args[0], res.args[1]
        if not isinstance(t_after, ModuleValue) or not isinstance(o_after, ModuleValue):
            c.fail("replaced the target or online module by something else", inputs=inputs)
        if not same(to_plain(online), o_after):
            if _params_close(o_after.params, _blend(phi_t, phi, tau)):
                c.fail(
                    "updated the online network instead of the target (arguments swapped?)",
                    inputs=inputs,
                    expected="online unchanged; target ← τ·online + (1 − τ)·target",
                    hint="eq. 4.4: only the target φ_t moves towards the online φ.",
                )
            c.unchanged(
                online,
                o_after,
                "online",
                inputs,
                hint="eq. 4.4: only the target φ_t moves towards the online φ; the online "
                "network must only be read.",
            )
        got = t_after.params
        if _params_close(got, phi_t):
            returned = res.value
            copy_note = ""
            if isinstance(returned, ModuleValue) and _params_close(returned.params, want):
                copy_note = " (it returned an updated copy instead)"
            c.fail(
                "did not change the target network in place" + copy_note,
                inputs=inputs,
                expected=f"target parameters ← τ·φ + (1 − τ)·φ_t with τ = {tau}",
                got="target parameters unchanged",
                hint=Hint(
                    "assigning to a name only rebinds it: eq. 4.4 must change the target "
                    "network's own parameter tensors, in place and without autograd.",
                    fix="with torch.no_grad():\n"
                    "    for p_t, p in zip(target.parameters(), online.parameters()):\n"
                    "        p_t.copy_(tau * p + (1 - tau) * p_t)",
                ),
            )
        if not _params_close(got, want):
            variants = [
                (
                    "τ is on the wrong side: φ_t ← (1 − τ)φ + τφ_t",
                    _blend(phi_t, phi, tau),
                    "eq. 4.4: φ_t ← τ·φ + (1 − τ)·φ_t — τ weighs the ONLINE parameters (τ small "
                    "means the target moves slowly).",
                ),
                (
                    "copies the online parameters, ignoring τ",
                    phi,
                    "eq. 4.4 blends: φ_t ← τ·φ + (1 − τ)·φ_t (a full copy only when τ = 1).",
                ),
                (
                    "adds τ·φ without the (1 − τ) factor on φ_t",
                    {k: phi_t[k] + tau * phi[k] for k in phi},
                    "eq. 4.4: φ_t ← τ·φ + (1 − τ)·φ_t.",
                ),
                (
                    "sets the target to τ·φ, dropping (1 − τ)·φ_t",
                    {k: tau * phi[k] for k in phi},
                    "eq. 4.4: φ_t ← τ·φ + (1 − τ)·φ_t.",
                ),
            ]
            for symptom, value, hint in variants:
                if _params_close(got, value):
                    c.fail(
                        symptom,
                        inputs=inputs,
                        hint=hint,
                        expected=f"first weight row {fmt(want['body.0.weight'][0])}",
                        got=f"first weight row {fmt(got['body.0.weight'][0])}",
                    )
            stale = [
                k
                for k in want
                if np.array_equal(got[k], phi_t[k]) and not np.array_equal(want[k], phi_t[k])
            ]
            bad = next(k for k in want if not np.allclose(got[k], want[k], rtol=1e-5, atol=1e-6))
            c.fail(
                f"updated only some parameters: {', '.join(stale)} unchanged"
                if stale
                else f"target parameter {bad} has the wrong values",
                inputs=inputs,
                expected=f"{bad} = {fmt(want[bad])}",
                got=f"{fmt(got[bad])}",
                hint=Hint(
                    "eq. 4.4 moves every parameter of the target, each weight and each bias: "
                    "φ_t ← τ·φ + (1 − τ)·φ_t.",
                    fix="for p_t, p in zip(target.parameters(), online.parameters()):\n"
                    "    p_t.copy_(tau * p + (1 - tau) * p_t)",
                ),
            )
        if not all(t_after.is_leaf.values()):
            c.fail(
                "the target parameters now carry autograd history (they are not leaf tensors)",
                inputs=inputs,
                hint=Hint(
                    "the target's parameters are not trained by gradients: change their "
                    "values without recording autograd history.",
                    fix="with torch.no_grad():\n    p_t.copy_(tau * p + (1 - tau) * p_t)",
                ),
            )
    c.passed()


# --------------------------------------------------------------------------- 2.5 dqn_learn_step

_STEPS_HINT = (
    "steps 5–7 in this order: targets y (eq. 4.2) under torch.no_grad() from the TARGET "
    "critic; the loss L (eq. 4.3) from the critic; optimizer.zero_grad(), loss.backward(), "
    "optimizer.step() once; then the soft update of the target critic (eq. 4.4)."
)
_WARM_STEPS = 3  # the optimizer has stepped this often before the call, as in an agent


def _learn_case(rng: np.random.Generator) -> dict[str, Any]:
    """Critic, target critic, a warm Adam with a stale gradient left in .grad, a mini-batch."""
    from rlcourse.buffers import ReplayBatch
    from rlcourse.checks.nets import CheckQNet

    seeds = [int(s) for s in rng.integers(2**31, size=3)]
    q_net, target_net = CheckQNet(seed=seeds[0]), CheckQNet(seed=seeds[1])
    optimizer = torch.optim.Adam(q_net.parameters(), lr=0.02)
    gen = torch.Generator().manual_seed(seeds[2])
    x = torch.randn(8, 3, generator=gen)
    for _ in range(_WARM_STEPS):  # earlier learning steps: Adam's moments are not zero
        optimizer.zero_grad()
        (q_net(x) ** 2).mean().backward()
        optimizer.step()
    for p in q_net.parameters():  # what the last step left behind
        p.grad = torch.randn(p.shape, generator=gen)
    b = 5
    batch = ReplayBatch(
        obs=_t(rng.normal(size=(b, 3))),
        actions=torch.as_tensor(rng.integers(0, 2, size=b), dtype=torch.int64),
        rewards=_t(rng.normal(size=b).round(2)),
        next_obs=_t(rng.normal(size=(b, 3))),
        terminated=_t((rng.random(b) < 0.3).astype(np.float32)),
    )
    gamma = round(float(rng.uniform(0.8, 0.99)), 2)
    tau = round(float(rng.uniform(0.2, 0.5)), 2)
    return {
        "q_network": q_net,
        "target_network": target_net,
        "optimizer": optimizer,
        "batch": batch,
        "gamma": gamma,
        "tau": tau,
    }


def _copied(case: dict[str, Any]) -> dict[str, Any]:
    import pickle

    return pickle.loads(pickle.dumps(case))  # one pickle: the optimizer keeps its parameters


def _learn_variant(case: dict[str, Any], **mistake: Any) -> tuple:
    """Steps 5–7 on a copy of ``case``, the right way or with one ``mistake``; returns
    (critic params, target params, optimizer steps, returned loss)."""
    k = _copied(case)
    q, t, opt, batch = k["q_network"], k["target_network"], k["optimizer"], k["batch"]
    gamma, tau = k["gamma"], k["tau"]
    soft = mistake.get("soft", "after")
    if soft == "before":
        soft_update(t, q, tau)
    source = q if mistake.get("targets_from") == "online" else t
    with torch.set_grad_enabled(bool(mistake.get("target_grad"))):
        y = dqn_targets(batch.rewards, source(batch.next_obs), batch.terminated, gamma)
    loss = dqn_loss(q(batch.obs), batch.actions, y)
    if mistake.get("zero_grad", "before") == "before":
        opt.zero_grad()
    loss.backward()
    if mistake.get("zero_grad") == "after":
        opt.zero_grad()
    for _ in range(mistake.get("steps", 1)):
        opt.step()
    if soft == "after":
        soft_update(t, q, tau)
    elif soft == "swapped":
        soft_update(q, t, tau)
    elif soft == "copy":
        soft_update(t, q, 1.0)
    value = loss.item()
    if mistake.get("loss_after"):
        with torch.no_grad():
            value = dqn_loss(q(batch.obs), batch.actions, y).item()
    steps = [int(opt.state[p]["step"]) if p in opt.state else 0 for p in q.parameters()]
    has_grad = [p.grad is not None for p in q.parameters()]
    return _net_params(q), _net_params(t), steps, value, has_grad


class Shown:
    """An input shown by a description (the optimizer: what it is, not its tensors)."""

    def __init__(self, text: str) -> None:
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _learn_inputs(case: dict[str, Any]) -> dict[str, Any]:
    """The inputs block of a message: the batch by field, the optimizer described."""
    batch = case["batch"]
    return {
        "q_network": case["q_network"],
        "target_network": case["target_network"],
        "optimizer": Shown(
            f"Adam(q_network.parameters(), lr=0.02) that has taken {_WARM_STEPS} steps; the "
            "last one left a gradient in .grad"
        ),
        **{f"batch.{k}": getattr(batch, k) for k in batch._fields},
        "gamma": case["gamma"],
        "tau": case["tau"],
    }


_LEARN_MISTAKES: list[tuple[dict[str, Any], str, str | Hint]] = [
    (
        {"zero_grad": None},
        "never calls optimizer.zero_grad(): the new gradient was added to the one left over "
        "from the previous learning step",
        Hint(
            "loss.backward() ADDS to .grad; step 6 is one gradient step on this mini-batch's "
            "loss (eq. 4.3) only, so clear the old gradient first.",
            fix="optimizer.zero_grad()\nloss.backward()\noptimizer.step()",
        ),
    ),
    (
        {"zero_grad": "after"},
        "calls optimizer.zero_grad() between loss.backward() and optimizer.step(): the step "
        "had no gradient to follow",
        Hint(
            "zero_grad() clears what backward() just computed; step 6 is zero_grad(), "
            "backward(), step(), in that order.",
            fix="optimizer.zero_grad()\nloss.backward()\noptimizer.step()",
        ),
    ),
    (
        {"steps": 0},
        "never calls optimizer.step(): the gradient was computed but the critic did not move",
        "loss.backward() only computes ∂L/∂φ; optimizer.step() is what changes φ (step 6).",
    ),
    (
        {"steps": 2},
        "calls optimizer.step() twice: the critic took two steps on one mini-batch",
        "step 6 is ONE gradient step per learning step (the agent calls your function once "
        "per learning step).",
    ),
    (
        {"soft": "before"},
        "does the soft update before the gradient step: the target critic moved towards the "
        "critic as it was, not as it is after the step",
        "step 7 (eq. 4.4: φ_t ← τ·φ + (1 − τ)·φ_t) uses the critic's NEW parameters: call the "
        "soft update after optimizer.step().",
    ),
    (
        {"soft": None},
        "never updates the target critic: its parameters did not change",
        "step 7 ends the learning step: the soft update of eq. 4.4 (your soft_update) after "
        "the gradient step.",
    ),
    (
        {"soft": "swapped"},
        "moved the critic towards the target critic: the soft update's arguments are swapped",
        "eq. 4.4 changes the TARGET: soft_update(target_network, q_network, tau).",
    ),
    (
        {"soft": "copy"},
        "copies the critic into the target critic, ignoring τ",
        "eq. 4.4 blends with the smoothing factor τ passed in: φ_t ← τ·φ + (1 − τ)·φ_t.",
    ),
    (
        {"targets_from": "online"},
        "computes the targets with the critic q_network instead of the target critic",
        "eq. 4.2 takes max_a' Q_t(S', a'; φ_t) from the TARGET critic: that is what keeps the "
        "targets from moving with every step of the critic.",
    ),
    (
        {"targets_from": "online", "target_grad": True},
        "computes the targets with the critic q_network, and with autograd on: the gradient "
        "also flowed through the targets",
        "eq. 4.2 takes max_a' Q_t(S', a'; φ_t) from the TARGET critic, and the targets are "
        "constants: compute them under torch.no_grad().",
    ),
    (
        {"loss_after": True},
        "returns the loss recomputed after the step, not the loss the step was taken on",
        "return L of eq. 4.3 as computed for the gradient step: loss.item() of that tensor.",
    ),
]


@exercise("dqn_learn_step", "02_dqn", "2.6", "DQN learning step", dqn_learn_step)
def check_dqn_learn_step(fn: Any) -> None:
    """Check ``dqn_learn_step(q_network, target_network, optimizer, batch, gamma, tau) ->
    float``: steps 5–7 (eq. 4.2, 4.3, one optimizer step, eq. 4.4) on one mini-batch."""
    c = Check("dqn_learn_step", fn)
    cases = [_learn_case(c.rng) for _ in range(2)]
    names = ("q_network", "target_network", "optimizer", "batch", "gamma", "tau")
    results = c.call_many(
        [(tuple(case[n] for n in names), {}, {"record_grads": True}) for case in cases],
        lambda i: _learn_inputs(cases[i]),
    )
    for case, res in zip(cases, results, strict=True):
        c.n_cases += 1
        _check_learn_result(c, case, res)
    c.passed()


def _check_learn_result(c: Check, case: dict, res: CallResult) -> None:
    from rlcourse.checks.values import OptimizerValue

    q_ref, t_ref, steps_ref, loss_ref, _ = _learn_variant(case)
    inputs = _learn_inputs(case)
    value = res.value
    if value is None:
        c.fail(
            "returns None: the learning step must return the loss",
            inputs=inputs,
            expected=f"the loss L of eq. 4.3 as a float ≈ {fmt(loss_ref)}",
            hint="end with `return loss.item()` (the agent logs it, one number per step).",
        )
    if isinstance(value, TensorValue):
        c.fail(
            "returns a tensor, not a float",
            inputs=inputs,
            expected=f"a float ≈ {fmt(loss_ref)}",
            got=value,
            hint="the agent keeps one number per step: return loss.item(), which also lets "
            "the tensor's autograd graph be freed.",
        )
    loss = c.number(value, inputs, expected=loss_ref)
    q_after, t_after, opt_after = res.args[0], res.args[1], res.args[2]
    if not isinstance(q_after, ModuleValue) or not isinstance(t_after, ModuleValue):
        c.fail("replaced q_network or target_network by something else", inputs=inputs)
    if not isinstance(opt_after, OptimizerValue):
        c.fail("replaced the optimizer by something else", inputs=inputs)
    grads = res.grads or {}  # "0.NAME": q_network's parameter NAME, "1.NAME": target_network's
    grads_on_target = [
        k.split(".", 1)[1] for k, g in grads.items() if k.startswith("1.") and g is not None
    ]
    if grads_on_target:
        c.fail(
            "a gradient reached the target critic (its parameters have a .grad): the targets "
            "were computed with autograd on",
            inputs=inputs,
            got=f".grad of target_network.{grads_on_target[0]} is not None",
            hint=Hint(
                "the targets y of eq. 4.2 are constants for the loss of eq. 4.3: compute "
                "them under torch.no_grad(), so no graph leads back to φ_t.",
                fix="with torch.no_grad():\n"
                "    next_q = target_network(batch.next_obs)\n"
                "    targets = dqn_targets(batch.rewards, next_q, batch.terminated, gamma)",
            ),
        )
    steps = list(opt_after.steps().values())  # in the order of q_network.parameters()
    has_grad = [grads.get(f"0.{k}") is not None for k in q_after.params]
    if (
        first_different_param(q_after.params, q_ref) is None
        and first_different_param(t_after.params, t_ref) is None
        and steps == steps_ref
        and np.isclose(loss, loss_ref, rtol=1e-5, atol=1e-6)
    ):
        return  # as the reference: the mistakes below need not be looked for
    for mistake, symptom, hint in _LEARN_MISTAKES:
        q_w, t_w, steps_w, loss_w, has_grad_w = _learn_variant(case, **mistake)
        if (
            first_different_param(q_after.params, q_w) is None
            and first_different_param(t_after.params, t_w) is None
            and steps == steps_w
            and has_grad == has_grad_w
            and np.isclose(loss, loss_w, rtol=1e-5, atol=1e-6)
        ):
            c.fail(symptom, inputs=inputs, hint=hint)
    if steps != steps_ref:
        took = sorted(set(s - _WARM_STEPS for s in steps))
        c.fail(
            f"the optimizer passed in took {', '.join(map(str, took))} step(s) on this "
            "mini-batch, not 1"
            + (" (was a new optimizer made inside the function?)" if took == [0] else ""),
            inputs=inputs,
            expected=f"Adam's step count {steps_ref[0]} (it had taken {_WARM_STEPS} before)",
            got=f"step counts {steps}",
            hint="step 6: use the optimizer you are given, and call optimizer.step() once.",
        )
    target_hint = (
        "eq. 4.4 after the gradient step: φ_t ← τ·φ + (1 − τ)·φ_t with the critic's "
        "new parameters φ and the τ passed in."
    )
    for what, got, want, hint in (
        ("critic", q_after.params, q_ref, _STEPS_HINT),
        ("target critic", t_after.params, t_ref, target_hint),
    ):
        bad = first_different_param(got, want)
        if bad is not None:
            c.fail(
                f"the {what}'s parameters after the step are not the expected ones ({bad})",
                inputs=inputs,
                expected=f"{bad} = {fmt(want[bad])}" if bad in want else None,
                got=f"{fmt(got[bad])}" if bad in got else None,
                hint=hint,
            )
    if not np.isclose(loss, loss_ref, rtol=1e-5, atol=1e-6):
        c.fail(
            wrong_loss(loss, loss_ref),
            inputs=inputs,
            expected=loss_ref,
            got=value,
            hint="return the loss L of eq. 4.3 that the gradient step was taken on, as a float.",
        )


# --------------------------------------------------------------------------- 2.6 a prediction

FLOOR_SETTINGS = {"epsilon": 1.0, "decay_rate": 0.001, "epsilon_min": 0.02}
"""The CartPole preset's ε schedule, which question 2.2 asks about."""


def epsilon_floor_steps(epsilon: float, decay_rate: float, epsilon_min: float) -> int:
    """The number of learning steps n after which eq. 4.5 has brought ε to its floor: the
    smallest n with ε·(1 − r)^n ≤ ε_min (0 when ε starts at or below the floor)."""
    if epsilon <= epsilon_min:
        return 0
    return math.ceil(math.log(epsilon_min / epsilon) / math.log(1.0 - decay_rate))


def _predict_epsilon_floor() -> int:
    return epsilon_floor_steps(**FLOOR_SETTINGS)


@exercise(
    "predict_epsilon_floor",
    "02_dqn",
    "2.2",
    "Prediction: when ε reaches its floor",
    _predict_epsilon_floor,
)
def check_predict_epsilon_floor(fn: Any) -> None:
    """Check the predicted number of learning steps until ε reaches ε_min (CartPole preset)."""
    from rlcourse.checks.questions import expect_number

    c = Check("predict_epsilon_floor", fn)
    expect_number(
        c,
        _predict_epsilon_floor(),
        atol=1,
        hint="eq. 4.5 MULTIPLIES ε by (1 − r) at every learning step, so after n steps "
        "ε = ε₀·(1 − r)ⁿ (until the floor). Dividing (ε₀ − ε_min) by r would treat the decay "
        "as a subtraction. Solve ε₀·(1 − r)ⁿ ≤ ε_min for the smallest whole n: take "
        "logarithms (math.log) and round up.",
        unit=" learning steps",
    )
