"""The bottle-cap experiment: the Allegro on a moving base unscrews a cap
(``handretarget.sim.bottle``) by finger gaiting
with thumb, index and middle, teleoperated through the joint, Cartesian or hybrid mapping.

The task is planned on the robot's side, the same for every mapping: the base comes down over the bottle
(scripted, the robot arm's part), then each stroke moves the three pads' targets around the cap's axis —
close from ``RHO_OPEN`` to ``RHO_GRIP`` (inside the cap's rubber-soft surface: the squeeze), twist by 2β,
release, return — until the cap has turned ``TARGET_DEG`` or ``TIME_LIMIT_S`` has passed.

The operator (``ExoOperator``: one seed, the same hand, calibration, noise and traits for every mapping) turns
that plan into their own finger motions in two ways, as a person does:
- by eye, before each grasp (``regrasp``): each fingertip is servoed (``FingertipServo``) until the robot pad
  they see is within ``TOLERANCE_M`` of its pre-grasp point, or ``REGRASP_S`` has passed;
- as a practised motion, during the stroke: the plan's pad displacement from the pre-grasp point, carried
  into their hand by their perceived mapping (the servo's rotation and scale), through their own finger IK,
  open loop: nobody servos a fingertip into an object, and the model has no touch.
So a mapping that moves the robot's pads the way the operator believes succeeds; one that does not
(the joint mapping's fingertips follow the human joints, not the fingertips) grasps off the plan.

``scripted`` runs the same plan with the robot's own IK in place of an operator: the physics check that a
competent gait turns the cap and one off the cap does not.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import cache

import numpy as np
import torch

from handretarget.experiments.exo_operator import RATE_HZ, ExoOperator, damped_least_squares
from handretarget.experiments.mappings import MAPPINGS, load
from handretarget.experiments.tapping import robot
from handretarget.human.exoskeleton.calibration import TRACKED
from handretarget.human.exoskeleton.finger import couple
from handretarget.human.grasp_demo import R_WORLD_WRIST
from handretarget.retarget.capabilities import Blended
from handretarget.robot.kinematics import KinematicModel, forward_points
from handretarget.robot.urdf import load_kinematic_model
from handretarget.sim.bottle import Bottle, BottleSpec
from handretarget.sim.hand import SimHand

TARGET_DEG = 360.0
TIME_LIMIT_S = 180.0
# the exoskeleton paper's Table I (its hybrid: joint mapping while the fingers are apart, as ours): successes,
# of, mean s
PAPER_TABLE = {"joint": (2, 7, 125.4), "cartesian": (6, 7, 118.0), "hybrid": (6, 7, 106.0)}
# The grasp in the base frame (whose axes are the robot wrist frame's): the cap's centre, where the three
# pads reach it with their joints away from their limits (thumb joint 12 the nearest), and the pads' angles
# about the cap's axis from base z (along the fingers) toward base y (toward the index): index and middle on
# the far side of the cap, the thumb opposite.
P_BASE_CAP = np.array([0.09, 0.025, 0.03])
PHI = {"thumb": np.pi, "index": np.radians(50.0), "middle": np.radians(-50.0)}
PADS = {"thumb": "link_15.0_tip", "index": "link_3.0_tip", "middle": "link_7.0_tip"}
P_TIP_PAD = (0.0, 0.0, -0.012)  # the pad sphere's centre in its tip link (urdf/make_allegro.py)
JOINTS = {"thumb": slice(12, 16), "index": slice(0, 4), "middle": slice(4, 8)}  # qpos columns
# pad centres from the cap's axis: 12 mm clear of its surface (cap 18 mm + pad 12 mm), 8 mm into it (the squeeze)
RHO_OPEN, RHO_GRIP = 0.042, 0.022
BETA_DEG = 20.0  # half a stroke's twist
# A stroke's segments: (name, seconds at pace 1, ρ from → to, α from → to in units of β); the operator's
# pace U(PACE) divides the durations. Minimum-jerk-like (smoothstep) in between.
STROKE = (
    ("close", 0.6, ("open", "grip"), (-1.0, -1.0)),
    ("twist", 1.5, ("grip", "grip"), (-1.0, 1.0)),
    ("release", 0.5, ("grip", "open"), (1.0, 1.0)),
    ("return", 1.0, ("open", "open"), (1.0, -1.0)),
)
PHASES = ("approach", "regrasp", *(s[0] for s in STROKE))
PACE = (0.8, 1.25)
APPROACH_S, APPROACH_M = 2.0, 0.08  # the base comes down this far, in this time, onto the grasp pose
REGRASP_S = 1.5  # the longest the operator aims before a grasp (the first: + the approach)
TOLERANCE_M = 0.004  # a seen pad error below which they grasp
# Where the operator's fingers start (θ1, θ2, θ3 rad; θ4 = their κ·θ3): a relaxed, slightly flexed hand.
RELAXED = (0.0, 0.3, 0.3)
STEPS_PER_FRAME = 5  # physics steps of 4 ms per 50 Hz frame, so simulated time is frames / RATE_HZ
R_WORLD_BASE = R_WORLD_WRIST  # palm down, fingers along world +x


def p_base_targets(rho: float, alpha: float, offset: np.ndarray | None = None) -> np.ndarray:
    """The pads' centres (3, 3) m in the base frame, TRACKED order, ρ from the cap's axis, the triangle turned
    α rad the way the cap unscrews (about world +z, which is base −x); ``offset`` (3,) shifts the triangle."""
    c = P_BASE_CAP if offset is None else P_BASE_CAP + offset
    phi = np.array([PHI[d] for d in TRACKED]) + alpha
    return c + rho * np.stack([np.zeros(3), np.sin(phi), np.cos(phi)], 1)


def _smooth(u: float) -> float:
    return u * u * (3.0 - 2.0 * u)


@dataclass(frozen=True)
class Pads:
    """The robot's pad centres by forward kinematics, in the base frame."""

    model: KinematicModel
    urdf: str

    def points(self, q: np.ndarray) -> np.ndarray:
        """qpos (N,) → (3, 3) m, TRACKED order."""
        return forward_points(self.model, torch.as_tensor(q, dtype=torch.float64)[None], jacobian=False)[0][0].numpy()

    def ik(self, p_base: np.ndarray, q0: np.ndarray) -> np.ndarray:
        """qpos (N,) putting each pad at ``p_base`` (3, 3), finger by finger, from q0; other joints kept."""
        q, lo, hi = q0.copy(), self.model.lower.numpy(), self.model.upper.numpy()
        for i, digit in enumerate(TRACKED):
            cols = JOINTS[digit]

            def fk(x: np.ndarray, i=i, cols=cols) -> tuple[np.ndarray, np.ndarray]:
                qq = q.copy()
                qq[cols] = x
                p, J, _ = forward_points(self.model, torch.as_tensor(qq)[None])
                return p[0, i].numpy(), J[0, i, :, cols].numpy()

            q[cols] = damped_least_squares(fk, q[cols], p_base[i], lo[cols], hi[cols])
        return q


