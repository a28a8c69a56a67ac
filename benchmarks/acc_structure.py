"""ACC optimum, second stage: search over the *structure* of a sequence, one convex QP each.

The ACC return is hard to optimise directly because two of its terms are steps: the mode
(spacing control when d_rel < d_safe) and the bonus (M = 1 when e² ≤ 0.25). Fix both, and
what is left is convex: maximise Σ −(0.1·e² + u²) subject to the car's linear dynamics, the
chosen mode at every step (a linear inequality in the state) and |e| ≤ 0.5 on the chosen bonus
steps. So the search is over a handful of integers, with one quadratic programme (OSQP, on the
sparse state-space form) to score each:

    Structure(spacing=(k1, ...), bonus=(b0, ...)): the steps where the mode toggles (from
    speed control) and where the bonus requirement toggles (from none).

The bonus band is soft in the QP (a miss costs ``PENALTY`` per m/s), so a structure that cannot
be met exactly still scores and the search can walk towards one that can; each solve is then
repeated with the bonus required only where it was earned.

This is how a planner catches the lead car: close the 10 m/s speed gap, earn the bonus at
30 m/s, and enter spacing control at a step where the lead can be followed without a jump in
e, giving up the bonus for a few steps where it cannot. The first stage (annealed smoothing
from a PI controller, in ``optimum_acc``) tends to keep the mode sequence of its start and
misses that: at 60 m it ends at +14, this search at +65.

Each score is the exact return of the QP's actions under the env's rules (clipped actions,
true mode and bonus, termination included), so an inaccurate solve can only score low, never
high; ``optimum_acc`` re-simulates the final sequence in the env itself.
"""

from __future__ import annotations

import itertools
from dataclasses import asdict, dataclass, replace

import numpy as np
import osqp
import scipy.sparse as sp

from benchmarks.acc_problem import (
    A_MAX,
    A_MIN,
    D_DEFAULT,
    HORIZON,
    T_GAP,
    V_SET,
    AccProblem,
    car_matrices,
)

MARGIN = 1e-3  # keep a solution strictly inside its mode and bonus sets (OSQP is approximate)
PENALTY = 30.0  # per m/s that a bonus step misses its band: soft, so every structure scores


@dataclass(frozen=True)
class Structure:
    """Mode and bonus pattern of a sequence, as the steps where each one toggles.

    ``spacing``: the steps at which the mode changes, starting in speed control (so ``(k1,)``
    is speed control before k1 and spacing control from k1 on). ``bonus``: the steps at which
    the bonus requirement switches, starting without (``(b0,)``: the bonus from b0 on).
    """

    spacing: tuple[int, ...]
    bonus: tuple[int, ...]

    @classmethod
    def single(cls, k1: int, b0: int) -> Structure:
        return cls((k1,), (b0,))

    @classmethod
    def of(cls, spacing: np.ndarray, bonus: np.ndarray) -> Structure:
        """The structure of two masks."""
        toggles = lambda mask: tuple(int(k) for k in np.nonzero(np.diff(np.r_[False, mask]))[0])  # noqa: E731
        return cls(toggles(spacing), toggles(bonus))

    def masks(self, horizon: int = HORIZON) -> tuple[np.ndarray, np.ndarray]:
        """(spacing, bonus) masks over the steps."""
        steps = np.arange(horizon)
        parity = lambda toggles: np.searchsorted(toggles, steps, side="right") % 2 == 1  # noqa: E731
        return parity(np.asarray(self.spacing)), parity(np.asarray(self.bonus))

    def moves(self, step: int, horizon: int = HORIZON) -> list[Structure]:
        """Every toggle moved by ±step (two toggles that meet cancel: an interval closes)."""
        result = []
        for name in ("spacing", "bonus"):
            toggles = getattr(self, name)
            for i, d in itertools.product(range(len(toggles)), (-step, step)):
                moved = list(toggles)
                moved[i] = min(max(moved[i] + d, 0), horizon)
                kept = tuple(k for k in sorted(moved) if moved.count(k) % 2)  # pairs cancel
                result.append(replace(self, **{name: kept}))
        return result

    def to_json(self) -> dict[str, list[int]]:
        return {name: list(toggles) for name, toggles in asdict(self).items()}

    @classmethod
    def from_json(cls, data: dict[str, list[int]]) -> Structure:
        return cls(tuple(data["spacing"]), tuple(data["bonus"]))


