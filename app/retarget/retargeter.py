"""The public retargeter: a thin numpy boundary around the tensor core.

Keypoints are validated and converted once here; the objective and solver below assume valid tensors.
"""

from __future__ import annotations

import logging
import os
from dataclasses import dataclass
from typing import Literal, NamedTuple

import numba as nb
import numpy as np
import torch

from app.config import RobotConfig, load_config
from app.errors import InvalidInput
from app.human.wrist_frame import read_hand
from app.objective.cost import VectorObjective
from app.objective.targets import Targets, VectorSet, build_targets
from app.retarget.filters import JointFilter
from app.robot.kinematics import KinematicModel
from app.robot.urdf import load_kinematic_model, rpy_xyz_matrix
from app.solver.compiled import pack, solve_compiled
from app.solver.lm import solve

log = logging.getLogger(__name__)

Frame = Literal["world", "wrist"]
Landmarks = Literal["world", "image"]
Backend = Literal["auto", "torch", "compiled"]


@dataclass(frozen=True)
class RetargetResult:
    qpos: np.ndarray  # (N,) rad, joint_names order, within limits; filtered when the session filters
    cost: float
    iterations: int
    converged: bool
    qpos_raw: np.ndarray  # (N,) the solver's answer before the output filter


class _Solution(NamedTuple):
    q: np.ndarray  # (B, N)
    cost: np.ndarray  # (B,)
    iterations: np.ndarray  # (B,)
    converged: np.ndarray  # (B,) bool


@dataclass(frozen=True)
class BatchResult:
    qpos: np.ndarray  # (T, N)
    cost: np.ndarray  # (T,)
    iterations: np.ndarray  # (T,)
    converged: np.ndarray  # (T,) bool


def _finite(sol: _Solution, q_start: np.ndarray) -> _Solution:
    """Never hand a NaN to hardware: a non-finite answer keeps its frame's start (B, N), marked failed."""
    bad = ~np.isfinite(sol.q).all(-1)
    if not bad.any():
        return sol
    log.warning("%d frame(s) gave a non-finite solution; returning the start pose", int(bad.sum()))
    return _Solution(np.where(bad[:, None], q_start, sol.q), sol.cost, sol.iterations, sol.converged & ~bad)


def _vector_set(config: RobotConfig, link_names: list[str], model: KinematicModel) -> VectorSet:
    """The config's target vectors, then its keep-apart pairs as rows with no human side and no weight."""
    V = len(config.vectors) + len(config.keep_apart)
    D_robot = torch.zeros(V, len(link_names), dtype=torch.float64)
    D_human = torch.zeros(V, 21, dtype=torch.float64)
    s1_of = config.s1_index_of_link()
    s2_fingers = torch.zeros(V, 2, dtype=torch.long)
    for i, v in enumerate(config.vectors):
        D_robot[i, link_names.index(v.links[1])] += 1.0
        D_robot[i, link_names.index(v.links[0])] -= 1.0
        D_human[i, v.human[1]] += 1.0
        D_human[i, v.human[0]] -= 1.0
        if v.group == "s2":
            s2_fingers[i] = torch.tensor([s1_of[v.links[0]], s1_of[v.links[1]]])
    n = len(config.vectors)
    for i, k in enumerate(config.keep_apart, start=n):
        D_robot[i, link_names.index(k.links[1])] += 1.0
        D_robot[i, link_names.index(k.links[0])] -= 1.0
    plain = [False] * len(config.keep_apart)
    # a point's finger: the root-most joint moving it (slots are ordered root first); −1 for the palm
    moved = model.ancestor > 0
    finger = [int(torch.nonzero(row)[0]) if row.any() else -1 for row in moved]

    def fingers(links: tuple[str, str]) -> frozenset[int]:
        return frozenset(finger[link_names.index(x)] for x in links)

    pinch_rows = {fingers(v.links): i for i, v in enumerate(config.vectors) if v.group in ("s1", "s2")}
    apart_by = [-1] * n + [pinch_rows.get(fingers(k.links), -1) for k in config.keep_apart]

    def f64(values):
        return torch.tensor(values, dtype=torch.float64)

    return VectorSet(
        names=tuple(v.name for v in config.vectors) + tuple("apart:" + "|".join(k.links) for k in config.keep_apart),
        D_robot=D_robot,
        D_human=D_human,
        R_robot_human=rpy_xyz_matrix(config.R_robot_human_rpy, (0.0, 0.0, 0.0))[:3, :3],
        is_s1=torch.tensor([v.group == "s1" for v in config.vectors] + plain),
        is_s2=torch.tensor([v.group == "s2" for v in config.vectors] + plain),
        s2_fingers=s2_fingers,
        factor=f64([v.weight for v in config.vectors] + [0.0] * len(config.keep_apart)),
        floor=f64([0.0] * n + [k.distance for k in config.keep_apart]),
        floor_weight=f64([0.0] * n + [k.weight for k in config.keep_apart]),
        apart_by=torch.tensor(apart_by, dtype=torch.long),
    )