@cache
def pads() -> Pads:
    config = load("joint").config  # every mapping drives the same URDF
    points = [f"{PADS[d]}@{','.join(map(str, P_TIP_PAD))}" for d in TRACKED]
    model = load_kinematic_model(config.urdf, config.joint_names, "base_link", points, config.held)
    return Pads(model, str(config.urdf))


@dataclass(frozen=True)
class Frame:
    """What a driver is told each frame: the segment, its planned pad centres, and the pads it sees."""

    phase: str
    first: bool  # the segment's first frame
    p_base_plan: np.ndarray  # (3, 3) m
    p_base_pads: np.ndarray  # (3, 3) m, the simulated robot's, as the operator sees them


# A driver: a Frame → the joint command (N,) for the next frame, and whether its regrasp is done
Driver = Callable[[Frame], tuple[np.ndarray, bool]]


@dataclass(frozen=True)
class Trajectory:
    """One trial, per 50 Hz frame."""

    mapping: str
    time_s: np.ndarray  # (T,)
    cap_deg: np.ndarray  # (T,) the cap's turn
    phase: np.ndarray  # (T,) int, index into PHASES
    k: np.ndarray  # (T,) the hybrid's blend (1 = joint); NaN for a mapper without one
    qpos: np.ndarray  # (T, N) rad, as commanded
    error_m: np.ndarray  # (T, 3) each pad's distance to its planned centre (TRACKED order)
    success: bool
    time_to_target_s: float | None  # when the cap first reached TARGET_DEG
    joint_names: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray

    @property
    def twist_share(self) -> float:
        """The share of the cap's final turn gained during the twists; the rest came from fingers pushing it
        while aiming, closing or releasing (the bottle is held, so a poke turns the cap too)."""
        gained = np.diff(self.cap_deg, prepend=0.0)
        return float(gained[self.phase == PHASES.index("twist")].sum() / max(abs(self.cap_deg[-1]), 1e-9))


