"""The robot vacuum of lecture 4.1.4: a room with dust, a round robot, 30 simulated minutes."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

__all__ = ["VacuumRoomEnv", "FORWARD", "ROTATE"]

FORWARD, ROTATE = 0, 1
_ACTION_NAMES = {"forward": FORWARD, "rotate": ROTATE}


class VacuumRoomEnv(gym.Env[np.ndarray, tuple[int, np.ndarray]]):
    """A round robot vacuum in a rectangular room; its reward is the dust it picks up.

    ## Description

    The example of lecture 4.1.4. The floor of a ``width`` × ``height`` room (5 m × 4 m) is a
    grid of ``cell_size`` squares (10 cm), each holding ``dust_per_cell`` units of dust. The
    robot, a disc of radius ``robot_radius`` (17 cm), vacuums every cell whose centre passes
    under it. Each step is one second: the robot either drives forward ``speed`` metres
    (0.3 m) along its heading, stopping when it bumps into a wall, or turns on the spot.
    The stochastic policy ``vacuum_policy`` (forward with probability p, else a random turn)
    needs no observation at all, yet covers the floor eventually.

    ## Action Space

    ``Tuple((Discrete(2), Box(-π, π, (1,), float32)))``: the move (0 = forward, 1 = rotate)
    and the turn angle in radians (counter-clockwise, used only by rotate). The policy's own
    return values are accepted as well: ``("forward", 0.0)`` and ``("rotate", angle)``.
    Angles outside [−π, π] are clipped; an unknown move, NaN/inf or a wrongly shaped angle
    raises ``ValueError``.

    | Num | Action           | Values              |
    |-----|------------------|---------------------|
    | 0   | move             | 0 forward, 1 rotate |
    | 1   | turn angle (rad) | [-π, π]             |

    ## Observation Space

    ``Box`` of shape (4,), float32: the robot's pose (the policy may ignore it).

    | Num | Observation   | Min  | Max    |
    |-----|---------------|------|--------|
    | 0   | x (m)         | 0    | width  |
    | 1   | y (m)         | 0    | height |
    | 2   | cos(heading)  | -1   | 1      |
    | 3   | sin(heading)  | -1   | 1      |

    ## Rewards

    The dust picked up during the step (units; a clean cell gives nothing twice). The return
    of an episode is the dust collected in 30 minutes, the lecture's reward.

    ## Starting State

    The robot stands in the middle of the room facing +x, on an evenly dusty floor.
    ``random_start=True`` draws the position uniformly over the reachable floor and the
    heading in [−π, π) from ``self.np_random``. ``reset(options={"x": ..., "y": ...,
    "heading": ...})`` places it (positions are clipped to the reachable floor).

    ## Episode End

    Never terminated. Truncated after 1800 steps (30 simulated minutes) at registration.

    ## Transition Dynamics

    Forward: the centre moves along the heading by ``speed``, or less if a wall is reached
    (it stops ``robot_radius`` from the wall). Rotate: the heading changes by the angle, the
    robot stays put. Either way the robot cleans the region its disc sweeps (a capsule).
    ``env.unwrapped.path`` (positions, shape (steps + 1, 2)) and ``env.unwrapped.dust`` (the
    dust grid, shape (ny, nx), row 0 at y = 0) are kept for plotting.

    ## Arguments

    ``width``, ``height`` (m), ``cell_size`` (m), ``robot_radius`` (m), ``speed`` (m per
    forward step), ``dust_per_cell`` (units), ``random_start``.

    ## Version History

    - v0: first version.
    """

    metadata = {"render_modes": []}

    def __init__(
        self,
        width: float = 5.0,
        height: float = 4.0,
        cell_size: float = 0.1,
        robot_radius: float = 0.17,
        speed: float = 0.3,
        dust_per_cell: float = 1.0,
        random_start: bool = False,
        render_mode: str | None = None,
    ) -> None:
        if not (cell_size > 0 and robot_radius > 0 and speed > 0 and dust_per_cell > 0):
            raise ValueError("cell_size, robot_radius, speed and dust_per_cell must be positive")
        if not (width > 2 * robot_radius and height > 2 * robot_radius):
            raise ValueError(f"a {width} m × {height} m room is too small for the robot")
        if render_mode is not None:
            raise ValueError(f"render_mode {render_mode!r} is not supported: use None")
        self.width, self.height, self.cell_size = float(width), float(height), float(cell_size)
        self.robot_radius, self.speed = float(robot_radius), float(speed)
        self.dust_per_cell, self.random_start = float(dust_per_cell), bool(random_start)
        self.render_mode = render_mode

        self.nx = max(1, round(self.width / self.cell_size))
        self.ny = max(1, round(self.height / self.cell_size))
        # cell centres (m), used to test which cells the robot's disc sweeps over
        self._xc = (np.arange(self.nx) + 0.5) * self.width / self.nx
        self._yc = (np.arange(self.ny) + 0.5) * self.height / self.ny
        self.dust = np.full((self.ny, self.nx), self.dust_per_cell)
        self.total_dust = float(self.dust.sum())
        self.collected = 0.0

        self.action_space = spaces.Tuple(
            (spaces.Discrete(2), spaces.Box(-np.pi, np.pi, (1,), dtype=np.float32))
        )
        self.observation_space = spaces.Box(
            np.array([0.0, 0.0, -1.0, -1.0], dtype=np.float32),
            np.array([self.width, self.height, 1.0, 1.0], dtype=np.float32),
            dtype=np.float32,
        )
        self.x, self.y, self.heading = self.width / 2, self.height / 2, 0.0
        self._path: list[tuple[float, float]] = [(self.x, self.y)]

    @property
    def path(self) -> np.ndarray:
        """Positions visited since the reset, shape (steps + 1, 2), in metres."""
        return np.array(self._path)

    # -- Gymnasium API --------------------------------------------------------------------

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        super().reset(seed=seed)
        options = {} if options is None else dict(options)
        unknown = set(options) - {"x", "y", "heading"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}: expected x, y, heading")
        r = self.robot_radius
        if self.random_start:
            x = float(self.np_random.uniform(r, self.width - r))
            y = float(self.np_random.uniform(r, self.height - r))
            heading = float(self.np_random.uniform(-math.pi, math.pi))
        else:
            x, y, heading = self.width / 2, self.height / 2, 0.0
        x, y, heading = (
            _finite(options.get(k, v), k) for k, v in (("x", x), ("y", y), ("heading", heading))
        )
        self.x = min(max(x, r), self.width - r)
        self.y = min(max(y, r), self.height - r)
        self.heading = heading
        self.dust = np.full((self.ny, self.nx), self.dust_per_cell)
        self.collected = 0.0
        self._path = [(self.x, self.y)]
        return self._obs(), self._info("reset")

    def step(self, action: Any) -> tuple[np.ndarray, float, bool, bool, dict[str, Any]]:
        move, angle = _parse_action(action)
        x0, y0 = self.x, self.y
        if move == FORWARD:
            dx, dy = math.cos(self.heading), math.sin(self.heading)
            travel = min(  # ≥ 0: a robot against a wall and facing it does not move
                self.speed,
                self._room_left(x0, dx, self.width),
                self._room_left(y0, dy, self.height),
            )
            travel = max(travel, 0.0)
            self.x, self.y = x0 + travel * dx, y0 + travel * dy
        else:
            # keep the heading in [−π, π) so it never grows without bound
            self.heading = (self.heading + angle + math.pi) % (2 * math.pi) - math.pi
        reward = self._clean(x0, y0, self.x, self.y)
        self.collected += reward
        self._path.append((self.x, self.y))
        info = self._info("forward" if move == FORWARD else "rotate")
        return self._obs(), reward, False, False, info

    # -- helpers --------------------------------------------------------------------------

    def _room_left(self, position: float, direction: float, size: float) -> float:
        """How far the centre may move along one axis before the disc touches a wall."""
        if direction > 1e-12:
            return (size - self.robot_radius - position) / direction
        if direction < -1e-12:
            return (self.robot_radius - position) / direction
        return math.inf

    def _clean(self, x0: float, y0: float, x1: float, y1: float) -> float:
        """Pick up the dust of every cell whose centre the disc sweeps from (x0, y0) to (x1, y1)."""
        r, cx, cy = self.robot_radius, self.width / self.nx, self.height / self.ny
        # only the cells in the bounding box of the swept capsule can be hit
        i0 = max(0, int((min(x0, x1) - r) / cx))
        i1 = min(self.nx, int((max(x0, x1) + r) / cx) + 2)
        j0 = max(0, int((min(y0, y1) - r) / cy))
        j1 = min(self.ny, int((max(y0, y1) + r) / cy) + 2)
        xc, yc = self._xc[i0:i1][None, :], self._yc[j0:j1][:, None]
        # distance from each cell centre to the segment: project onto it, clamp to [0, 1]
        sx, sy = x1 - x0, y1 - y0
        length2 = sx * sx + sy * sy
        if length2 > 0.0:
            t = np.clip(((xc - x0) * sx + (yc - y0) * sy) / length2, 0.0, 1.0)
            dist2 = (xc - x0 - t * sx) ** 2 + (yc - y0 - t * sy) ** 2
        else:
            dist2 = (xc - x0) ** 2 + (yc - y0) ** 2
        window = self.dust[j0:j1, i0:i1]  # a view: zeroing it cleans the room
        swept = dist2 <= r * r
        picked = float(window[swept].sum())
        window[swept] = 0.0
        return picked

    def _obs(self) -> np.ndarray:
        return np.array(
            [self.x, self.y, math.cos(self.heading), math.sin(self.heading)], dtype=np.float32
        )

    def _info(self, move: str) -> dict[str, Any]:
        return {
            "move": move,
            "dust_collected": self.collected,
            "fraction_cleaned": self.collected / self.total_dust,
        }


def _parse_action(action: Any) -> tuple[int, float]:
    """(move, angle) from a Tuple-space sample or a ``vacuum_policy`` pair; ValueError if bad."""
    if not isinstance(action, (tuple, list)) or len(action) != 2:
        raise ValueError(
            f"action {action!r} is not a pair: expected (move, angle), e.g. (0, [0.0]), "
            "('forward', 0.0) or ('rotate', 0.5)"
        )
    move, angle = action
    if isinstance(move, str):
        if move not in _ACTION_NAMES:
            raise ValueError(f"move {move!r} is unknown: expected 'forward' or 'rotate'")
        move = _ACTION_NAMES[move]
    elif isinstance(move, (int, np.integer)) and not isinstance(move, (bool, np.bool_)):
        if move not in (FORWARD, ROTATE):
            raise ValueError(f"move {move} is out of range: expected 0 (forward) or 1 (rotate)")
        move = int(move)
    else:
        raise ValueError(f"move {move!r} is not 0/1 or 'forward'/'rotate'")
    try:
        arr = np.asarray(angle, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"angle {angle!r} is not a number: expected radians in [-π, π]") from None
    if arr.shape not in ((), (1,)):
        raise ValueError(f"angle has shape {arr.shape}, expected (1,) or a scalar")
    value = float(arr.reshape(-1)[0])
    if not math.isfinite(value):
        raise ValueError(f"angle is {value}, expected a finite angle in [-π, π]")
    return move, min(max(value, -math.pi), math.pi)


def _finite(value: Any, name: str) -> float:
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"reset option {name}={value!r} is not a number") from None
    if not math.isfinite(out):
        raise ValueError(f"reset option {name}={value!r} must be finite")
    return out
