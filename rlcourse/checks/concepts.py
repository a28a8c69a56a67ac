"""Checks for notebook 01_concepts: policy, rewards, ε-greedy, tabular TD updates, and the
notebook's two checked predictions (how often ε-greedy picks the greedy action; which path the
greedy Q-learning and SARSA agents take on CliffWalking)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rlcourse.agents.tabular import q_learning_update, sarsa_update
from rlcourse.checks.feedback import (
    Check,
    Hint,
    Variant,
    describe_type,
    fmt,
    same,
    scalar_cases,
    to_plain,
)
from rlcourse.checks.questions import expect_choice, expect_number
from rlcourse.checks.registry import exercise
from rlcourse.checks.values import GeneratorValue, TensorValue
from rlcourse.envs.vacuum_model import vacuum_policy
from rlcourse.exploration import epsilon_greedy
from rlcourse.rewards import quadratic_reward, shaped_reward

__all__ = [
    "check_vacuum_policy",
    "check_quadratic_reward",
    "check_shaped_reward",
    "check_epsilon_greedy",
    "check_q_learning_update",
    "check_sarsa_update",
    "check_predict_greedy_frequency",
    "check_predict_cliff_paths",
]

# Statistical tests accept a frequency within Z_TOL binomial standard deviations of its
# probability: P(|Z| > 6) ≈ 2e-9 per frequency, so a correct solution fails with probability
# below 1e-8 per check, while the wrong variants tested are ≥ 10 standard deviations away.
Z_TOL = 6.0


def _rng_state(res_args: Any, index: int) -> Any:
    if len(res_args) > index and isinstance(res_args[index], GeneratorValue):
        return res_args[index]
    return None


def _freq_ok(count: int, n: int, p: float) -> bool:
    sd = math.sqrt(max(p * (1.0 - p), 1e-12) / n)
    return abs(count / n - p) <= Z_TOL * sd + 1e-12


# --------------------------------------------------------------------------- 1.1 vacuum policy


def _vacuum_parse(c: Check, value: Any, inputs: dict) -> tuple[str, float]:
    if not isinstance(value, tuple | list) or len(value) != 2:
        c.fail(
            f"returned {describe_type(value)}, expected a pair (action, angle)",
            inputs=inputs,
            got=value,
            hint="return ('forward', 0.0) or ('rotate', angle).",
        )
    label, angle = value
    if isinstance(label, np.str_):
        label = str(label)
    if not isinstance(label, str) or label not in ("forward", "rotate"):
        c.fail(
            f"returned the action {fmt(label)}, expected 'forward' or 'rotate'",
            inputs=inputs,
            got=value,
            hint="the first item is the string 'forward' or 'rotate' (lower case).",
        )
    x = c.number(angle, inputs)
    return label, x


@exercise(
    "vacuum_policy", "01_concepts", "1.1", "The robot vacuum's stochastic policy", vacuum_policy
)
def check_vacuum_policy(fn: Any) -> None:
    """Check ``vacuum_policy(rng, p_forward, max_turn) -> (str, float)`` statistically."""
    c = Check("vacuum_policy", fn)
    max_turn = round(float(c.rng.uniform(0.4, 0.8)), 2)  # not 1: ignoring max_turn shows
    p_mix = round(float(c.rng.uniform(0.6, 0.8)), 2)
    seeds = [int(s) for s in c.rng.integers(2**31, size=4)]
    groups = [("always", 1.0, 40), ("never", 0.0, 1500), ("mix", p_mix, 3000)]
    calls, owner = [], []
    for (tag, p, n), seed in zip(groups, seeds, strict=False):
        g = np.random.default_rng(seed)
        for i in range(n):
            calls.append(((g, p, max_turn), {}, {"record_args": i == n - 1}))
            owner.append((tag, p, seed))
    twins = [np.random.default_rng(seeds[3]), np.random.default_rng(seeds[3])]
    for k, g in enumerate(twins):
        for i in range(150):
            calls.append(((g, 0.5, max_turn), {}, {"record_args": i == 149}))
            owner.append((f"twin{k}", 0.5, seeds[3]))

    def inputs(i: int) -> dict:
        _, p, seed = owner[i]
        return {"rng": f"np.random.default_rng({seed})", "p_forward": p, "max_turn": max_turn}

    n_probe = 5  # a short first batch, so broken (or very chatty) code fails fast
    results = c.call_many(calls[:n_probe], inputs)
    for i, r in enumerate(results):
        _vacuum_parse(c, r.value, inputs(i))
    results += c.call_many(calls[n_probe:], lambda i: inputs(i + n_probe))
    parsed = [_vacuum_parse(c, r.value, inputs(i)) for i, r in enumerate(results)]
    by_tag: dict[str, list[int]] = {}
    for i, (tag, _, _) in enumerate(owner):
        by_tag.setdefault(tag, []).append(i)
    hint = Hint(
        "lecture 4.1.4: one uniform draw from rng decides; the robot moves forward with "
        "probability p_forward, so a draw below p_forward means forward.",
        fix='if rng.random() < p_forward:\n    return ("forward", 0.0)',
    )

    for i in by_tag["always"]:
        label, angle = parsed[i]
        if label != "forward":
            c.fail(
                "chose 'rotate' although p_forward = 1.0",
                inputs=inputs(i),
                expected="('forward', 0.0) every time",
                got=results[i].value,
                hint=hint + " Is the comparison the wrong way round?",
            )
        if angle != 0.0:
            c.fail(
                f"a forward move has angle {fmt(angle)}, expected 0.0",
                inputs=inputs(i),
                expected=("forward", 0.0),
                got=results[i].value,
                hint="draw the angle only when rotating; moving forward returns ('forward', 0.0).",
            )
    angles = []
    for i in by_tag["never"]:
        label, angle = parsed[i]
        if label != "rotate":
            c.fail(
                "chose 'forward' although p_forward = 0.0",
                inputs=inputs(i),
                expected="('rotate', angle) every time",
                got=results[i].value,
                hint=hint,
            )
        angles.append(angle)
    for i in by_tag["mix"] + by_tag["twin0"]:
        label, angle = parsed[i]
        if label == "forward" and angle != 0.0:
            c.fail(
                f"a forward move has angle {fmt(angle)}, expected 0.0",
                inputs=inputs(i),
                expected=("forward", 0.0),
                got=results[i].value,
            )
        if label == "rotate":
            angles.append(angle)
    angles_arr = np.asarray(angles)
    _check_uniform_angles(c, angles_arr, max_turn, inputs(by_tag["never"][0]))

    last = by_tag["never"][-1]
    state = _rng_state(results[last].args, 0)
    if state is None or same(state, to_plain(np.random.default_rng(seeds[1]))):
        c.fail(
            "does not draw from the rng argument",
            inputs=inputs(last),
            note="after 1500 calls the generator passed in was still in its initial state.",
            hint="use the generator you are given (rng.random(), rng.uniform(...)), not "
            "np.random.* or the random module: then a seed reproduces the run.",
        )
    seq0 = [parsed[i] for i in by_tag["twin0"]]
    seq1 = [parsed[i] for i in by_tag["twin1"]]
    if seq0 != seq1:
        c.fail(
            "is not reproducible: two generators with the same seed gave different actions",
            inputs=inputs(by_tag["twin0"][0]),
            note=f"first calls: {seq0[:3]} vs {seq1[:3]}",
            hint="draw every random number from rng, never from np.random or random.",
        )
    mix = by_tag["mix"]
    n_forward = sum(parsed[i][0] == "forward" for i in mix)
    if not _freq_ok(n_forward, len(mix), p_mix):
        reversed_ = _freq_ok(n_forward, len(mix), 1.0 - p_mix)
        c.fail(
            "chooses forward with probability 1 − p_forward"
            if reversed_
            else "moves forward at the wrong rate",
            inputs=inputs(mix[0]),
            expected=f"'forward' in about {p_mix:.0%} of {len(mix)} calls",
            got=f"'forward' in {n_forward / len(mix):.1%} of them",
            hint=hint,
        )
    c.n_cases = len(results)
    c.passed(f"{len(results)} seeded draws behave like the policy")


def _check_uniform_angles(c: Check, angles: np.ndarray, m: float, inputs: dict) -> None:
    outside = np.abs(angles) > m * (1 + 1e-9)
    if outside.any():
        c.fail(
            f"rotation angle {fmt(float(angles[outside][0]))} is outside [−max_turn, max_turn]",
            inputs=inputs,
            expected=f"an angle in [{-m}, {m}]",
            hint=Hint(
                "the angle is in radians, uniform on [−max_turn, max_turn], drawn from the "
                "rng you are given.",
                fix="angle = rng.uniform(-max_turn, max_turn)",
            ),
        )
    x = np.sort(angles)
    n = x.size
    cdf = (x + m) / (2 * m)  # uniform on [-m, m]
    ks = max(np.max(np.arange(1, n + 1) / n - cdf), np.max(cdf - np.arange(n) / n))
    # Kolmogorov bound: P(D > sqrt(ln(2/α) / 2n)) ≤ α; α = 1e-9.
    if ks > math.sqrt(math.log(2 / 1e-9) / (2 * n)):
        if np.all(angles >= 0):
            symptom = "rotation angles are never negative: they must cover [−max_turn, max_turn]"
        elif np.max(np.abs(angles)) < 0.75 * m:
            symptom = "rotation angles only cover part of [−max_turn, max_turn]"
        else:
            symptom = "rotation angles are not uniform on [−max_turn, max_turn]"
        c.fail(
            symptom,
            inputs=inputs,
            expected=f"uniform on [{-m}, {m}]: mean ≈ 0, std ≈ {m / math.sqrt(3):.3f}",
            got=f"{n} angles with mean {angles.mean():.3f}, std {angles.std():.3f}, "
            f"range [{angles.min():.3f}, {angles.max():.3f}]",
            hint=Hint(
                "the angle is uniform on the whole interval [−max_turn, max_turn]: both "
                "signs, every size equally likely.",
                fix="angle = rng.uniform(-max_turn, max_turn)",
            ),
        )


# --------------------------------------------------------------------------- 1.2, 1.3 rewards

_QR_NAMES = ("error", "action", "q", "r")
_QR_HINT = "QR reward: r = −(q·e² + r·u²); both terms are squared costs, so the reward is ≤ 0."


def _qr_variants(e: float, u: float, q: float, r: float) -> list[Variant]:
    return [
        Variant("has the wrong sign: a reward made of costs must be ≤ 0", q * e**2 + r * u**2),
        Variant(
            "uses u instead of u² (the effort term)",
            -(q * e**2 + r * u),
            "square the action: with a negative u, r·u would reward effort.",
        ),
        Variant(
            "uses e instead of e² (the error term)",
            -(q * e + r * u**2),
            "square the error: a negative e would otherwise raise the reward.",
        ),
        Variant("uses e and u instead of e² and u²", -(q * e + r * u)),
        Variant(
            "swaps the weights q and r",
            -(r * e**2 + q * u**2),
            "q weighs the squared error, r the squared effort.",
        ),
        Variant(
            "squares the weighted sum instead of adding squared terms", -((q * e + r * u) ** 2)
        ),
        Variant("uses |e| and |u| instead of e² and u²", -(q * abs(e) + r * abs(u))),
        Variant("subtracts the effort term's sign wrongly: −q·e² + r·u²", -q * e**2 + r * u**2),
        Variant("takes a square root of the cost", -math.sqrt(q * e**2 + r * u**2)),
        Variant(
            "squares the weights too: (q·e)² + (r·u)² instead of q·e² + r·u²",
            -((q * e) ** 2 + (r * u) ** 2),
            "only e and u are squared: r = −(q·e² + r·u²).",
        ),
    ]


def _qr_cases(c: Check) -> list[tuple[tuple, dict]]:
    rng = c.rng
    e1, e2 = -round(float(rng.uniform(0.5, 2.0)), 2), round(float(rng.uniform(0.3, 1.5)), 2)
    u1, u2 = -round(float(rng.uniform(0.4, 2.0)), 2), round(float(rng.uniform(0.5, 2.5)), 2)
    q1, r1 = round(float(rng.uniform(0.6, 2.0)), 2), round(float(rng.uniform(0.05, 0.4)), 2)
    q2, r2 = round(float(rng.uniform(0.1, 0.5)), 2), round(float(rng.uniform(1.0, 3.0)), 2)
    return [
        ((e1, u1, q1, r1), {}),
        ((e2, u2, q2, r2), {}),
        ((0.0, 0.0, q1, r1), {}),
        ((np.float64(e2), np.float64(u1), np.float64(q1), np.float64(r2)), {}),
        ((e1, 0.0, q2, r1), {}),
        ((0.0, u2, q1, r2), {}),
    ]


@exercise("quadratic_reward", "01_concepts", "1.2", "Quadratic-regulator reward", quadratic_reward)
def check_quadratic_reward(fn: Any) -> None:
    """Check ``quadratic_reward(error, action, q, r) -> float``."""
    c = Check("quadratic_reward", fn)
    scalar_cases(c, _QR_NAMES, quadratic_reward, _qr_cases(c), _qr_variants, _QR_HINT)
    c.passed()


def _shaped_variants(
    e: float, u: float, violated: bool, q: float, r: float, penalty: float
) -> list[Variant]:
    base = quadratic_reward(e, u, q, r)
    v = [
        Variant(
            "adds the penalty instead of subtracting it",
            base + penalty * violated,
            "a violated constraint must lower the reward: subtract penalty.",
        ),
        Variant(
            "applies the penalty when the constraint is NOT violated",
            base - penalty * (not violated),
        ),
        Variant("applies the penalty whether or not the constraint is violated", base - penalty),
        Variant(
            "never applies the penalty",
            base,
            "when violated is True, subtract penalty from the QR reward.",
        ),
        Variant(
            "multiplies the QR reward by the penalty instead of subtracting it",
            base * penalty if violated else base,
        ),
    ]
    v += [
        Variant(w.symptom, w.value - penalty * violated, w.hint) for w in _qr_variants(e, u, q, r)
    ]
    return v


@exercise(
    "shaped_reward", "01_concepts", "1.3", "QR reward with a constraint penalty", shaped_reward
)
def check_shaped_reward(fn: Any) -> None:
    """Check ``shaped_reward(error, action, violated, q, r, penalty) -> float``."""
    c = Check("shaped_reward", fn)
    penalty = round(float(c.rng.uniform(2.0, 10.0)), 1)
    cases = []
    for k, ((e, u, q, r), _) in enumerate(_qr_cases(c)[:4]):
        cases.append(((e, u, k % 2 == 0, q, r, penalty), {}))
        cases.append(((e, u, k % 2 == 1, q, r, penalty), {}))
    names = ("error", "action", "violated", "q", "r", "penalty")
    hint = "r = −(q·e² + r·u²) − penalty when violated, else −(q·e² + r·u²)."
    scalar_cases(c, names, shaped_reward, cases, _shaped_variants, hint)
    c.passed()


# --------------------------------------------------------------------------- 1.4 ε-greedy


def _as_index(c: Check, value: Any, n: int, inputs: dict) -> int:
    if isinstance(value, TensorValue):
        arr = value.array
    elif isinstance(value, np.ndarray):
        arr = value
    else:
        arr = None
    if arr is not None:
        if arr.size != 1 or arr.dtype.kind not in "iu":
            c.fail(
                f"returned {describe_type(value)}, expected one action index (an int)",
                inputs=inputs,
                got=value,
                hint=Hint(
                    "eq. 4.1 returns one action A: a single int index, not an array.",
                    fix="return int(np.argmax(q_values))  # or int(rng.integers(len(q_values)))",
                ),
            )
        value = int(arr.reshape(-1)[0])
    if isinstance(value, bool | np.bool_) or not isinstance(value, int | np.integer):
        extra = ""
        if isinstance(value, float | np.floating):
            extra = " — return the action index, not its Q-value or a float"
        c.fail(
            f"returned {describe_type(value)}, expected an action index (an int){extra}",
            inputs=inputs,
            got=value,
            hint="eq. 4.1 returns an action A: an index into q_values.",
        )
    if not 0 <= int(value) < n:
        c.fail(
            f"returned action {int(value)}, outside 0..{n - 1}",
            inputs=inputs,
            got=value,
            hint=Hint(
                "an action is an index 0 … n_actions − 1 into q_values.",
                fix="a random action: int(rng.integers(len(q_values)))",
            ),
        )
    return int(value)


def _distinct_q(rng: np.random.Generator, n: int) -> np.ndarray:
    q = np.round(rng.uniform(-3.0, 3.0, size=n), 2)
    while len(set(q.tolist())) < n:
        q = np.round(rng.uniform(-3.0, 3.0, size=n), 2)
    return q


@exercise("epsilon_greedy", "01_concepts", "1.4", "ε-greedy action selection", epsilon_greedy)
def check_epsilon_greedy(fn: Any) -> None:
    """Check ``epsilon_greedy(q_values, epsilon, rng) -> int``: greedy, ties, rates, rng use."""
    c = Check("epsilon_greedy", fn)
    rng = c.rng
    calls: list[tuple] = []
    meta: list[tuple[str, np.ndarray, float, int]] = []
    seeds = [int(s) for s in rng.integers(2**31, size=5)]

    g0 = np.random.default_rng(seeds[0])
    for _ in range(10):  # ε = 0: always the greedy action (q has negatives, so |q| misleads)
        n = int(rng.integers(3, 6))
        q = _distinct_q(rng, n)
        q[int(rng.integers(n))] = -abs(q).max() - 1.0
        calls.append(((q, 0.0, g0), {}))
        meta.append(("greedy", q, 0.0, seeds[0]))
    for _ in range(6):  # ε = 0 with tied best actions: any of them is right
        n = int(rng.integers(4, 6))
        q = _distinct_q(rng, n)
        tied = rng.choice(n, size=int(rng.integers(2, 4)), replace=False)
        q[tied] = q.max() + 0.5
        calls.append(((q, 0.0, g0), {}))
        meta.append(("ties", q, 0.0, seeds[0]))

    def batch(tag: str, q: np.ndarray, eps: float, seed: int, n_calls: int) -> None:
        g = np.random.default_rng(seed)
        for i in range(n_calls):
            calls.append(((q, eps, g), {}, {"record_args": i == n_calls - 1}))
            meta.append((tag, q, eps, seed))

    q_uniform = _distinct_q(rng, 4)
    batch("uniform", q_uniform, 1.0, seeds[1], 1500)
    eps_mid = round(float(rng.uniform(0.2, 0.4)), 2)
    q_mid = _distinct_q(rng, 4)
    batch("mid", q_mid, eps_mid, seeds[2], 3000)
    q_twin = _distinct_q(rng, 3)
    batch("twin0", q_twin, 0.5, seeds[3], 100)
    batch("twin1", q_twin, 0.5, seeds[3], 100)

    def inputs(i: int) -> dict:
        _, q, eps, seed = meta[i]
        return {"q_values": q, "epsilon": eps, "rng": f"np.random.default_rng({seed})"}

    n_probe = 4  # a few ε = 0 cases first, so broken (or very chatty) code fails fast
    results = c.call_many(calls[:n_probe], inputs)
    for i, r in enumerate(results):
        _as_index(c, r.value, len(meta[i][1]), inputs(i))
    results += c.call_many(calls[n_probe:], lambda i: inputs(i + n_probe))
    actions = [_as_index(c, r.value, len(meta[i][1]), inputs(i)) for i, r in enumerate(results)]
    tags = [m[0] for m in meta]
    hint = Hint(
        "eq. 4.1: one uniform draw n decides: explore (a uniformly random action) when "
        "n < ε, else exploit (the action with the largest Q).",
        fix="if rng.random() < epsilon:\n    return int(rng.integers(len(q_values)))\n"
        "return int(np.argmax(q_values))",
    )

    greedy_cases = [i for i, m in enumerate(meta) if m[0] in ("greedy", "ties")]
    for i in greedy_cases:
        if results[i].args and not same(to_plain(meta[i][1]), results[i].args[0]):
            c.unchanged(meta[i][1], results[i].args[0], "q_values", inputs(i))
    wrong = [
        i
        for i in greedy_cases
        if actions[i] not in np.flatnonzero(meta[i][1] == meta[i][1].max()).tolist()
    ]
    if wrong:
        i = wrong[0]
        q = meta[i][1]
        best = sorted(np.flatnonzero(q == q.max()).tolist())
        symptom = "with ε = 0 did not choose the greedy action"
        if len(wrong) >= 3 and len({actions[j] for j in wrong}) > 1:
            symptom = (
                f"with ε = 0 did not choose the greedy action in {len(wrong)} of "
                f"{len(greedy_cases)} calls — does it explore when it should not (n < ε reversed?)"
            )
        if all(actions[j] == int(np.argmin(meta[j][1])) for j in greedy_cases):
            symptom = "chooses the action with the LOWEST Q-value (argmin instead of argmax)"
        elif all(actions[j] == int(np.argmax(np.abs(meta[j][1]))) for j in greedy_cases[:10]):
            symptom = "chooses the largest |Q| instead of the largest Q"
        c.fail(
            symptom,
            inputs=inputs(i),
            expected=f"action {best[0]}" if len(best) == 1 else f"one of {best}",
            got=actions[i],
            hint=hint + " With ε = 0 it is always greedy.",
            note=f"{len(wrong)} of {len(greedy_cases)} greedy (ε = 0) calls are wrong",
        )

    idx = {t: [i for i, x in enumerate(tags) if x == t] for t in set(tags)}

    def require_rng_use() -> None:
        for tag, seed_i in (("uniform", 1), ("mid", 2)):
            last = idx[tag][-1]
            state = _rng_state(results[last].args, 2)
            if state is None or same(state, to_plain(np.random.default_rng(seeds[seed_i]))):
                c.fail(
                    "does not draw from the rng argument",
                    inputs=inputs(last),
                    note=f"after {len(idx[tag])} calls the generator passed in was untouched.",
                    hint="use the generator you are given (rng.random(), rng.integers(n)), not "
                    "np.random.* or the random module: then a seed reproduces the run.",
                )

    n_u = len(idx["uniform"])
    counts = np.bincount([actions[i] for i in idx["uniform"]], minlength=4)
    if not all(_freq_ok(int(k), n_u, 0.25) for k in counts):
        greedy = int(np.argmax(q_uniform))
        symptom = "with ε = 1 the actions are not uniformly random"
        if counts[greedy] != n_u:
            require_rng_use()  # e.g. a generator seeded inside the function
        if counts[greedy] == n_u:
            symptom = "with ε = 1 always picks the greedy action: it does not explore"
        elif counts[greedy] == 0:
            symptom = "with ε = 1 never picks the greedy action: explore over ALL actions"
        elif counts.min() == 0:
            symptom = f"with ε = 1 never picks action {int(np.argmin(counts))}"
        c.fail(
            symptom,
            inputs=inputs(idx["uniform"][0]),
            expected=f"each of the 4 actions in about 25% of {n_u} calls",
            got=f"frequencies {np.round(counts / n_u, 3).tolist()}",
            hint=Hint(
                "exploring picks each of the n actions with probability 1/n, the greedy "
                "one included.",
                fix="int(rng.integers(len(q_values)))",
            ),
        )
    n_m = len(idx["mid"])
    best = int(np.argmax(q_mid))
    p_best = 1 - eps_mid + eps_mid / 4
    k_best = sum(actions[i] == best for i in idx["mid"])
    if not _freq_ok(k_best, n_m, p_best):
        if k_best != n_m:
            require_rng_use()
        if _freq_ok(k_best, n_m, eps_mid + (1 - eps_mid) / 4):
            symptom = "explores with probability 1 − ε instead of ε (the test n < ε is reversed)"
        elif _freq_ok(k_best, n_m, 1 - eps_mid):
            symptom = "explores only among the non-greedy actions"
        elif k_best == n_m:
            symptom = f"never explores with ε = {eps_mid}"
        else:
            symptom = f"with ε = {eps_mid} picks the greedy action at the wrong rate"
        c.fail(
            symptom,
            inputs=inputs(idx["mid"][0]),
            expected=f"greedy action {best} in about {p_best:.1%} of {n_m} calls "
            f"(1 − ε + ε/{len(q_mid)})",
            got=f"{k_best / n_m:.1%}",
            hint=hint,
        )
    require_rng_use()
    if [actions[i] for i in idx["twin0"]] != [actions[i] for i in idx["twin1"]]:
        c.fail(
            "is not reproducible: two generators with the same seed gave different actions",
            inputs=inputs(idx["twin0"][0]),
            hint="draw every random number from rng, never from np.random or random.",
        )

    c.n_cases = len(results)
    c.passed(f"greedy, tie and {len(results) - 16} seeded random cases pass")


# --------------------------------------------------------------------------- 1.5, 1.6 TD updates


def _q_table(rng: np.random.Generator) -> np.ndarray:
    while True:
        Q = np.round(rng.uniform(-2.0, 2.0, size=(5, 3)), 2)
        if len(set(Q.ravel().tolist())) == Q.size:
            return Q


def _td_cases(rng: np.random.Generator, sarsa: bool) -> list[dict]:
    cases = []
    plan = [(False, False), (True, False), (False, True), (False, False), (True, False)]
    for terminated, self_loop in plan:
        Q = _q_table(rng)
        s = int(rng.integers(5))
        s_next = s if self_loop else int(rng.choice([x for x in range(5) if x != s]))
        greedy_next = int(np.argmax(Q[s_next]))
        a = int(rng.choice([x for x in range(3) if x != greedy_next]))
        a_next = int(rng.choice([x for x in range(3) if x not in (a, greedy_next)]))
        future = 0.0 if terminated else float(Q[s_next, a_next] if sarsa else Q[s_next].max())
        while True:  # the TD error must be clearly non-zero, or a no-op update would pass
            r = round(float(rng.uniform(-2.0, 2.0)), 2)
            alpha = round(float(rng.uniform(0.2, 0.6)), 2)
            gamma = round(float(rng.uniform(0.8, 0.95)), 2)
            if abs(r + gamma * future - Q[s, a]) > 0.25:
                break
        case = {"Q": Q, "s": s, "a": a, "r": r, "s_next": s_next}
        if sarsa:
            case["a_next"] = a_next
        case["terminated"] = terminated
        case["alpha"] = alpha
        case["gamma"] = gamma
        cases.append(case)
    return cases


def _td_variants(case: dict, sarsa: bool) -> list[Variant]:
    Q, s, a, r, s2 = case["Q"], case["s"], case["a"], case["r"], case["s_next"]
    alpha, gamma, done = case["alpha"], case["gamma"], case["terminated"]
    old = Q[s, a]
    a2 = case.get("a_next", a)
    future = Q[s2, a2] if sarsa else Q[s2].max()
    y = r + gamma * (0.0 if done else future)

    def step(target: float) -> float:
        return old + alpha * (target - old)

    v = [
        Variant(
            "bootstraps from a terminal state",
            step(r + gamma * future),
            "a terminal next state has no future value (as in eq. 4.2): the target is r.",
        ),
        Variant(
            "does not bootstrap from a non-terminal next state (terminated is inverted?)",
            step(r + gamma * future * done),
        ),
        Variant(
            "uses ~terminated on a Python bool: ~False is −1 and ~True is −2, not 1 and 0",
            step(r + gamma * future * ~bool(done)),
            "~ is a bitwise NOT on Python ints and bools; write (not terminated) or "
            "(1 - terminated) here (~ works as logical NOT only on numpy/torch bool arrays).",
        ),
    ]
    nd = 0.0 if done else 1.0
    if sarsa:
        v += [
            Variant(
                "uses max_a' Q[s', a'] (Q-learning) where SARSA uses Q[s', a_next]",
                step(r + gamma * nd * Q[s2].max()),
                "SARSA is on-policy: bootstrap from the action a_next the policy takes.",
            ),
            Variant(
                "uses Q[s', a] (the current action) where Q[s', a_next] belongs",
                step(r + gamma * nd * Q[s2, a]),
            ),
            Variant("uses Q[s, a_next] instead of Q[s', a_next]", step(r + gamma * nd * Q[s, a2])),
        ]
    else:
        v += [
            Variant(
                "uses Q[s', a] (the taken action) where max_a' Q[s', a'] belongs",
                step(r + gamma * nd * Q[s2, a]),
                "Q-learning bootstraps from the best next action: max over Q[s_next].",
            ),
            Variant(
                "uses the mean of Q[s'] instead of its max", step(r + gamma * nd * Q[s2].mean())
            ),
            Variant(
                "uses argmax (an action index) where max (a value) belongs",
                step(r + gamma * nd * float(np.argmax(Q[s2]))),
                "the target needs the best next VALUE: np.max(Q[s_next]), not np.argmax.",
            ),
            Variant("uses min instead of max over Q[s']", step(r + gamma * nd * Q[s2].min())),
            Variant(
                "takes the max over the whole table instead of over Q[s']",
                step(r + gamma * nd * Q.max()),
            ),
            Variant("bootstraps from Q[s] instead of Q[s']", step(r + gamma * nd * Q[s].max())),
        ]
    v += [
        Variant(
            "ignores the learning rate α: Q[s, a] is overwritten with the target",
            y,
            "move Q[s, a] a fraction α of the way: Q[s,a] += α·(target − Q[s,a]).",
        ),
        Variant(
            "has the TD error's sign reversed (Q − target instead of target − Q)",
            old + alpha * (old - y),
        ),
        Variant("forgets the discount γ", step(r + nd * future)),
        Variant("drops the old value: Q[s, a] = α·target", alpha * y),
        Variant("adds α·target without subtracting Q[s, a]", old + alpha * y),
    ]
    return v


def _check_td(c: Check, reference: Any, sarsa: bool) -> None:
    names = list(_td_cases(np.random.default_rng(0), sarsa)[0])
    cases = _td_cases(c.rng, sarsa)
    calls = [(tuple(case.values()), {}) for case in cases]
    results = c.call_many(calls, lambda i: cases[i])
    rule = (
        "Q[s,a] + α·(r + γ·Q[s', a_next] − Q[s,a])"
        if sarsa
        else ("Q[s,a] + α·(r + γ·max_a' Q[s', a'] − Q[s,a])")
    )
    for case, res in zip(cases, results, strict=True):
        c.n_cases += 1
        Q0 = case["Q"]
        expected = Q0.copy()
        reference(expected, *list(case.values())[1:])
        s, a = case["s"], case["a"]
        after = res.args[0] if res.args else None
        if not isinstance(after, np.ndarray) or after.shape != Q0.shape:
            c.fail("Q was replaced by something else", inputs=case, got=after)
        if np.array_equal(after, Q0):
            ret = res.value
            returned_new = isinstance(ret, np.ndarray) and np.allclose(ret, expected)
            c.fail(
                "did not change Q in place"
                + (" (it returned an updated copy instead)" if returned_new else ""),
                inputs={k: case[k] for k in names},
                expected=f"Q[{s}, {a}] = {fmt(float(expected[s, a]))}",
                got=f"Q[{s}, {a}] still {fmt(float(Q0[s, a]))}",
                hint=Hint(
                    "the agent reads the table you were given: change its entry (s, a) in "
                    "place; it ignores any return value.",
                    fix=f"Q[s, a] = {rule}",
                ),
            )
        others = np.ones(Q0.shape, bool)
        others[s, a] = False
        changed = others & ~np.isclose(after, Q0, rtol=0, atol=0)
        if changed.any():
            i, j = (int(x) for x in np.argwhere(changed)[0])
            c.fail(
                f"changed Q[{i}, {j}], an entry other than Q[s, a] = Q[{s}, {a}]",
                inputs=case,
                expected=f"only Q[{s}, {a}] changes",
                got=f"Q after the call:\n{fmt(after)}",
                hint="one TD update changes one entry: the visited pair (s, a).",
            )
        c.expect_number(
            float(after[s, a]),
            float(expected[s, a]),
            case,
            _td_variants(case, sarsa),
            hint=f"Q[s, a] ← {rule}; no bootstrap when terminated.",
            wrong=f"sets Q[{s}, {a}] to the wrong value",
            what=f"Q[{s}, {a}] after the update",
        )
    c.passed()


@exercise("q_learning_update", "01_concepts", "1.6", "Q-learning update", q_learning_update)
def check_q_learning_update(fn: Any) -> None:
    """Check ``q_learning_update(Q, s, a, r, s_next, terminated, alpha, gamma) -> None``."""
    _check_td(Check("q_learning_update", fn), q_learning_update, sarsa=False)


@exercise("sarsa_update", "01_concepts", "1.7", "SARSA update", sarsa_update)
def check_sarsa_update(fn: Any) -> None:
    """Check ``sarsa_update(Q, s, a, r, s_next, a_next, terminated, alpha, gamma) -> None``."""
    _check_td(Check("sarsa_update", fn), sarsa_update, sarsa=True)


# --------------------------------------------------------------------------- 1.7, 1.8 predictions

GREEDY_FREQUENCY_SETTING = {"n_actions": 4, "epsilon": 0.2}
"""The setting of prediction 1.5: four actions, one of them greedy, ε = 0.2."""


def greedy_frequency() -> float:
    """The answer to 1.7: P(A = greedy action) under eq. 4.1, exploiting or exploring onto it."""
    eps, n = GREEDY_FREQUENCY_SETTING["epsilon"], GREEDY_FREQUENCY_SETTING["n_actions"]
    return (1.0 - eps) + eps / n  # exploit (1 − ε), or explore (ε) and draw it (1/n)


@exercise(
    "predict_greedy_frequency",
    "01_concepts",
    "1.5",
    "Predict how often ε-greedy picks the greedy action",
    greedy_frequency,
)
def check_predict_greedy_frequency(fn: Any) -> None:
    """Check ``predict_greedy_frequency() -> float``: the exact probability, not a sample's."""
    c = Check("predict_greedy_frequency", fn)
    expect_number(
        c,
        greedy_frequency(),
        atol=0.005,  # a frequency copied from 20 000 draws (σ ≈ 0.0025) passes, 1 − ε does not
        hint="eq. 4.1 has two branches, and the greedy action can come out of both. 1 − ε "
        "counts only the draws that exploit; the exploring draws pick uniformly among ALL "
        "four actions, the greedy one included. Add the two ways, and give a fraction between "
        "0 and 1, not a percentage.",
    )


