"""The solver behind the vector mapper, behind one small object: the torch reference or the compiled kernels.

A backend holds the robot model and vector set where its solver wants them (tensors on a device, or flat
numpy records), builds each frame's targets, solves, and answers in numpy. The vector mapper above it asks
for three things only: a batch of frames (``solve``), one streamed frame pulled toward the previous answer
(``follow``), and warm-started runs of a recording (``solve_runs``). A mapper that builds its rows' targets
itself (the Cartesian mappers: exact fingertip positions and directions) hands them to ``solve_targets``.
"""

from __future__ import annotations

import contextlib
import functools
import logging
from abc import ABC, abstractmethod
from typing import ClassVar, Literal

import numba as nb
import numpy as np
import torch

from handretarget.errors import InvalidInput
from handretarget.objective.cost import VectorObjective
from handretarget.objective.params import ObjectiveParams
from handretarget.objective.targets import Targets, build_targets
from handretarget.result import BatchResult
from handretarget.solver.compiled import KernelModel, forward_points, pack, solve_compiled
from handretarget.solver.compiled_targets import TargetBuilder
from handretarget.solver.lm import solve
from handretarget.solver.params import SolverParams

log = logging.getLogger(__name__)

BackendName = Literal["auto", "torch", "compiled"]
BACKENDS = ("auto", "torch", "compiled")


@contextlib.contextmanager
def _torch_threads_kept():
    """numba's OpenMP layer sets the process's OpenMP thread count when it first starts its pool, and torch
    reads the same count: without this, the first batch solve (or thread query) would change
    ``torch.get_num_threads()``."""
    threads = torch.get_num_threads()
    try:
        yield
    finally:
        if torch.get_num_threads() != threads:
            torch.set_num_threads(threads)


def cpu_threads() -> int:
    """The compiled kernels' thread count: how many warm-started runs a recording splits into by default."""
    with _torch_threads_kept():  # asking numba starts its thread pool
        return nb.get_num_threads()


def keep_finite(sol: BatchResult, q_start: np.ndarray) -> BatchResult:
    """Never hand a NaN to hardware: a non-finite answer keeps its frame's start (B, N), marked failed."""
    bad = ~np.isfinite(sol.qpos).all(-1)
    if not bad.any():
        return sol
    log.warning("%d frame(s) gave a non-finite solution; returning the start pose", int(bad.sum()))
    return BatchResult(np.where(bad[:, None], q_start, sol.qpos), sol.cost, sol.iterations, sol.converged & ~bad)


class Backend(ABC):
    """Solves ``objective`` (its model and vectors on their dtype and device) with ``solver``'s settings."""

    name: ClassVar[str]

    def __init__(self, objective: VectorObjective, solver: SolverParams):
        self.objective, self.solver_params = objective, solver
        self.objective_params: ObjectiveParams = objective.params

    @property
    def default_runs(self) -> int:
        """How many warm-started runs ``solve_runs`` splits a recording into by default."""
        return 1

    @abstractmethod
    def targets(self, p_wrist, q_ref) -> Targets:
        """Targets for p_wrist (B, 21, 3) and q_ref (B, N) in the form this backend solves with."""

    @abstractmethod
    def _solve_targets(self, targets: Targets, q0: np.ndarray, max_iters: int, gamma: float | None) -> BatchResult:
        """Targets of B frames (this backend's form, or numpy), q0 (B, N) → BatchResult; ``gamma`` replaces the
        objective's."""

    def solve_targets(self, targets: Targets, q0: np.ndarray, max_iters: int, gamma: float | None = None):
        """Prebuilt targets of B frames (numpy arrays, ``q_ref`` among them) and q0 (B or 1, N) → the solution."""
        q0 = np.broadcast_to(q0, (targets.weight.shape[0], q0.shape[-1]))
        return keep_finite(self._solve_targets(targets, q0, max_iters, gamma), q0)

    def solve(
        self, p_wrist: np.ndarray, q0: np.ndarray, q_ref: np.ndarray, max_iters: int, gamma: float | None = None
    ) -> BatchResult:
        """p_wrist (B, 21, 3), q0 and q_ref (B or 1, N) → the solution, numpy; ``gamma`` replaces the
        regularisation weight (how the smoothness terms ride on γ‖q − q_ref‖²)."""
        q_ref = np.broadcast_to(q_ref, (p_wrist.shape[0], q0.shape[-1]))
        return self.solve_targets(self.targets(p_wrist, q_ref), q0, max_iters, gamma)

    def follow(self, p_wrist: np.ndarray, q_prev: np.ndarray | None, q_rest: np.ndarray) -> BatchResult:
        """One streamed frame (1, 21, 3), warm-started from the previous answer ``q_prev`` (1, N), or from
        ``q_rest`` when there is none. It minimises C(q) + s·‖q − q_prev‖² (s = ``objective.smoothness``, the
        causal half of the trajectory mode's term), which the solver's γ‖q − q_ref‖² carries as γ' = γ + s,
        q_ref = s·q_prev / γ' (γ regularises toward q = 0). The cost it reports is the solver's, which is
        (γs/γ')‖q_prev‖² (a constant of the frame) below C + s‖q − q_prev‖²."""
        p, max_iters = self.objective_params, self.solver_params.max_iters_stream
        if q_prev is None:
            return self.solve(p_wrist, q_rest, np.zeros_like(q_rest), max_iters)
        g = p.gamma + p.smoothness
        q_ref = p.smoothness * q_prev / g if g > 0 else np.zeros_like(q_prev)
        return self.solve(p_wrist, q_prev, q_ref, max_iters, gamma=g)

    def solve_runs(self, p_wrist: np.ndarray, bounds: np.ndarray, q_rest: np.ndarray) -> BatchResult:
        """The frames (T, 21, 3) as runs ``bounds[r] .. bounds[r+1]``, each frame ``follow``-ing the one
        before it and each run starting from ``q_rest`` (1, N): exactly a streaming session per run."""
        parts = []
        for start, stop in zip(bounds[:-1], bounds[1:], strict=True):
            q_prev = None
            for t in range(start, stop):
                sol = self.follow(p_wrist[t : t + 1], q_prev, q_rest)
                parts.append(sol)
                q_prev = sol.qpos
        return BatchResult.concat(parts)

    @functools.cached_property
    def kernel_model(self) -> KernelModel:
        """The model and vectors as the compiled kernels take them (float64, CPU), built on first use."""
        return pack(self.objective.model, self.objective.vectors)

    def points(self, q: np.ndarray) -> np.ndarray:
        """q (B, N) rad → the model's points (B, P, 3) m, wrist frame, numpy: the kinematics outside a solve
        (a calibration pose, the fingertips a posture gives), by the compiled kernel on either backend."""
        return forward_points(np.ascontiguousarray(q, dtype=np.float64), self.kernel_model)


