"""Check of exercise 3.7: one DDPG learning step (lecture steps 5-8) assembled by the student.

The student's ``ddpg_learn_step(actor, critic, actor_target, critic_target, actor_optimizer,
critic_optimizer, batch, gamma, tau)`` runs on small seeded networks with their own optimisers
in three calls of one batch: two in a row with Adam on the same networks and optimisers (the
second shows gradients left over from the first, and Adam counts its steps), then one with SGD
(a step's size shows the gradient's size: Adam's first step is about lr·sign(gradient)). After
each call the four networks, the optimisers' step counts, the gradients left in the target
networks and the two returned losses are compared with the reference's. A mismatch is matched
against a simulation of each known mistake (actor before critic, the actor's loss stepping the
critic, no ``zero_grad``, targets from the online networks, soft updates first or with τ
misplaced, ...), so the message names it.
"""

from __future__ import annotations

import copy
import functools
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from rlcourse.agents.ddpg import ddpg_learn_step
from rlcourse.checks.dqn import BROADCAST_HINT, _t
from rlcourse.checks.feedback import (
    Check,
    Hint,
    as_number,
    describe_type,
    first_different_param,
    fmt,
)
from rlcourse.checks.nets import CheckActor, CheckCritic
from rlcourse.checks.registry import exercise
from rlcourse.checks.values import ModuleValue, OptimizerValue

__all__ = ["check_ddpg_learn_step"]

NETS = ("actor", "critic", "actor_target", "critic_target")  # arguments 0-3
ROLE = {"actor": "the actor", "critic": "the critic", "actor_target": "the target actor",
        "critic_target": "the target critic"}  # fmt: skip
RTOL, ATOL = 1e-4, 1e-5
ORDER = (
    "Steps 5-8 in order: y from ddpg_targets with the TARGET networks; the critic's "
    "zero_grad, backward, step on critic_loss; then the actor's zero_grad, backward, step on "
    "actor_loss (with the critic just updated); last the two soft updates with τ."
)


# --------------------------------------------------------------------------- the cases


@dataclass(frozen=True)
class _Case:
    optimizer: str  # "sgd" or "adam"
    seeds: tuple[int, ...]  # actor, critic, actor_target, critic_target
    batches: tuple[dict, ...]  # one learning step per batch, on the same networks
    gamma: float
    tau: float


LR = {"sgd": (0.05, 0.1), "adam": (0.01, 0.02)}  # (actor, critic)


def _batch(rng: np.random.Generator, b: int) -> dict:
    done = np.zeros(b)
    done[rng.choice(b, size=2, replace=False)] = 1.0
    return {
        "obs": np.round(rng.uniform(-1.5, 1.5, size=(b, 3)), 2),
        "actions": np.round(rng.uniform(-2.0, 2.0, size=(b, 1)), 2),
        "rewards": np.round(rng.uniform(-2.0, 1.0, size=b), 2),
        "next_obs": np.round(rng.uniform(-1.5, 1.5, size=(b, 3)), 2),
        "terminated": done,
    }


def _cases(rng: np.random.Generator) -> list[_Case]:
    out = []
    for optimizer, n_batches, b in (("adam", 2, 6), ("sgd", 1, 5)):
        out.append(
            _Case(
                optimizer,
                tuple(int(s) for s in rng.integers(2**31, size=4)),
                tuple(_batch(rng, b) for _ in range(n_batches)),
                round(float(rng.uniform(0.8, 0.97)), 2),
                round(float(rng.uniform(0.2, 0.4)), 2),
            )
        )
    return out


@functools.lru_cache(maxsize=8)
def _prototype(optimizer: str, seeds: tuple[int, ...]) -> tuple[list, list]:
    nets = [
        CheckActor(seed=seeds[0]),
        CheckCritic(seed=seeds[1]),
        CheckActor(seed=seeds[2]),  # targets differ from the networks, so that using one
        CheckCritic(seed=seeds[3]),  # for the other shows
    ]
    make = torch.optim.SGD if optimizer == "sgd" else torch.optim.Adam
    lr_actor, lr_critic = LR[optimizer]
    opts = [make(nets[0].parameters(), lr=lr_actor), make(nets[1].parameters(), lr=lr_critic)]
    return nets, opts


