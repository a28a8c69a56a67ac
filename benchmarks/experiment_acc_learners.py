"""Does a different learner close the ACC agents' gap to the best feedback laws? One change each.

The shipped ACC agents (``acc-ddpg``, ``acc-ddpg-radar``) stay far below the best feedback law
of their observation (``rlcourse.references.ACC_BEST_FEEDBACK_LAW``). Changing the preset's
settings did not help (γ, τ, noise, reward scale). This script changes the *learner* instead,
one well-known remedy per variant, everything else as ``python -m rlcourse train`` trains the
task (preset, 150 episodes, keep-best on the validation starts), and judges the agent over the
seven lead starts with MATLAB's reward (``Task.evaluate``):

- ``preset``: the task as shipped, the yardstick of the same code and machine;
- ``smoothed bonus``: trained on M = σ((0.25 − e²)/w) instead of the step 1[e² ≤ 0.25], w
  annealed from 0.3 to 0.001 over the first 54 000 steps, then the exact reward (the annealing
  that finds the feedback laws, here for the critic);
- ``5-step returns``: y = Σ_{i<5} γ^i·r_{t+i} + γ^5·Q_t(S_{t+5}, π_t(S_{t+5})), so the bonus an
  action earns through the car's lag reaches it without five bootstraps;
- ``critic learning rate 3e-3``: a faster critic than the preset's 1e-3 (the swing-up's
  best variant, ``sb3_compare pendulum-ddpg-variants``).

On one thread, one process per observation (7 to 9 CPU minutes per run here): every variant
on seed 0, then the preset and the faster critic on seeds 1 and 2, then one file::

    OMP_NUM_THREADS=1 python -m benchmarks.experiment_acc_learners --observation matlab \
        --out /tmp/m0.json
    OMP_NUM_THREADS=1 python -m benchmarks.experiment_acc_learners --observation matlab \
        --variants preset "critic learning rate 3e-3" --seeds 1 2 --out /tmp/m12.json
    (the same two with --observation radar, to /tmp/r0.json and /tmp/r12.json)
    python -m benchmarks.experiment_acc_learners --merge /tmp/m0.json /tmp/m12.json \
        /tmp/r0.json /tmp/r12.json

writes ``benchmarks/results/acc-learners.json`` (``--episodes`` shortens the runs for a smoke
run; the merged file keeps the machine entry of the first file that has one).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

from benchmarks.common import RESULTS_DIR, machine
from rlcourse import tasks
from rlcourse.agents.ddpg import DDPGAgent
from rlcourse.config import use_single_thread
from rlcourse.envs.acc_model import acc_reward
from rlcourse.training import train

RESULTS_FILE = RESULTS_DIR / "acc-learners.json"
TASKS = {"matlab": "acc-ddpg", "radar": "acc-ddpg-radar"}  # observation -> task


class AnnealedBonus:
    """MATLAB's reward with the bonus a sigmoid of width w, annealed geometrically from ``w0``
    to 0.001 over ``steps`` calls (env steps), then exactly ``acc_reward``."""

    def __init__(self, w0: float, steps: int) -> None:
        self.w0, self.steps, self.t = w0, steps, 0

    def width(self) -> float:
        if self.t >= self.steps:
            return 0.0
        return self.w0 * (0.001 / self.w0) ** (self.t / self.steps)

    def __call__(self, e: float, u: float) -> float:
        w = self.width()
        self.t += 1
        if w == 0.0:
            return acc_reward(e, u)
        z = (0.25 - e * e) / w
        bonus = 1.0 / (1.0 + math.exp(-z)) if z > -50 else 0.0  # M ≈ 1[e² ≤ 0.25]
        return -(0.1 * e * e + u * u) + bonus


class NStepWindow:
    """The agent's buffer behind a window of the last n steps: ``add`` stores (S_t, A_t,
    Σ_{i<n} γ^i·r_{t+i}, S_{t+n}) once n steps are in, and at an episode's end the last k < n
    with their k rewards and ``terminated`` = 1 − γ^k/γ^n, so that eq. 4.6's bootstrap
    γ^n·(1 − terminated) is the γ^k they need (1 when the episode terminated: no bootstrap).
    Everything else (``len``, ``sample``, …) is the buffer's."""

    def __init__(self, buffer: Any, gamma: float, n: int) -> None:
        self.buffer, self.gamma, self.n = buffer, gamma, n
        self.steps: deque = deque()
        self.truncated = False  # set before each add: the buffer's add is not told

    def add(self, obs, action, reward, next_obs, terminated) -> None:
        gamma, n, steps = self.gamma, self.n, self.steps
        steps.append((obs, action, reward))

        def discounted(i: int) -> float:
            return sum(gamma ** (j - i) * steps[j][2] for j in range(i, len(steps)))

        if terminated or self.truncated:
            for i in range(len(steps)):
                k = len(steps) - i
                done = 1.0 if terminated else 1.0 - gamma**k / gamma**n
                self.buffer.add(steps[i][0], steps[i][1], discounted(i), next_obs, done)
            steps.clear()
        elif len(steps) == n:
            self.buffer.add(steps[0][0], steps[0][1], discounted(0), next_obs, 0.0)
            steps.popleft()

    def __len__(self) -> int:
        return len(self.buffer)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.buffer, name)