class StructureQP:
    """The convex QP of one lead start, set up once; ``solve`` changes only its bounds.

    Variables z = [u, x, v, v_c, s]: the action and the ego state after each step, and a slack
    s ≥ 0 by which a bonus step may miss its band |e| ≤ 0.5 (at ``penalty`` per m/s, so that
    a structure that cannot be met still scores, and the search can walk towards one that can).
    Equality rows x_{k+1} = A_d·x_k + B_d·u_k; the objective
    ½zᵀPz + qᵀz = Σ u² + 0.1·(v_ref − v)² + penalty·s + const.
    """

    def __init__(self, problem: AccProblem, penalty: float = PENALTY) -> None:
        self.problem, self.penalty, n = problem, penalty, problem.horizon
        ad, bd, s0 = car_matrices()
        eye, shift = sp.identity(n, format="csr"), sp.eye(n, k=-1, format="csr")
        zero = sp.csr_matrix((n, n))
        dynamics = sp.bmat(
            [
                [-bd[i] * eye] + [float(i == j) * eye - ad[i, j] * shift for j in range(3)] + [zero]
                for i in range(3)
            ]
        )
        self.dynamics_rhs = np.concatenate([np.r_[ad[i] @ s0, np.zeros(n - 1)] for i in range(3)])
        gap = sp.bmat([[zero, eye, T_GAP * eye, zero, zero]])  # x + T_GAP·v
        band_low = sp.bmat([[zero, zero, eye, zero, eye]])  # v + s ≥ v_ref − 0.5
        band_high = sp.bmat([[zero, zero, eye, zero, -eye]])  # v − s ≤ v_ref + 0.5
        self.constraints = sp.vstack(
            [dynamics, sp.identity(5 * n), gap, band_low, band_high]
        ).tocsc()
        weights = np.r_[2.0 * np.ones(n), np.zeros(n), 0.2 * np.ones(n), np.zeros(2 * n)]
        self.hessian = sp.diags(weights).tocsc()
        self.n = n
        self.solver = osqp.OSQP()
        lower, upper, q = self.bounds(*Structure.single(0, 0).masks(n))
        self.solver.setup(
            self.hessian,
            q,
            self.constraints,
            lower,
            upper,
            verbose=False,
            eps_abs=1e-7,
            eps_rel=1e-7,
            max_iter=20_000,
            polishing=True,
        )

    def bounds(
        self, spacing: np.ndarray, bonus: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Row bounds and linear cost for these masks (OSQP form: lower ≤ A·z ≤ upper)."""
        n, p = self.n, self.problem
        v_ref = np.where(spacing, np.minimum(p.v_lead, V_SET), V_SET)
        lower, upper = np.full(5 * n, -np.inf), np.full(5 * n, np.inf)
        lower[:n], upper[:n] = A_MIN, A_MAX  # −3 ≤ u ≤ 2
        upper[n : 2 * n] = p.x_lead - MARGIN  # no collision: x_ego < x_lead
        lower[2 * n : 3 * n] = MARGIN  # no reversing
        lower[4 * n :] = 0.0  # slack s ≥ 0 ...
        upper[4 * n :] = np.where(bonus, np.inf, 0.0)  # ... only on the bonus steps
        # mode: spacing ⇔ d_rel < d_safe ⇔ x_ego + T_GAP·v_ego > x_lead − D_DEFAULT
        threshold = p.x_lead - D_DEFAULT
        gap_lo = np.where(spacing, threshold + MARGIN, -np.inf)
        gap_hi = np.where(spacing, np.inf, threshold - MARGIN)
        # bonus steps: |e| ≤ 0.5 up to the slack s, which costs ``penalty`` per m/s
        band_lo = np.where(bonus, v_ref - 0.5 + MARGIN, -np.inf)
        band_hi = np.where(bonus, v_ref + 0.5 - MARGIN, np.inf)
        q = np.zeros(5 * n)
        q[2 * n : 3 * n] = -0.2 * v_ref  # from 0.1·(v_ref − v)²
        q[4 * n :] = self.penalty
        lower = np.concatenate([self.dynamics_rhs, lower, gap_lo, band_lo, np.full(n, -np.inf)])
        upper = np.concatenate([self.dynamics_rhs, upper, gap_hi, np.full(n, np.inf), band_hi])
        return lower, upper, q

    def solve_masks(self, spacing: np.ndarray, bonus: np.ndarray) -> np.ndarray | None:
        """The QP's actions for these masks, or None when the modes cannot be met."""
        lower, upper, q = self.bounds(spacing, bonus)
        self.solver.update(q=q, l=lower, u=upper)
        result = self.solver.solve()
        if result.x is None or result.info.status_val not in (1, 2):  # solved (inaccurate)
            return None
        return np.clip(result.x[: self.n], A_MIN, A_MAX)

    def solve(self, structure: Structure) -> tuple[np.ndarray | None, float]:
        """Best actions for ``structure`` and their exact env return ((None, −inf) if the
        modes cannot be met). The soft solve misses the band on a few steps; solving again with
        the bonus required only where it was earned saves what chasing the band there cost."""
        u = self.solve_masks(*structure.masks(self.n))
        if u is None:
            return None, -np.inf
        best = (u, self.problem.exact_return(u))
        refit = self.solve_masks(*self.problem.masks(u))
        if refit is not None and (value := self.problem.exact_return(refit)) > best[1]:
            best = (refit, value)
        return best


def search(
    problem: AccProblem,
    seeds: tuple[np.ndarray, ...] = (),
    k1_step: int = 20,
    b0_grid: tuple[int, ...] = (40, 80, 120, 160),
    top: int = 1,
) -> tuple[np.ndarray, float, Structure]:
    """Best structure found: a coarse grid of single switches (k1 every ``k1_step`` steps up to
    40 before the end, b0 in ``b0_grid``), and the structures of
    the ``seeds`` sequences; then from each seed and the ``top`` best, move single toggles by
    20, 10, 5, 2 and 1 steps while that improves the exact return."""
    qp, scores = StructureQP(problem), {}

    def score(s: Structure) -> float:
        if s not in scores:
            scores[s] = qp.solve(s)
        return scores[s][1]

    for k1, b0 in itertools.product(range(0, problem.horizon - 40, k1_step), b0_grid):
        score(Structure.single(k1, b0))
    starts = [Structure.of(*problem.masks(u)) for u in seeds]
    starts += sorted(scores, key=score, reverse=True)[:top]
    for s in starts:
        for step in (20, 10, 5, 2, 1):
            improved = True
            while improved:
                improved = False
                for move in s.moves(step):
                    if score(move) > score(s):
                        s, improved = move, True
    best = max(scores, key=score)
    return scores[best][0], scores[best][1], best