def _setup(case: _Case) -> tuple[list[torch.nn.Module], list[torch.optim.Optimizer]]:
    """Fresh networks and optimisers of ``case`` (copies: building them is the slow part)."""
    return copy.deepcopy(_prototype(case.optimizer, case.seeds))


def _tensors(batch: dict) -> tuple[torch.Tensor, ...]:
    return tuple(_t(batch[k]) for k in ("obs", "actions", "rewards", "next_obs", "terminated"))


def _calls(cases: list[_Case]) -> list[tuple[tuple, dict, dict]]:
    """One call per batch; the calls of one case share its networks and optimisers."""
    calls = []
    for case in cases:
        nets, opts = _setup(case)
        for batch in case.batches:
            args = (*nets, *opts, _tensors(batch), case.gamma, case.tau)
            calls.append((args, {}, {"record_grads": True}))
    return calls


def _inputs(case: _Case, k: int) -> dict[str, Any]:
    batch = case.batches[k]
    rows = ", ".join(str(i) for i in np.flatnonzero(batch["terminated"]))
    b = len(batch["rewards"])
    kind = "SGD" if case.optimizer == "sgd" else "Adam"
    lr_actor, lr_critic = LR[case.optimizer]
    shown: dict[str, Any] = {
        "actor": f"CheckActor(seed={case.seeds[0]}): obs (B, 3) → action (B, 1)",
        "critic": f"CheckCritic(seed={case.seeds[1]}): (obs (B, 3), action (B, 1)) → (B, 1)",
        "actor_target": f"CheckActor(seed={case.seeds[2]}), not a copy of the actor",
        "critic_target": f"CheckCritic(seed={case.seeds[3]}), not a copy of the critic",
        "actor_optimizer": f"{kind}(lr={lr_actor}) over the actor's parameters",
        "critic_optimizer": f"{kind}(lr={lr_critic}) over the critic's parameters",
        "batch": f"(obs ({b}, 3), actions ({b}, 1), rewards ({b},), next_obs ({b}, 3), "
        f"terminated ({b},)): rows {rows} terminal",
        "gamma": case.gamma,
        "tau": case.tau,
    }
    if k:
        shown["call"] = "the 2nd learning step in a row on the same networks and optimisers"
    return shown


# --------------------------------------------------------------------------- ways to do a step


@dataclass(frozen=True)
class _Way:
    """How a learning step is done: the defaults are the lecture's steps 5-8."""

    online_targets: bool = False  # y from the actor and critic instead of their targets
    broadcast: bool = False  # critic loss on (B, 1) − (B,)
    zero_critic: bool = True
    zero_actor: bool = True
    actor_inputs_only: bool = True  # the actor's backward fills only the actor's gradients
    critic_steps: int = 1
    actor_steps: int = 1
    actor_first: bool = False
    joint: bool = False  # both losses backward together, then both optimisers step
    target_critic_in_actor_loss: bool = False
    soft: str = "both"  # "both", "critic", "actor", "none"
    tau_weight: str = "tau"  # "tau", "1-tau", "copy"
    soft_first: bool = False
    gamma: float | None = None  # a fixed γ instead of the argument


def _soft(nets: list, tau: float, way: _Way) -> None:
    w = {"tau": tau, "1-tau": 1 - tau, "copy": 1.0}[way.tau_weight]
    pairs = {"both": ((3, 1), (2, 0)), "critic": ((3, 1),), "actor": ((2, 0),), "none": ()}
    with torch.no_grad():
        for t, o in pairs[way.soft]:
            for p_t, p in zip(nets[t].parameters(), nets[o].parameters(), strict=True):
                p_t.copy_(w * p + (1 - w) * p_t)