class Session:
    """Streaming state of one stream: warm start, regularisation centre and output filter."""

    def __init__(self, retargeter: Retargeter):
        self._r = retargeter
        self._filter = JointFilter(retargeter.config.filter)
        self.reset()

    def reset(self) -> None:
        self._q_prev: np.ndarray | None = None  # (1, N)
        self._filter.reset()

    def retarget(
        self,
        keypoints,
        *,
        frame: Frame = "world",
        landmarks: Landmarks = "world",
        image_size: tuple[int, int] | None = None,
        timestamp: float | None = None,
    ) -> RetargetResult:
        """One hand (21, 3) → joints, warm-started from this session's previous answer."""
        r = self._r
        p_wrist, single = r.to_wrist_keypoints(keypoints, frame=frame, landmarks=landmarks, image_size=image_size)
        if not single:
            raise InvalidInput(f"keypoints: the streaming path takes one hand (21, 3), got {p_wrist.shape}")
        sol = r._follow(p_wrist, self._q_prev)
        self._q_prev = sol.q
        q_raw = sol.q[0].copy()
        return RetargetResult(
            qpos=self._filter(q_raw, timestamp),
            cost=float(sol.cost[0]),
            iterations=int(sol.iterations[0]),
            converged=bool(sol.converged[0]),
            qpos_raw=q_raw,
        )