CLIFF_PATH_CHOICES = {
    "a": "both walk along the cliff edge, the shortest path",
    "b": "Q-learning walks along the cliff edge, SARSA takes a longer path further from it",
    "c": "SARSA walks along the cliff edge, Q-learning takes a longer path further from it",
    "d": "both take the same longer path, away from the cliff",
}
"""Prediction 1.8: the greedy paths after training with a constant ε = 0.1."""

_CLIFF_WHY_NOT = {
    "a": "both agents are paid for short paths, but their targets differ. SARSA bootstraps "
    "from the action a' its ε-greedy policy really takes next, random ones included. In a "
    "cell next to the cliff, what does a random step cost, and which agent's Q values "
    "remember it?",
    "c": "the max in Q-learning's target can look like the cautious choice, but it assumes the "
    "best action is taken next, so the random steps into the cliff never enter its values. "
    "Which of the two targets counts the cost of exploring?",
    "d": "SARSA does price the random falls into its values. Q-learning's target, max over the "
    "next actions, learns the values of the greedy policy, as if it never explored. Does the "
    "greedy policy itself ever step into the cliff from the edge?",
}


def cliff_paths() -> str:
    """The answer to 1.8: off-policy Q-learning learns the greedy policy's (edge) path, while
    on-policy SARSA learns the values of its ε-greedy policy, falls included (safe path)."""
    return "b"


@exercise(
    "predict_cliff_paths",
    "01_concepts",
    "1.8",
    "Predict the greedy paths of Q-learning and SARSA",
    cliff_paths,
)
def check_predict_cliff_paths(fn: Any) -> None:
    """Check ``predict_cliff_paths() -> str``, one of ``CLIFF_PATH_CHOICES``."""
    c = Check("predict_cliff_paths", fn)
    expect_choice(c, CLIFF_PATH_CHOICES, cliff_paths(), _CLIFF_WHY_NOT)