def _step(nets: list, opts: list, batch: tuple, gamma: float, tau: float, way: _Way) -> tuple:
    actor, critic, actor_t, critic_t = nets
    actor_opt, critic_opt = opts
    obs, actions, rewards, next_obs, terminated = batch
    gamma = gamma if way.gamma is None else way.gamma
    if way.soft_first:
        _soft(nets, tau, way)
    with torch.no_grad():
        src_actor, src_critic = (actor, critic) if way.online_targets else (actor_t, critic_t)
        y = rewards + gamma * (1 - terminated) * src_critic(next_obs, src_actor(next_obs))[:, 0]

    def critic_loss() -> torch.Tensor:
        q = critic(obs, actions)
        return ((y - (q if way.broadcast else q[:, 0])) ** 2).mean()

    def actor_loss() -> torch.Tensor:
        judge = critic_t if way.target_critic_in_actor_loss else critic
        return -judge(obs, actor(obs)).mean()

    def step_critic(loss: torch.Tensor) -> None:
        if way.zero_critic:
            critic_opt.zero_grad()
        loss.backward()
        for _ in range(way.critic_steps):
            critic_opt.step()

    def step_actor(loss: torch.Tensor) -> None:
        if way.zero_actor:
            actor_opt.zero_grad()
        loss.backward(inputs=list(actor.parameters()) if way.actor_inputs_only else None)
        for _ in range(way.actor_steps):
            actor_opt.step()

    if way.joint:
        lq, lp = critic_loss(), actor_loss()
        critic_opt.zero_grad()
        actor_opt.zero_grad()
        (lq + lp).backward()
        critic_opt.step()
        actor_opt.step()
    elif way.actor_first:
        lp = actor_loss()
        step_actor(lp)
        lq = critic_loss()
        step_critic(lq)
    else:
        lq = critic_loss()
        step_critic(lq)
        lp = actor_loss()
        step_actor(lp)
    if not way.soft_first:
        _soft(nets, tau, way)
    return float(lq.detach()), float(lp.detach())


@dataclass
class _After:
    """The state after one learning step: parameters per network, the losses."""

    params: dict[str, dict[str, np.ndarray]]
    losses: tuple[float, float]


def _simulate(case: _Case, way: _Way) -> list[_After]:
    nets, opts = _setup(case)
    out = []
    for batch in case.batches:
        losses = _step(nets, opts, _tensors(batch), case.gamma, case.tau, way)
        params = {
            name: {k: p.detach().numpy().copy() for k, p in net.named_parameters()}
            for name, net in zip(NETS, nets, strict=True)
        }
        out.append(_After(params, losses))
    return out


def _initial(case: _Case) -> dict[str, dict[str, np.ndarray]]:
    nets, _ = _setup(case)
    return {
        name: {k: p.detach().numpy().copy() for k, p in net.named_parameters()}
        for name, net in zip(NETS, nets, strict=True)
    }


def _close(a: dict, b: dict) -> bool:
    return a.keys() == b.keys() and all(
        a[k].shape == b[k].shape and np.allclose(a[k], b[k], rtol=RTOL, atol=ATOL) for k in a
    )


ZERO = Hint(
    ".backward() ADDS into each parameter's .grad: zero an optimiser's gradients right before "
    "the backward of its loss, or the previous step's gradients are applied again.",
    fix="critic_optimizer.zero_grad()\nloss_q.backward()\ncritic_optimizer.step()\n"
    "actor_optimizer.zero_grad()\nloss_pi.backward()\nactor_optimizer.step()",
)
MIXED = Hint(
    "the actor's loss −Q(S, π(S)) has gradients for the critic too; they must never reach "
    "the critic's step. Finish the critic's step (zero_grad, backward, step) before the "
    "actor's loss is even computed, and zero the critic's gradients before its backward.",
    fix="loss_q = critic_loss(critic, obs, actions, y)\ncritic_optimizer.zero_grad()\n"
    "loss_q.backward()\ncritic_optimizer.step()\n"
    "loss_pi = actor_loss(actor, critic, obs)\nactor_optimizer.zero_grad()\n"
    "loss_pi.backward()\nactor_optimizer.step()",
)
SOFT = Hint(
    "step 8, eq. 4.9-4.10: φ_t ← τφ + (1 − τ)φ_t and θ_t ← τθ + (1 − τ)θ_t, after both "
    "gradient steps, with the τ you are given.",
    fix="soft_update(critic_target, critic, tau)\nsoft_update(actor_target, actor, tau)",
)