def _simulate(
    drive: Driver,
    pace: float,
    params,
    q0: np.ndarray,
    *,
    spec: BottleSpec = BottleSpec(),  # noqa: B008 (frozen)
    time_limit_s: float = TIME_LIMIT_S,
    target_deg: float = TARGET_DEG,
    offset: np.ndarray | None = None,
    rho_grip: float = RHO_GRIP,
    record: Callable[[], float] | None = None,
) -> dict[str, np.ndarray]:
    """The scene and the plan around a driver, from the robot at q0 (N,); per-frame arrays (see
    ``Trajectory``). ``offset`` (3,) m shifts the plan's triangle, ``rho_grip`` replaces its grip radius (a
    plan that misses the cap). ``record()``, after each command, gives a number to keep per frame (the
    hybrid's k)."""
    rho = {"open": RHO_OPEN, "grip": rho_grip}
    params = params.model_copy(update={"timestep": 1.0 / (RATE_HZ * STEPS_PER_FRAME)})
    p_world_base = np.array([0.0, 0.0, spec.cap_centre_height]) - R_WORLD_BASE @ P_BASE_CAP
    T_world_base = np.eye(4)
    T_world_base[:3, :3], T_world_base[:3, 3] = R_WORLD_BASE, p_world_base + [0.0, 0.0, APPROACH_M]
    out: dict[str, list] = {k: [] for k in ("cap_deg", "phase", "k", "qpos", "error_m")}
    frames = round(time_limit_s * RATE_HZ)
    with SimHand(pads().urdf, pads().model.joint_names, params, T_world_base=T_world_base) as hand:
        bottle = Bottle(hand.client, np.zeros(3), spec)
        hand.reset(q0)
        beta = np.radians(BETA_DEG)

        def seen() -> np.ndarray:
            p_world = np.stack([hand.link_position(PADS[d], np.asarray(P_TIP_PAD)) for d in TRACKED])
            return (p_world - hand.link_position("base_link")) @ R_WORLD_BASE

        def schedule():
            """(phase, first, planned pads, base height) per frame, forever (regrasps end when the driver says)."""
            p_grasp = p_base_targets(RHO_OPEN, -beta, offset)
            n = round(APPROACH_S * RATE_HZ)
            for i in range(n):
                yield "approach", i == 0, p_grasp, APPROACH_M * (1.0 - _smooth((i + 1) / n))
            while True:
                for i in range(round(REGRASP_S * RATE_HZ)):
                    if (yield "regrasp", i == 0, p_grasp, 0.0):
                        break
                for name, seconds, (g0, g1), (a0, a1) in STROKE:
                    n, r0, r1 = max(1, round(seconds / pace * RATE_HZ)), rho[g0], rho[g1]
                    for i in range(n):
                        u = _smooth((i + 1) / n)
                        yield name, i == 0, p_base_targets(r0 + u * (r1 - r0), beta * (a0 + u * (a1 - a0)), offset), 0.0

        plan, done = schedule(), None
        for _ in range(frames):
            phase, first, p_plan, lift = plan.send(done)
            q, done = drive(Frame(phase, first, p_plan, seen()))
            hand.move_base(p_world_base + [0.0, 0.0, lift])
            hand.drive(q, STEPS_PER_FRAME)
            out["cap_deg"].append(np.degrees(bottle.cap_angle()))
            out["phase"].append(PHASES.index(phase))
            out["k"].append(np.nan if record is None else record())
            out["qpos"].append(q)
            out["error_m"].append(np.linalg.norm(seen() - p_plan, axis=1))
            if out["cap_deg"][-1] >= target_deg:
                break
    return {k: np.array(v) for k, v in out.items()}


