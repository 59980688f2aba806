"""The vector mapper: the weighted vector-distance and vector-angle objective, solved by batched
Levenberg–Marquardt on the torch or the compiled backend.

The problem is built once here (kinematic model, vector set, objective: ``model``, ``vectors``,
``objective``, usable without a solver), apart from solving it (``backend``).
"""

from __future__ import annotations

import logging
from typing import ClassVar

import numpy as np
import torch

from handretarget.config import MapperConfig
from handretarget.errors import InvalidInput
from handretarget.human.state import HandState
from handretarget.objective.cost import VectorObjective
from handretarget.objective.targets import Targets, VectorSet, build_targets
from handretarget.result import BatchResult, RetargetResult
from handretarget.retarget.base import MapperBase
from handretarget.retarget.vector_config import KeepApartSpec, VectorConfig, VectorSpec
from handretarget.robot.kinematics import KinematicModel
from handretarget.robot.urdf import load_kinematic_model, rpy_xyz_matrix
from handretarget.solver.backend import BackendName, cpu_threads, make_backend

log = logging.getLogger(__name__)
FRAME_WARN_DEG = 45.0  # a robot's straight middle finger and the human's, in the robot wrist frame


def _vector_set(config: VectorConfig, link_names: list[str], model: KinematicModel) -> VectorSet:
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
        factor=f64([v.weight * _role_weight(v, config) for v in config.vectors] + [0.0] * len(config.keep_apart)),
        floor=f64([0.0] * n + [k.distance for k in config.keep_apart]),
        floor_weight=f64([0.0] * n + [k.weight for k in config.keep_apart]),
        apart_by=torch.tensor(apart_by, dtype=torch.long),
    )


def _role_weight(v, config: VectorConfig) -> float:
    """The objective's factor for a vector's role: ``tip_weight`` (wrist → a fingertip), ``pair_weight`` (s1, s2)."""
    p = config.objective
    if v.group in ("s1", "s2"):
        return p.pair_weight
    return p.tip_weight if v.wrist_to_fingertip else 1.0


