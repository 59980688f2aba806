"""Stopping and damping settings of the batched projected Levenberg–Marquardt solver."""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field


class SolverParams(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    max_iters: int = Field(60, ge=1, description="Cap for a cold start (batch).")
    max_iters_stream: int = Field(50, ge=1, description="Cap for a warm-started streaming solve.")
    xtol: float = Field(1e-6, gt=0, description="Stop when no joint moves more than this (rad).")
    ftol: float = Field(1e-9, gt=0, description="Stop when the cost falls by less than this fraction.")
    gtol: float = Field(1e-10, gt=0, description="Stop when the projected gradient is below this.")
    mu0: float = Field(1e-3, gt=0, description="Initial Marquardt damping, relative to diag(H).")
    mu_max: float = Field(1e6, gt=0, description="Damping at which no descent step is left: a stationary point.")
    trajectory_sweeps: int = Field(
        4, ge=1, description="retarget_batch(trajectory=True): red–black sweeps over the sequence."
    )
    n_starts: int = Field(
        1, ge=1, description="Starts per frame in retarget_batch; the best cost wins. Extra starts are spread "
        "across the joint ranges.",
    )
