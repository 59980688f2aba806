"""Parameters of the vision-retargeting objective, with the reason for each default.

C(q) = Σ_i [ w(d_i)·‖r_i(q) − f(d_i)·r̂*_i‖² + λ·θ_δ(r_i(q), r*_i) ] + γ‖q‖²  (+ the smoothness term below)

Distances are metres on the human side (d_i = ‖r*_i‖), so ε, c and k are in human metres; η is a robot
distance (it replaces the human one).
"""

from __future__ import annotations

from pydantic import BaseModel, ConfigDict, Field, model_validator


class ObjectiveParams(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid")

    beta: float = Field(1.6, gt=0, description="Human→robot scale. The Allegro is about 1.6× a human hand.")
    epsilon: float = Field(
        0.03, gt=0, description="Human thumb–finger distance (m) under which a finger counts as pinching."
    )
    eta: float = Field(
        0.03, gt=0, description="Robot distance (m) kept between two fingers that both pinch, so they do not collide."
    )
    s_min: float = Field(0.05, ge=0, description="Sigmoid floor: a closed human pinch closes the robot pinch.")
    s_max: float = Field(1.6, gt=0, description="Sigmoid ceiling; equal to beta so f(d) is nearly continuous at ε.")
    k: float = Field(300.0, gt=0, description="Sigmoid slope (1/m): the switch spans about ±1 cm around c.")
    c: float = Field(0.02, ge=0, description="Sigmoid centre (m), inside ε so s(ε) ≈ s_max.")
    lam: float = Field(
        1e-3, ge=0, description="Angle weight (m²/rad): 0.1 rad costs as much as a 1 cm distance error."
    )
    angle_smoothing: float = Field(
        0.01, ge=0, description="δ (rad) in θ_δ = √(θ² + δ²) − δ, which replaces θ: within δ of θ, but smooth "
        "at θ = 0, where the bare angle's kink stalls a Newton solver. 0 gives the bare angle.",
    )
    gamma: float = Field(
        1e-5, ge=0, description="Regularisation (m²/rad²): only breaks ties between equally good postures."
    )
    w_default: float = Field(1.0, gt=0, description="Weight of every vector outside an active pinch.")
    tip_weight: float = Field(
        16.0, gt=0, description="Factor on the weights of the wrist→fingertip vectors (their human side: the wrist "
        "to a fingertip), with each vector's own `weight`. 16: where the fingertips are matters most; 1 is the "
        "paper's objective, every vector alike.",
    )
    pair_weight: float = Field(
        0.25, gt=0, description="Factor on the weights of the finger→thumb (s1) and finger→finger (s2) vectors, in "
        "a pinch and out of it, with each vector's own `weight`. 1: the paper's objective.",
    )
    w_s1: float = Field(
        20.0, gt=0, description="Weight of a pinching finger→thumb vector (S1, d ≤ ε); the paper's 200 closes a "
        "human pinch on the robot at the cost of wrist→tip error and jitter elsewhere.",
    )
    w_s2: float = Field(40.0, gt=0, description="Weight of a finger→finger vector whose fingers both pinch (S2).")
    smoothness: float = Field(
        0.15, ge=0, description="Weight s (m²/rad²) of the smoothness term: streaming (and "
        "retarget_batch(sequence=True), whose runs stream) adds s·‖q_t − q_{t−1}‖² toward the previous answer; "
        "retarget_batch(trajectory=True) minimises s·Σ‖q_{t+1} − q_t‖² over the whole sequence; independent "
        "batch frames have no neighbours. 0.15: 0.1 rad between frames costs as much as 39 mm of error on one "
        "vector. 0: frames solved alone. The paper's is 0.03.",
    )
    # The five weights above, with the vector mapper's default One-Euro filter, were chosen on six hands against
    # dex-retargeting's default output for each (bench/hand_defaults.py, docs/benchmarks.md).

    @model_validator(mode="after")
    def _sigmoid_range(self) -> ObjectiveParams:
        if self.s_min > self.s_max:
            raise ValueError(f"s_min ({self.s_min}) must not exceed s_max ({self.s_max})")
        return self