class Retargeter(MapperBase):
    """Human hand keypoints → robot joint angles for one ``mapper: vector`` config."""

    KIND: ClassVar[str] = "vector"
    Config: ClassVar[type[MapperConfig]] = VectorConfig
    config: VectorConfig
    SOLVER_OPTIONS: ClassVar[frozenset[str]] = frozenset({"n_starts", "trajectory", "runs"})

    def __init__(
        self,
        config: VectorConfig,
        dtype: torch.dtype = torch.float64,
        device: str | torch.device = "cpu",
        backend: BackendName = "auto",
    ):
        """``backend``: "torch" runs the batched tensor solver (the reference; any device), "compiled" the
        numba kernels of ``handretarget.solver.compiled`` (CPU, float64, same arithmetic); "auto" takes compiled on
        the CPU and torch elsewhere."""
        self.dtype, self.device = dtype, torch.device(device)
        specs: tuple[VectorSpec | KeepApartSpec, ...] = (*config.vectors, *config.keep_apart)
        link_names = list(dict.fromkeys(link for v in specs for link in v.links))
        model = load_kinematic_model(config.urdf, config.joint_names, config.wrist_link, link_names, config.held)
        self.model = model.to(dtype=dtype, device=self.device)
        self.vectors = _vector_set(config, link_names, model).to(dtype=dtype, device=self.device)
        self.objective = VectorObjective(self.model, self.vectors, config.objective)
        self.backend = make_backend(backend, self.objective, config.solver)
        self._vectors_np = self.vectors.numpy()
        lower, upper = model.lower.numpy().copy(), model.upper.numpy().copy()
        rest = np.zeros(model.n_joints) if config.q_rest is None else np.asarray(config.q_rest, dtype=np.float64)
        self.q_rest = np.clip(rest, lower, upper)[None]  # (1, N)
        super().__init__(config, lower, upper)
        self._warn_if_frames_disagree()

    def _warn_if_frames_disagree(self) -> None:
        """A warning when the robot's wrist→middle-tip vector at its zero pose (clipped into the limits) points
        more than ``FRAME_WARN_DEG`` away from where ``R_robot_human_rpy`` puts the straight human one (+z): a
        wrong palm orientation still "converges", with a cost many times a right one's."""
        rows = [i for i, v in enumerate(self.config.vectors) if v.human == (0, 12)]
        if not rows:
            return
        q = torch.as_tensor(np.clip(0.0, self.lower, self.upper)[None], dtype=self.dtype, device=self.device)
        r = self.objective.robot_vectors(q)[0, rows[0]].cpu().numpy()
        z = self._vectors_np.R_robot_human[:, 2]
        angle = float(np.degrees(np.arccos(np.clip(r @ z / max(np.linalg.norm(r), 1e-12), -1.0, 1.0))))
        if angle > FRAME_WARN_DEG:
            log.warning(
                "%s: at its zero pose the robot's wrist→middle-tip vector is %.0f° from the human wrist frame's middle "
                "finger direction as R_robot_human_rpy maps it: check wrist_link and R_robot_human_rpy "
                "(docs/configs.md)", self.config.name, angle,
            )  # fmt: skip

    def step(self, state: HandState, previous: np.ndarray | None) -> tuple[RetargetResult, np.ndarray]:
        """Warm-started from the previous answer (1, N) and pulled toward it (``Backend.follow``)."""
        sol = self.backend.follow(state.array("keypoints"), previous, self.q_rest)
        return sol.frame(0), sol.qpos

    def solve_batch(
        self, state: HandState, *, n_starts: int | None = None, trajectory: bool = False, runs=None, **options
    ) -> BatchResult:
        """Independent, cold-started frames, the best of ``n_starts`` starts each (default
        ``solver.n_starts``). ``trajectory``: the frames are a recording, solved as one problem with a
        smoothness term coupling neighbouring frames (``objective.smoothness``; see ``_trajectory``), for
        offline datasets."""
        self.refuse_solver_options(options)
        p_wrist = state.array("keypoints")
        T = p_wrist.shape[0]
        K = self.config.solver.n_starts if n_starts is None else n_starts
        if isinstance(K, bool) or not isinstance(K, (int, np.integer)) or K < 1:
            raise InvalidInput(f"n_starts: must be a whole number ≥ 1, got {K!r}")
        if trajectory:
            if runs is not None or K != 1:
                raise InvalidInput("trajectory: solves the whole sequence itself; no sequence, runs or n_starts > 1")
            return self._trajectory(p_wrist)
        if runs is not None:
            raise InvalidInput("runs: only with sequence=True")
        q0 = np.repeat(self._starts(K), T, axis=0)  # start-major: rows k*T .. k*T+T-1
        sol = self.backend.solve(np.tile(p_wrist, (K, 1, 1)), q0, np.zeros_like(q0), self.config.solver.max_iters)
        pick = sol.cost.reshape(K, T).argmin(0) * T + np.arange(T)
        return sol.take(pick)

    def solve_sequence(self, state: HandState, *, runs: int | None = None, **options) -> BatchResult:
        """The recording split into ``runs`` contiguous pieces (default: the backend's, one per CPU thread of
        the compiled kernels, 1 on torch) solved side by side, each frame warm-started from the previous
        one's answer as a streaming session does (no output filter); on a smooth recording that halves the
        iterations of a cold batch."""
        given = sorted(k for k, v in options.items() if v not in (None, False))
        if "trajectory" in given:
            raise InvalidInput("trajectory: solves the whole sequence itself; no sequence, runs or n_starts > 1")
        if given or set(options) - {"n_starts", "trajectory"}:
            raise InvalidInput(f"{', '.join(sorted(options))}: not an option of sequence=True (it takes runs)")
        return self._runs(state.array("keypoints"), runs)

    def _runs(self, p_wrist: np.ndarray, runs: int | None) -> BatchResult:
        T = p_wrist.shape[0]
        R = self.backend.default_runs if runs is None else runs
        if isinstance(R, bool) or not isinstance(R, (int, np.integer)) or R < 1:
            raise InvalidInput(f"runs: must be a whole number ≥ 1, got {R!r}")
        bounds = np.linspace(0, T, min(R, T) + 1).round().astype(np.int64)
        return self.backend.solve_runs(p_wrist, bounds, self.q_rest)

    def _trajectory(self, p_wrist: np.ndarray) -> BatchResult:
        """``retarget_batch(trajectory=True)``: minimise Σ_t C_t(q_t) + s·Σ_t ‖q_{t+1} − q_t‖² over the whole
        sequence, s = ``objective.smoothness``, by red–black block coordinate descent: starting from the
        warm-started sequence solve, each sweep re-solves the even frames, then the odd ones (each half one
        batched solve), with the neighbours held fixed. With them fixed, frame t's part of the sum is
        C_t(q) + s·n_t·‖q − m_t‖² + const (m_t the neighbours' mean, n_t their number); the solver's
        regularisation γ‖q − q_ref‖² carries it as γ' = γ + 2s, q_ref = (γ·q_ref⁰ + 2s·m_t) / γ' — an end
        frame counts its one neighbour twice (γ stays one number for the batch)."""
        start = self._runs(p_wrist, cpu_threads())  # the same runs on both backends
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
                sol = self.backend.solve(p_wrist[idx], q[idx], q_ref, self.config.solver.max_iters_stream, gamma=g)
                q[idx], cost[idx], converged[idx] = sol.qpos, sol.cost, sol.converged
                iterations[idx] += sol.iterations
        return BatchResult(qpos=q, cost=cost, iterations=iterations, converged=converged)

    def targets(self, p_wrist, q_ref) -> Targets:
        """Targets for p_wrist (T, 21, 3) and q_ref (T, N), as numpy arrays or as tensors, like the input."""
        vectors = self._vectors_np if isinstance(p_wrist, np.ndarray) else self.vectors
        return build_targets(p_wrist, vectors, self.config.objective, q_ref)

    def _starts(self, k: int) -> np.ndarray:
        """k start poses (k, N): the rest pose, then poses spread evenly across the joint ranges."""
        frac = np.linspace(0.15, 0.85, k - 1)[:, None]
        return np.concatenate([self.q_rest, self.lower + frac * (self.upper - self.lower)], 0)

