"""Start one grading kernel one process removed from the grader (run as a script).

``python rlcourse/grading/launcher.py [--memory-mb N] -- IPYKERNEL_ARGS...`` is the kernel
command of the grader's kernel manager. It imports nothing from ``rlcourse`` (start-up stays
fast), limits the kernel's memory and core dumps, puts its own process id in the
kernel's ``JPY_PARENT_PID`` and starts ``ipykernel`` as its own child. So a notebook that kills its
parent (``os.kill(os.getppid(), 9)``) kills only this launcher, which the grader sees as a dead
kernel, never the grader itself. If the grader goes away, the launcher kills the kernel's
process group instead of leaving it running.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time


def _limit(memory_mb: int) -> None:
    import resource

    resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
    if memory_mb > 0:
        limit = memory_mb * 1024 * 1024
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))


def main(argv: list[str]) -> int:
    memory_mb = 0
    if argv[:1] == ["--memory-mb"]:
        memory_mb, argv = int(argv[1]), argv[2:]
    if argv[:1] == ["--"]:
        argv = argv[1:]
    grader = os.getppid()
    env = dict(os.environ)
    env["JPY_PARENT_PID"] = str(os.getpid())  # the kernel's parent is this launcher
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # interrupts reach the kernel via its group
    kernel = subprocess.Popen(
        [sys.executable, "-m", "ipykernel_launcher", *argv],
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.DEVNULL,  # the kernel's own chatter; cell output goes over zmq
        stderr=subprocess.DEVNULL,
        preexec_fn=lambda: _limit(memory_mb),
    )
    signal.signal(signal.SIGTERM, lambda *_: kernel.terminate())
    while kernel.poll() is None:
        if os.getppid() != grader:  # the grader died: take the kernel's group down with us
            os.killpg(os.getpgrp(), signal.SIGKILL)
        time.sleep(0.5)
    return kernel.returncode


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