class TorchBackend(Backend):
    """The batched tensor solver (``handretarget.solver.lm``): the reference, and the path for GPUs."""

    name = "torch"

    def __init__(self, objective: VectorObjective, solver: SolverParams):
        super().__init__(objective, solver)
        self.dtype, self.device = objective.model.lower.dtype, objective.model.lower.device
        self._objectives: dict[float, VectorObjective] = {}  # the same objective with another γ

    def _tensor(self, x):
        """numpy or a tensor → on the model's device; floating values in its dtype (masks stay bool)."""
        t = torch.tensor(x, device=self.device) if isinstance(x, np.ndarray) else x.to(self.device)
        return t.to(self.dtype) if t.is_floating_point() else t

    def targets(self, p_wrist, q_ref) -> Targets:
        """Tensor targets (numpy input is moved onto the model's dtype and device)."""
        if isinstance(p_wrist, np.ndarray):
            p_wrist, q_ref = self._tensor(p_wrist), self._tensor(q_ref)
        return build_targets(p_wrist, self.objective.vectors, self.objective_params, q_ref)

    def _objective_with(self, gamma: float | None) -> VectorObjective:
        if gamma is None:
            return self.objective
        if gamma not in self._objectives:
            params = self.objective_params.model_copy(update={"gamma": gamma})
            self._objectives[gamma] = VectorObjective(self.objective.model, self.objective.vectors, params)
        return self._objectives[gamma]

    def _solve_targets(self, targets, q0, max_iters, gamma):
        objective = self._objective_with(gamma)
        targets = Targets(**{k: self._tensor(v) for k, v in vars(targets).items()})
        res = solve(
            lambda q: objective.derivatives(q, targets),
            self._tensor(q0),
            self.objective.model.lower,
            self.objective.model.upper,
            self.solver_params,
            max_iters,
        )
        parts = (res.q.double(), res.cost.double(), res.iterations, res.converged)
        return BatchResult(*(x.cpu().numpy() for x in parts))


class CompiledBackend(Backend):
    """The numba kernels of ``handretarget.solver.compiled``: the same arithmetic, CPU and float64 only."""

    name = "compiled"

    def __init__(self, objective: VectorObjective, solver: SolverParams):
        super().__init__(objective, solver)
        self.kernel_model = pack(objective.model, objective.vectors)
        self._targets = TargetBuilder(objective.vectors.numpy(), self.objective_params)

    @property
    def default_runs(self) -> int:
        return cpu_threads()

    def targets(self, p_wrist, q_ref) -> Targets:
        return self._targets.build(p_wrist, q_ref)

    def _solve_targets(self, targets, q0, max_iters, gamma):
        with _torch_threads_kept():
            return BatchResult(
                *solve_compiled(
                    self.kernel_model, targets, q0, self.objective_params, self.solver_params, max_iters, gamma=gamma
                )
            )

    def solve_runs(self, p_wrist, bounds, q_rest):
        """The runs in parallel inside the kernel (which keeps a non-finite frame's start, as ``follow``)."""
        q0 = np.broadcast_to(q_rest, (p_wrist.shape[0], q_rest.shape[-1]))
        targets = self.targets(p_wrist, np.zeros_like(q0))
        p, s = self.objective_params, self.solver_params
        with _torch_threads_kept():
            return BatchResult(*solve_compiled(self.kernel_model, targets, q0, p, s, s.max_iters_stream, runs=bounds))


def make_backend(kind: BackendName, objective: VectorObjective, solver: SolverParams) -> Backend:
    """``kind``: "torch" runs the batched tensor solver (any device), "compiled" the numba kernels (CPU,
    float64); "auto" takes compiled where the objective's tensors are float64 on the CPU, torch elsewhere."""
    if kind not in BACKENDS:
        raise InvalidInput(f"backend: {kind!r} is not one of {list(BACKENDS)}")
    lower = objective.model.lower
    compiled_ok = lower.device.type == "cpu" and lower.dtype == torch.float64
    if kind == "compiled" and not compiled_ok:
        raise InvalidInput("backend: 'compiled' runs on the CPU in float64 only")
    if kind == "compiled" or (kind == "auto" and compiled_ok):
        return CompiledBackend(objective, solver)
    return TorchBackend(objective, solver)