MISTAKES: tuple[tuple[_Way, str, str], ...] = (
    (
        _Way(actor_first=True),
        "the actor stepped before the critic: step 7 (eq. 4.8) must climb the critic that "
        "step 6 has just updated",
        "do the critic's update first, then compute actor_loss with the updated critic. " + ORDER,
    ),
    (
        _Way(actor_first=True, actor_inputs_only=False),
        "the actor stepped before the critic: step 7 (eq. 4.8) must climb the critic that "
        "step 6 has just updated",
        "do the critic's update first, then compute actor_loss with the updated critic. " + ORDER,
    ),
    (
        _Way(joint=True),
        "the actor's loss moved the critic: the critic stepped along the gradient of "
        "critic loss + actor loss",
        MIXED,
    ),
    (
        _Way(zero_critic=False, actor_inputs_only=False),
        "the actor's loss moved the critic: the critic's gradients were not zeroed, so the "
        "gradients the previous step's actor loss left in the critic were applied",
        ZERO,
    ),
    (
        _Way(zero_critic=False),
        "the critic's gradients were not zeroed before its backward: its step added the "
        "previous learning step's gradients",
        ZERO,
    ),
    (
        _Way(zero_actor=False),
        "the actor's gradients were not zeroed before its backward: its step added the "
        "previous learning step's gradients",
        ZERO,
    ),
    (
        _Way(zero_actor=False, actor_inputs_only=False),
        "the actor's gradients were not zeroed before its backward: its step added the "
        "previous learning step's gradients",
        ZERO,
    ),
    (
        _Way(critic_steps=2),
        "the critic's optimiser stepped twice in one learning step",
        "one critic_optimizer.step() per learning step, after the critic's backward.",
    ),
    (
        _Way(actor_steps=2),
        "the actor's optimiser stepped twice in one learning step",
        "one actor_optimizer.step() per learning step, after the actor's backward.",
    ),
    (
        _Way(critic_steps=0),
        "the critic did not move: its optimiser never stepped",
        "step 6 ends with critic_optimizer.step(), after the backward of the critic's loss.",
    ),
    (
        _Way(actor_steps=0),
        "the actor did not move: its optimiser never stepped",
        "step 7 ends with actor_optimizer.step(), after the backward of the actor's loss.",
    ),
    (
        _Way(online_targets=True),
        "the targets y came from the actor and critic instead of the target networks",
        "eq. 4.6: y = R + γ·Q_t(S', π_t(S')) — pass actor_target and critic_target to "
        "ddpg_targets.",
    ),
    (
        _Way(broadcast=True),
        "the critic's loss broadcasts (B, 1) − (B,) to (B, B): the critic learned a wrong "
        "regression",
        BROADCAST_HINT,
    ),
    (
        _Way(target_critic_in_actor_loss=True),
        "the actor's loss used the target critic: eq. 4.8 climbs the critic Q itself",
        "actor_loss(actor, critic, obs), with the critic, not critic_target.",
    ),
    (
        _Way(soft_first=True),
        "the target networks were updated before the gradient steps: step 8 moves them "
        "towards the networks AFTER their updates",
        SOFT,
    ),
    (
        _Way(tau_weight="1-tau"),
        "τ is on the wrong side of the soft updates: φ_t ← (1 − τ)φ + τφ_t",
        SOFT,
    ),
    (
        _Way(tau_weight="copy"),
        "the target networks were copied from the networks, ignoring τ",
        SOFT,
    ),
    (_Way(soft="critic"), "only the target critic was updated: eq. 4.10 is missing", SOFT),
    (_Way(soft="actor"), "only the target actor was updated: eq. 4.9 is missing", SOFT),
    (
        _Way(soft="none"),
        "the target networks did not move: step 8's soft updates are missing",
        SOFT,
    ),
    (
        _Way(gamma=0.99),
        "the targets used γ = 0.99 instead of the gamma argument",
        "pass the function's gamma to ddpg_targets.",
    ),
)


# --------------------------------------------------------------------------- comparing


def _first_difference(got: dict, want: dict) -> str:
    return first_different_param(got, want, RTOL, ATOL) or next(iter(want))


def _losses(c: Check, value: Any, inputs: dict, want: tuple[float, float]) -> tuple:
    shown = f"(critic loss, actor loss) = ({fmt(want[0])}, {fmt(want[1])})"
    if not isinstance(value, tuple | list) or len(value) != 2:
        c.fail(
            "returned None (is a `return` statement missing?)"
            if value is None
            else f"returned {describe_type(value)}, expected the two losses",
            inputs=inputs,
            expected=shown,
            hint="return loss_q.item(), loss_pi.item(): the critic's loss (eq. 4.7) and the "
            "actor's (eq. 4.8), each computed before its own step.",
        )
    out = []
    for what, v in zip(("critic loss", "actor loss"), value, strict=True):
        x, problem = as_number(v)
        if problem:
            c.fail(
                f"the {what} it returned is not a number: {problem.replace('returned ', '')}",
                inputs=inputs,
                expected=shown,
                hint="each loss is a scalar: a 0-d tensor or a float (loss.item()).",
            )
        out.append(x)
    return tuple(out)