class Retargeter:
    """Human hand keypoints → robot joint angles for one robot config."""

    def __init__(
        self,
        config: RobotConfig,
        dtype: torch.dtype = torch.float64,
        device: str | torch.device = "cpu",
        backend: Backend = "auto",
    ):
        """``backend``: "torch" runs the batched tensor solver (the reference; any device), "compiled" the
        numba kernels of ``app.solver.compiled`` (CPU, float64, same arithmetic); "auto" takes compiled on
        the CPU and torch elsewhere."""
        if backend not in ("auto", "torch", "compiled"):
            raise InvalidInput(f"backend: {backend!r} is not one of ['auto', 'torch', 'compiled']")
        self.config = config
        self.dtype, self.device = dtype, torch.device(device)
        if backend == "compiled" and (self.device.type != "cpu" or dtype != torch.float64):
            raise InvalidInput("backend: 'compiled' runs on the CPU in float64 only")
        self.backend = ("compiled" if self.device.type == "cpu" and dtype == torch.float64 else "torch") if (
            backend == "auto"
        ) else backend
        link_names = list(dict.fromkeys(link for v in (*config.vectors, *config.keep_apart) for link in v.links))
        model = load_kinematic_model(config.urdf, config.joint_names, config.wrist_link, link_names)
        self.model = model.to(dtype=dtype, device=self.device)
        self.vectors = _vector_set(config, link_names, model).to(dtype=dtype, device=self.device)
        self.objective = VectorObjective(self.model, self.vectors, config.objective)
        self._objectives: dict[float, VectorObjective] = {}  # the same objective with another γ (trajectory)
        self._packed = pack(self.model, self.vectors) if self.backend == "compiled" else None
        self._vectors_np = self.vectors.numpy()
        self.lower = model.lower.numpy().copy()  # (N,) rad, joint_names order
        self.upper = model.upper.numpy().copy()
        rest = np.zeros(model.n_joints) if config.q_rest is None else np.asarray(config.q_rest, dtype=np.float64)
        self.q_rest = np.clip(rest, self.lower, self.upper)[None]  # (1, N)
        self._session = Session(self)

    @classmethod
    def load(cls, name_or_path: str | os.PathLike = "allegro_right", **kwargs) -> Retargeter:
        """A config name from ``models/`` (e.g. ``allegro_right``) or a path to a YAML config."""
        return cls(load_config(name_or_path), **kwargs)

    @property
    def joint_names(self) -> list[str]:
        return list(self.config.joint_names)

    def new_session(self) -> Session:
        return Session(self)

    def reset(self) -> None:
        """Forget the default session's warm start and filter state."""
        self._session.reset()

    def retarget(self, keypoints, **kwargs) -> RetargetResult:
        """One hand (21, 3) on the default session; see ``Session.retarget``."""
        return self._session.retarget(keypoints, **kwargs)

    def retarget_batch(
        self,
        keypoints,
        *,
        frame: Frame = "world",
        landmarks: Landmarks = "world",
        image_size: tuple[int, int] | None = None,
        n_starts: int | None = None,
        sequence: bool = False,
        runs: int | None = None,
        trajectory: bool = False,
    ) -> BatchResult:
        """T hands (T, 21, 3) → (T, N), all frames in one batched solve (independent, cold-started).

        ``sequence``: the frames are a recording in time order; they are split into ``runs`` contiguous
        pieces (default: one per CPU thread of the compiled backend, 1 on torch) solved side by side, each
        frame warm-started from the previous one's answer as a streaming session does (no output filter).
        On a smooth recording that halves the iterations (5.4 against 10.9 per frame on the shared one).

        ``trajectory``: the frames are a recording, solved as one problem with a smoothness term coupling
        neighbouring frames (``objective.smoothness``; see ``_trajectory``), for offline datasets.
        """
        p_wrist, _ = self.to_wrist_keypoints(keypoints, frame=frame, landmarks=landmarks, image_size=image_size)
        T = p_wrist.shape[0]
        K = self.config.solver.n_starts if n_starts is None else n_starts
        if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or K < 1:
            raise InvalidInput(f"n_starts: must be a whole number ≥ 1, got {K!r}")
        if trajectory:
            if sequence or runs is not None or K != 1:
                raise InvalidInput("trajectory: solves the whole sequence itself; no sequence, runs or n_starts > 1")
            return self._trajectory(p_wrist)
        if sequence:
            return self._sequence(p_wrist, runs)
        if runs is not None:
            raise InvalidInput("runs: only with sequence=True")
        q0 = np.repeat(self._starts(K), T, axis=0)  # start-major: rows k*T .. k*T+T-1
        sol = self._solve(np.tile(p_wrist, (K, 1, 1)), q0, np.zeros_like(q0), self.config.solver.max_iters)
        pick = sol.cost.reshape(K, T).argmin(0) * T + np.arange(T)
        sol = _Solution(*(x[pick] for x in sol))
        return BatchResult(qpos=sol.q, cost=sol.cost, iterations=sol.iterations, converged=sol.converged)

    def _sequence(self, p_wrist: np.ndarray, runs: int | None) -> BatchResult:
        """``retarget_batch(sequence=True)``: warm-started runs, in parallel on the compiled backend; the torch
        path solves the same runs frame by frame (the reference)."""
        T = p_wrist.shape[0]
        R = (nb.get_num_threads() if self.backend == "compiled" else 1) if runs is None else runs
        if isinstance(R, bool) or not isinstance(R, (int, np.integer)) or R < 1:
            raise InvalidInput(f"runs: must be a whole number ≥ 1, got {R!r}")
        bounds = np.linspace(0, T, min(R, T) + 1).round().astype(np.int64)
        max_iters = self.config.solver.max_iters_stream
        if self.backend == "compiled":
            q0 = np.broadcast_to(self.q_rest, (T, self.q_rest.shape[-1]))
            targets = self.targets(p_wrist, np.zeros_like(q0))
            sol = _Solution(
                *solve_compiled(
                    self._packed, targets, q0, self.config.objective, self.config.solver, max_iters, runs=bounds
                )
            )
            q, cost, iterations, converged = sol  # the kernel already keeps a non-finite frame's start
            return BatchResult(qpos=q, cost=cost, iterations=iterations, converged=converged)
        parts = []
        for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
            q_prev = None
            for t in range(start, stop):
                sol = self._follow(p_wrist[t : t + 1], q_prev)
                parts.append(sol)
                q_prev = sol.q
        q, cost, iterations, converged = (np.concatenate([getattr(x, f) for x in parts]) for f in _Solution._fields)
        return BatchResult(qpos=q, cost=cost, iterations=iterations, converged=converged)

    def _follow(self, p_wrist: np.ndarray, q_prev: np.ndarray | None) -> _Solution:
        """One streamed frame (1, 21, 3), warm-started from the previous answer ``q_prev`` (1, N), or from the
        rest pose when there is none. It minimises C(q) + s·‖q − q_prev‖² (s = ``objective.smoothness``, the
        causal half of the trajectory mode's term), which the solver's γ‖q − q_ref‖² carries as γ' = γ + s,
        q_ref = s·q_prev / γ' (γ regularises toward q = 0). The cost it reports is the solver's, which is
        (γs/γ')‖q_prev‖² (a constant of the frame; < 1e-4 m² at γ = 1e-5) below C + s‖q − q_prev‖²."""
        p, max_iters = self.config.objective, self.config.solver.max_iters_stream
        if q_prev is None:
            return self._solve(p_wrist, self.q_rest, np.zeros_like(self.q_rest), max_iters)
        g = p.gamma + p.smoothness
        q_ref = p.smoothness * q_prev / g if g > 0 else np.zeros_like(q_prev)
        return self._solve(p_wrist, q_prev, q_ref, max_iters, gamma=g)

    def _objective_with(self, gamma: float) -> VectorObjective:
        if gamma not in self._objectives:
            params = self.config.objective.model_copy(update={"gamma": gamma})
            self._objectives[gamma] = VectorObjective(self.model, self.vectors, params)
        return self._objectives[gamma]

    def _trajectory(self, p_wrist: np.ndarray) -> BatchResult:
        """``retarget_batch(trajectory=True)``: minimise Σ_t C_t(q_t) + s·Σ_t ‖q_{t+1} − q_t‖² over the whole
        sequence, s = ``objective.smoothness``, by red–black block coordinate descent: starting from the
        warm-started sequence solve, each sweep re-solves the even frames, then the odd ones (each half one
        batched solve), with the neighbours held fixed. With them fixed, frame t's part of the sum is
        C_t(q) + s·n_t·‖q − m_t‖² + const (m_t the neighbours' mean, n_t their number); the solver's
        regularisation γ‖q − q_ref‖² carries it as γ' = γ + 2s, q_ref = (γ·q_ref⁰ + 2s·m_t) / γ' — an end
        frame counts its one neighbour twice (γ stays one number for the batch)."""
        start = self._sequence(p_wrist, nb.get_num_threads())  # the same runs on both backends
        q = start.qpos.copy()
        T = q.shape[0]
        if T < 2:
            return start
        p = self.config.objective
        s, g0 = p.smoothness, p.gamma
        g = g0 + 2.0 * s
        cost, iterations, converged = start.cost.copy(), start.iterations.copy(), start.converged.copy()
        for _ in range(self.config.solver.trajectory_sweeps):
            for parity in (0, 1):
                idx = np.arange(parity, T, 2)
                before, after = q[np.maximum(idx - 1, 0)], q[np.minimum(idx + 1, T - 1)]
                before = np.where((idx == 0)[:, None], after, before)  # an end frame: its one neighbour twice
                after = np.where((idx == T - 1)[:, None], before, after)
                q_ref = s * (before + after) / g  # (γ·0 + 2s·m_t) / γ': batches regularise toward q = 0
                sol = self._solve(p_wrist[idx], q[idx], q_ref, self.config.solver.max_iters_stream, gamma=g)
                q[idx], cost[idx], converged[idx] = sol.q, sol.cost, sol.converged
                iterations[idx] += sol.iterations
        return BatchResult(qpos=q, cost=cost, iterations=iterations, converged=converged)

    def to_wrist_keypoints(self, keypoints, *, frame: Frame, landmarks: Landmarks, image_size=None):
        """Validate and convert to (T, 21, 3) float64 metres in the human wrist frame; and ``single``."""
        return read_hand(keypoints, self.config.hand, frame=frame, landmarks=landmarks, image_size=image_size)

    def targets(self, p_wrist, q_ref) -> Targets:
        """Targets for p_wrist (T, 21, 3) and q_ref (T, N), as numpy arrays or as tensors, like the input."""
        vectors = self._vectors_np if isinstance(p_wrist, np.ndarray) else self.vectors
        return build_targets(p_wrist, vectors, self.config.objective, q_ref)

    def _starts(self, k: int) -> np.ndarray:
        """k start poses (k, N): the rest pose, then poses spread evenly across the joint ranges."""
        frac = np.linspace(0.15, 0.85, k - 1)[:, None]
        return np.concatenate([self.q_rest, self.lower + frac * (self.upper - self.lower)], 0)

    def _solve(
        self, p_wrist: np.ndarray, q0: np.ndarray, q_ref: np.ndarray, max_iters: int, gamma: float | None = None
    ) -> _Solution:
        """p_wrist (B, 21, 3), q0 and q_ref (B or 1, N) → the solution, numpy, on the chosen backend; ``gamma``
        replaces the regularisation weight (the trajectory mode's coupling)."""
        objective = self.objective if gamma is None else self._objective_with(gamma)
        B = p_wrist.shape[0]
        q0 = np.broadcast_to(q0, (B, q0.shape[-1]))
        q_ref = np.broadcast_to(q_ref, (B, q0.shape[-1]))
        if self.backend == "compiled":
            targets = self.targets(p_wrist, q_ref)
            sol = _Solution(
                *solve_compiled(self._packed, targets, q0, objective.params, self.config.solver, max_iters)
            )
        else:
            def tensor(x):
                return torch.tensor(x, dtype=self.dtype, device=self.device)

            targets = self.targets(tensor(p_wrist), tensor(q_ref))
            res = solve(
                lambda q: objective.derivatives(q, targets),
                tensor(q0),
                self.model.lower,
                self.model.upper,
                self.config.solver,
                max_iters,
            )
            sol = _Solution(
                *(x.cpu().numpy() for x in (res.q.double(), res.cost.double(), res.iterations, res.converged))
            )
        return _finite(sol, q0)