class _Scripted:
    """The robot's own IK to the plan: no operator, no mapping."""

    def __init__(self, offset: np.ndarray | None):
        mid = 0.5 * (pads().model.lower + pads().model.upper).numpy()
        self.q = pads().ik(p_base_targets(RHO_OPEN, -np.radians(BETA_DEG), offset), mid)

    def __call__(self, f: Frame) -> tuple[np.ndarray, bool]:
        self.q = pads().ik(f.p_base_plan, self.q)
        return self.q, True


class _Operator:
    """The seeded operator through one mapping (module docstring): servo before a grasp, practised motion
    during a stroke."""

    def __init__(self, op: ExoOperator, mapping: str):
        self.op, self.mapper = op, load(mapping, op)
        self.session = self.mapper.new_session()
        r = robot()  # the perceived mapping: the robot hand's axes read as the operator's own, and a scale
        theta0 = {d: couple(np.r_[RELAXED, 0.0], op.operator.lengths[d]) for d in TRACKED}
        self.servos = {d: op.servo(d, theta0[d], r.R_B3_RW, r.scale) for d in TRACKED}
        self.theta = theta0
        self.k = np.nan
        self.q0 = self._command()
        self._plan: np.ndarray | None = None  # (3, 3) the last frame's planned pad centres, base frame
        self._anchor: np.ndarray | None = None  # the plan where the stroke started
        self._p_B3_anchor: dict[str, np.ndarray] = {}  # the operator's fingertips there, {B3}

    def _command(self) -> np.ndarray:
        state = self.op.state(self.theta)
        if isinstance(self.mapper, Blended):
            self.k = float(self.mapper.blend(state)[0])
        return self.session.retarget(state).qpos

    def __call__(self, f: Frame) -> tuple[np.ndarray, bool]:
        done = False
        if f.phase in ("approach", "regrasp"):
            if f.first:
                for d, servo in self.servos.items():
                    servo.new_target(self.theta[d])
            e_base = f.p_base_pads - f.p_base_plan  # the base frame has the robot wrist frame's axes
            for i, (d, servo) in enumerate(self.servos.items()):
                self.theta[d] = servo.step(e_base[i])
            errors = [s.seen_error() for s in self.servos.values()]
            done = f.phase == "regrasp" and all(e is not None and np.linalg.norm(e) <= TOLERANCE_M for e in errors)
        else:
            if f.phase == STROKE[0][0] and f.first:  # the stroke starts from where the regrasp left the hand
                self._anchor = self._plan
                self._p_B3_anchor = {d: self.op.tip(d, self.theta[d]) for d in TRACKED}
            anchor = self._anchor
            if anchor is None:
                raise RuntimeError("bottle cap: a stroke started before any plan; the phases begin with an approach")
            for i, (d, servo) in enumerate(self.servos.items()):
                p_B3 = self._p_B3_anchor[d] + servo.M @ (f.p_base_plan[i] - anchor[i])
                self.theta[d] = self.op.reach(d, p_B3, self.theta[d])
        self._plan = f.p_base_plan
        return self._command(), done