def _check_optimizers(c: Check, res: Any, inputs: dict, k: int, before: dict) -> None:
    for arg, name in (("4", "actor"), ("5", "critic")):
        after = res.args[int(arg)]
        if not isinstance(after, OptimizerValue):
            c.fail(f"replaced the {name}'s optimiser by something else", inputs=inputs)
        steps = after.steps()
        taken = {p: steps[p] - before.get(arg, {}).get(p, 0) for p in steps}
        before[arg] = steps
        if set(taken.values()) == {1}:
            continue
        n = max(taken.values())
        other = "critic" if name == "actor" else "actor"
        c.fail(
            f"the {name}'s optimiser stepped {n} times in this learning step, expected once"
            if n
            else f"the {name}'s optimiser you were given never stepped",
            inputs=inputs,
            expected=f"{name}_optimizer.step() once per call",
            got=f"{n} step{'s' if n != 1 else ''} (Adam counts them)",
            hint=f"call {name}_optimizer.step() exactly once, after the backward of the "
            f"{name}'s loss; use the optimisers passed in (a new one made inside the function "
            f"starts from scratch at every call) and do not step the {other}'s optimiser for "
            f"the {name}.",
        )


def _check_target_grads(c: Check, res: Any, inputs: dict) -> None:
    leaked = [
        key
        for key, g in (res.grads or {}).items()
        if key.split(".", 1)[0] in ("2", "3") and g is not None and np.any(g)
    ]
    if leaked:
        net = NETS[int(leaked[0].split(".", 1)[0])]
        c.fail(
            f"the targets carried a gradient: {ROLE[net]} has gradients after the step",
            inputs=inputs,
            expected="no .grad on any parameter of actor_target and critic_target",
            got=f"{len(leaked)} parameters with a gradient, e.g. "
            f"{net}.{leaked[0].split('.', 1)[1]}",
            hint=Hint(
                "eq. 4.6's y is a fixed regression target: compute it without gradient (your "
                "ddpg_targets does, with torch.no_grad()); the target networks change only by "
                "the soft updates.",
                fix="y = ddpg_targets(rewards, next_obs, terminated, gamma, actor_target, "
                "critic_target)",
            ),
        )


def _losses_close(a: tuple, b: tuple) -> bool:
    return bool(np.allclose(a, b, rtol=RTOL, atol=ATOL))


def _check_networks(
    c: Check, res: Any, inputs: dict, case: _Case, k: int, want: _After, start: dict, losses: tuple
) -> None:
    """The four networks and the losses against the reference; on a mismatch, the known
    mistake whose simulation gives the same networks and losses, if any."""
    got = {}
    for i, name in enumerate(NETS):
        after = res.args[i]
        if not isinstance(after, ModuleValue):
            c.fail(f"replaced {ROLE[name]} by something else", inputs=inputs)
        got[name] = after.params
    if all(_close(got[n], want.params[n]) for n in NETS) and _losses_close(losses, want.losses):
        return
    for way, symptom, hint in MISTAKES:
        sim = _simulate(case, way)[k]
        if all(_close(got[n], sim.params[n]) for n in NETS) and _losses_close(losses, sim.losses):
            c.fail(symptom, inputs=inputs, hint=hint, **_shown(got, losses, want, sim))
    wrong = [n for n in NETS if not _close(got[n], want.params[n])]
    if not wrong:
        return  # only the losses differ: _check_losses says how
    name = wrong[0]
    p = _first_difference(got[name], want.params[name])
    hints = {
        "critic": "step 6: y from ddpg_targets (target networks, γ), the loss critic_loss("
        "critic, obs, actions, y), then the critic optimiser's zero_grad, backward, step.",
        "actor": "step 7, after the critic's step: actor_loss(actor, critic, obs), then the "
        "actor optimiser's zero_grad, backward, step.",
    }
    symptom = (
        f"{ROLE[name]} did not move"
        if _close(got[name], start[name])
        else f"{ROLE[name]} is wrong after the step"
    )
    if name in ("actor_target", "critic_target"):
        online = "actor" if name == "actor_target" else "critic"
        used = _tau_used(got[name], start[name], got[online])
        if used is not None:
            symptom += f": its soft update used τ = {used:.3g}, not the tau argument"
    c.fail(
        symptom,
        inputs=inputs,
        expected=f"{name}.{p} = {fmt(want.params[name][p])}",
        got=f"{name}.{p} = {fmt(got[name].get(p))}",
        hint=hints.get(name, SOFT),
    )


