"""``python -m rlcourse evaluate FILE``: load a checkpoint and evaluate it deterministically."""

from __future__ import annotations

import argparse
import sys

from rlcourse import checkpoint, tasks
from rlcourse.checkpoint import CheckpointError
from rlcourse.config import use_single_thread


def configure(parser: argparse.ArgumentParser) -> None:
    """Add this command's arguments to ``parser``."""
    parser.add_argument("file", help="checkpoint written by `python -m rlcourse train`")
    parser.add_argument("--episodes", type=int, default=None, help="episodes (default: task's)")
    parser.add_argument("--seed", type=int, default=0, help="seed of the first episode")
    parser.add_argument("--task", default=None, help="task, if the checkpoint does not name one")


def run(args: argparse.Namespace) -> int:
    """Print the deterministic return(s); exit code 1 for a bad file, 2 for a bad task."""
    use_single_thread()
    try:
        agent = checkpoint.load(args.file)
    except CheckpointError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    name = args.task or agent.checkpoint_info.get("task")
    if name is None:
        print(f"error: {args.file} does not name its task; pass --task NAME", file=sys.stderr)
        return 2
    try:
        task = tasks.get(name)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    env = task.make_env()
    observations = env.observation_space
    env.close()
    if agent.observation_space != observations:  # e.g. an acc-ddpg-radar agent on acc-ddpg
        print(
            f"error: {args.file} observes {agent.observation_space}, but task {name!r} gives "
            f"{observations}; evaluate it on the task it was trained on "
            f"({agent.checkpoint_info.get('task')!r})",
            file=sys.stderr,
        )
        return 2
    result = task.evaluate(agent, seed=args.seed, episodes=args.episodes)
    options = result.get("reset_options") or [None] * len(result["returns"])
    for i, (value, opts) in enumerate(zip(result["returns"], options, strict=True)):
        label = (
            f"episode {i + 1}" if opts is None else ", ".join(f"{k}={v}" for k, v in opts.items())
        )
        # ACC (``rlcourse.acc_metrics``): time with d_rel < d_safe and the deepest d_safe − d_rel
        inside = (
            f"   inside d_safe {result['time_inside_s'][i]:4.1f} s, "
            f"deepest {result['max_intrusion_m'][i]:5.2f} m"
            if "time_inside_s" in result
            else ""
        )
        print(f"{label}: {value:.2f}{inside}")
    print(f"mean return: {result['return']:.2f}")
    if "return_80m" in result:
        print(f"return from the 80 m start: {result['return_80m']:.2f}")
        _print_acc_yardsticks(task, result)
    return 0


def _print_acc_yardsticks(task: tasks.Task, result: dict) -> None:
    """Beside an ACC agent: the PI controller from the same starts, and the best feedback law
    found for the agent's observation (``rlcourse.references.ACC_BEST_FEEDBACK_LAW``)."""
    import gymnasium as gym

    from rlcourse.baselines import AccPIController
    from rlcourse.references import ACC_BEST_FEEDBACK_LAW
    from rlcourse.training import evaluate

    starts = result["reset_options"]
    pi_env = gym.make(task.env_id)  # MATLAB's observation: the PI controller reads e and ∫e
    pi = evaluate(AccPIController(), pi_env, episodes=len(starts), reset_options=starts)
    pi_env.close()
    beaten = sum(ours > theirs for ours, theirs in zip(result["returns"], pi, strict=True))
    print(
        f"PI controller (AccPIController) from the same starts: mean {sum(pi) / len(pi):.2f}; "
        f"the agent beats it from {beaten} of {len(pi)} starts"
    )
    observation = task.env_kwargs.get("observation", "matlab")
    law = ACC_BEST_FEEDBACK_LAW[observation]
    seen = {"matlab": "MATLAB's observation", "radar": "the radar observation"}[observation]
    print(
        f"best feedback law found for {seen}: mean {law:+.1f} "
        f"(the agent: {result['return'] - law:+.1f})"
    )