def _trajectory(name: str, driver, q0, pace, params, record=None, **options) -> Trajectory:
    target = options.get("target_deg", TARGET_DEG)
    a = _simulate(driver, pace, params, q0, record=record, **options)
    reached = np.flatnonzero(a["cap_deg"] >= target)
    names = pads().model.joint_names
    return Trajectory(
        name, np.arange(1, len(a["qpos"]) + 1) / RATE_HZ, a["cap_deg"], a["phase"], a["k"], a["qpos"],
        a["error_m"], bool(reached.size), float((reached[0] + 1) / RATE_HZ) if reached.size else None,
        tuple(names), pads().model.lower.numpy(), pads().model.upper.numpy(),
    )  # fmt: skip


def scripted(offset: np.ndarray | None = None, **options) -> Trajectory:
    """The plan by the robot's own IK (pace 1), the triangle shifted by ``offset`` (3,) m in the base frame;
    ``options``: ``time_limit_s``, ``target_deg``, ``spec``, ``rho_grip``."""
    driver = _Scripted(offset)
    params = load("joint").config.sim
    return _trajectory("scripted", driver, driver.q, 1.0, params, offset=offset, **options)


def trajectory(seed: int, mapping: str, **options) -> Trajectory:
    """One trial: operator ``seed`` through ``mapping`` (a key of ``MAPPINGS``); ``options``: ``time_limit_s``,
    ``target_deg``, ``spec``."""
    op = ExoOperator(seed)
    pace = float(op.rng.uniform(*PACE))  # drawn after the servo traits, the same whichever mapping runs
    driver = _Operator(op, mapping)
    return _trajectory(mapping, driver, driver.q0, pace, driver.mapper.config.sim, lambda: driver.k, **options)


@dataclass(frozen=True)
class Row:
    mapping: str
    trials: int
    successes: int
    mean_time_s: float | None  # over the successful trials
    mean_cap_deg: float  # the turn reached, over every trial
    twist_pct: float  # % of the final turn gained during the twists (``Trajectory.twist_share``), mean of trials

    @property
    def paper(self) -> tuple[int, int, float] | None:
        """The paper's Table I: successes, volunteers, mean time (s); None for a mapping it did not run."""
        return PAPER_TABLE.get(self.mapping)


def summarise(mapping: str, runs: list[Trajectory]) -> Row:
    """One mapping's row from its trials."""
    times = [r.time_to_target_s for r in runs if r.time_to_target_s is not None]  # the successes
    mean_time = float(np.mean(times)) if times else None
    turned = float(np.mean([r.cap_deg[-1] for r in runs]))
    return Row(mapping, len(runs), len(times), mean_time, turned, 100.0 * float(np.mean([r.twist_share for r in runs])))


def run(trials: int, seed: int = 0, mappings: tuple[str, ...] = tuple(MAPPINGS), **options) -> list[Row]:
    """One row per mapping, over operators ``seed`` … ``seed + trials − 1``; ``options`` as ``trajectory``."""
    return [summarise(m, [trajectory(seed + t, m, **options) for t in range(trials)]) for m in mappings]


def format_table(rows: list[Row]) -> str:
    lines = [
        "| mapping | success | mean time (s) | mean cap turn (°) | turned by twists | paper: success "
        "| paper: mean time (s) |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        time = "—" if r.mean_time_s is None else f"{r.mean_time_s:.1f}"
        wins, of, paper_time = r.paper or ("—", "—", "—")
        lines.append(
            f"| {r.mapping} | {r.successes}/{r.trials} | {time} | {r.mean_cap_deg:.0f} | {r.twist_pct:.0f} % "
            f"| {wins}/{of} | {paper_time} |"
        )
    return "\n".join(lines)