def _tau_used(after: dict, before: dict, online: dict) -> float | None:
    """The one weight w with after = w·online + (1 − w)·before, if there is one."""
    try:
        a, b, o = (np.concatenate([d[k].ravel() for k in before]) for d in (after, before, online))
    except (KeyError, ValueError):
        return None
    gap = o - b
    if np.abs(gap).max() == 0:
        return None
    w = float(np.dot(a - b, gap) / np.dot(gap, gap))
    return w if np.allclose(a, w * o + (1 - w) * b, rtol=RTOL, atol=ATOL) else None


def _shown(got: dict, losses: tuple, want: _After, sim: _After) -> dict:
    """Expected and got where the mistake shows: a parameter, or else the losses."""
    name = next((n for n in NETS if not _close(want.params[n], sim.params[n])), None)
    if name is None:
        return {
            "expected": f"(critic loss, actor loss) = ({fmt(want.losses[0])}, "
            f"{fmt(want.losses[1])})",
            "got": f"({fmt(losses[0])}, {fmt(losses[1])})",
        }
    p = _first_difference(sim.params[name], want.params[name])
    return {
        "expected": f"{name}.{p} = {fmt(want.params[name][p])}",
        "got": f"{name}.{p} = {fmt(got[name][p])}",
    }


def _check_losses(c: Check, got: tuple, want: _After, inputs: dict) -> None:
    w = want.losses
    if np.allclose(got, w, rtol=RTOL, atol=ATOL):
        return
    swapped = np.allclose(got, w[::-1], rtol=RTOL, atol=ATOL)
    c.fail(
        "returned the losses in the wrong order: (actor loss, critic loss)"
        if swapped
        else "the returned losses are wrong",
        inputs=inputs,
        expected=f"(critic loss, actor loss) = ({fmt(w[0])}, {fmt(w[1])})",
        got=f"({fmt(got[0])}, {fmt(got[1])})",
        hint="return the critic's loss (eq. 4.7) first, then the actor's (eq. 4.8), each as "
        "computed before its optimiser's step.",
    )


@exercise("ddpg_learn_step", "03_ddpg", "3.7", "One DDPG learning step", ddpg_learn_step)
def check_ddpg_learn_step(fn: Any) -> None:
    """Check ``ddpg_learn_step(actor, critic, actor_target, critic_target, actor_optimizer,
    critic_optimizer, batch, gamma, tau) -> (critic loss, actor loss)``: steps 5-8."""
    c = Check("ddpg_learn_step", fn)
    cases = _cases(c.rng)
    where = [(case, k) for case in cases for k in range(len(case.batches))]
    results = c.call_many(_calls(cases), lambda i: _inputs(*where[i]))
    steps: dict[int, dict] = {}
    reference = {id(case): _simulate(case, _Way()) for case in cases}
    for (case, k), res in zip(where, results, strict=True):
        c.n_cases += 1
        inputs = _inputs(case, k)
        want = reference[id(case)][k]
        start_k = _initial(case) if k == 0 else reference[id(case)][k - 1].params
        losses = _losses(c, res.value, inputs, want.losses)
        batch = _tensors(case.batches[k])
        c.unchanged(batch, res.args[6], "batch", inputs)
        if case.optimizer == "adam":
            _check_optimizers(c, res, inputs, k, steps.setdefault(id(case), {}))
        _check_networks(c, res, inputs, case, k, want, start_k, losses)
        _check_target_grads(c, res, inputs)
        _check_losses(c, losses, want, inputs)
    c.passed(
        f"all {c.n_cases} learning steps match the reference (Adam twice in a row, then SGD): "
        "networks, optimiser steps, target networks and losses"
    )
