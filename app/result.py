"""The library's two results: ``RetargetResult`` for one frame, ``BatchResult`` for T frames. The solver, every
mapper, a session and a stream answer in them; the service's answers and a recording's solver status are
written from them (``handretarget.server.wire``, ``handretarget.record.build``)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, fields

import numpy as np


@dataclass(frozen=True)
class RetargetResult:
    qpos: np.ndarray  # (N,) rad, joint_names order, within limits; filtered when the session filters
    cost: float
    iterations: int
    converged: bool
    qpos_raw: np.ndarray | None = None  # (N,) the solver's answer before the output filter; default qpos

    def __post_init__(self) -> None:
        if self.qpos_raw is None:
            object.__setattr__(self, "qpos_raw", self.qpos)


@dataclass(frozen=True)
class BatchResult:
    qpos: np.ndarray  # (T, N) rad
    cost: np.ndarray  # (T,)
    iterations: np.ndarray  # (T,)
    converged: np.ndarray  # (T,) bool

    def __len__(self) -> int:
        return len(self.qpos)

    def frame(self, t: int) -> RetargetResult:
        return RetargetResult(self.qpos[t], float(self.cost[t]), int(self.iterations[t]), bool(self.converged[t]))

    def take(self, index) -> BatchResult:
        """The frames ``index`` picks (an index array or a slice), in its order."""
        return BatchResult(*(getattr(self, f.name)[index] for f in fields(self)))

    @classmethod
    def concat(cls, parts: Sequence[BatchResult]) -> BatchResult:
        return cls(*(np.concatenate([getattr(p, f.name) for p in parts]) for f in fields(cls)))

    @classmethod
    def stack(cls, results: Sequence[RetargetResult]) -> BatchResult:
        """T one-frame results, in order → one batch (qpos float64)."""
        return cls(
            qpos=np.stack([r.qpos for r in results]).astype(np.float64),
            cost=np.array([r.cost for r in results], dtype=np.float64),
            iterations=np.array([r.iterations for r in results], dtype=np.int64),
            converged=np.array([r.converged for r in results], dtype=bool),
        )