def n_step_returns(agent: DDPGAgent, n: int) -> None:
    """Make ``agent`` learn from n-step returns: its buffer behind an ``NStepWindow``, and its
    γ (used only in the targets, eq. 4.6) replaced by γ^n."""
    window = NStepWindow(agent.buffer, agent.config.gamma, n)
    agent.buffer, agent.config.gamma = window, agent.config.gamma**n
    observe, begin_episode = agent.observe, agent.begin_episode

    def observe_n(obs, action, reward, next_obs, terminated, truncated) -> dict[str, float]:
        window.truncated = truncated
        return observe(obs, action, reward, next_obs, terminated, truncated)

    def begin() -> None:
        window.steps.clear()
        begin_episode()

    agent.observe, agent.begin_episode = observe_n, begin


@dataclasses.dataclass(frozen=True)
class Variant:
    """One change to the shipped learner: config fields, a change to the agent, a reward."""

    overrides: dict[str, Any] = dataclasses.field(default_factory=dict)
    change: Callable[[DDPGAgent], None] | None = None
    reward_fn: Callable[[], Callable[[float, float], float]] | None = None


VARIANTS: dict[str, Variant] = {
    "preset": Variant(),
    "smoothed bonus": Variant(reward_fn=lambda: AnnealedBonus(0.3, 54_000)),
    "5-step returns": Variant(change=lambda agent: n_step_returns(agent, 5)),
    "critic learning rate 3e-3": Variant(overrides={"critic_learning_rate": 3e-3}),
}


def run(observation: str, variant: str, seed: int, episodes: int | None) -> dict[str, Any]:
    """Train the task's agent with ``variant`` on ``seed``; judge it over the seven starts."""
    task, v = tasks.get(TASKS[observation]), VARIANTS[variant]
    agent = task.make_agent(seed=seed, config=dataclasses.replace(task.config(), **v.overrides))
    if v.change is not None:
        v.change(agent)
    env = task.make_env(**({} if v.reward_fn is None else {"reward_fn": v.reward_fn()}))
    eval_env = task.make_env()  # keep-best judges with MATLAB's reward
    options = task.options(quick=False)
    if episodes is not None:
        options = dataclasses.replace(options, max_episodes=episodes)
    start = time.process_time()
    history = train(agent, env, options, seed=seed, progress=False, eval_env=eval_env)
    seconds = time.process_time() - start
    result = task.evaluate(agent)
    return {
        "observation": observation,
        "variant": variant,
        "seed": seed,
        "episodes": history.episodes,
        "steps": int(sum(history.steps)),
        "cpu_seconds": round(seconds, 1),
        "mean": result["return"],
        "returns": result["returns"],
    }


def save(runs: list[dict[str, Any]], out: Path, machine_info: dict | None = None) -> None:
    """Write ``runs`` with the machine they ran on (default: this process's)."""
    info = machine_info or machine()
    out.write_text(json.dumps({"machine": info, "runs": runs}, indent=1) + "\n")
    print(f"wrote {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--observation", choices=sorted(TASKS), default="matlab")
    parser.add_argument("--variants", nargs="+", choices=list(VARIANTS), default=list(VARIANTS))
    parser.add_argument("--seeds", nargs="+", type=int, default=[0])
    parser.add_argument("--episodes", type=int, default=None, help="default: the task's 150")
    parser.add_argument("--out", type=Path, default=RESULTS_FILE)
    parser.add_argument("--merge", nargs="+", type=Path, help="join these files into --out")
    args = parser.parse_args()
    if args.merge:
        files = [json.loads(path.read_text()) for path in args.merge]
        ran_on = next((f["machine"] for f in files if f.get("machine")), None)  # not the merger's
        save([run for f in files for run in f["runs"]], args.out, ran_on)
        return
    use_single_thread()
    runs = []
    for variant in args.variants:
        for seed in args.seeds:
            runs.append(run(args.observation, variant, seed, args.episodes))
            r = runs[-1]
            print(f"{args.observation} {variant} seed {seed}: mean {r['mean']:+.1f} "
                  f"({r['cpu_seconds']:.0f} CPU s)", flush=True)  # fmt: skip
            save(runs, args.out)


if __name__ == "__main__":
    main()
