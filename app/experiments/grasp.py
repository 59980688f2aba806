"""The grasp suite (the vision paper's Tables 2/3): demonstrate → retarget → drive the simulated hand → lift.

A trial: a human demonstration (``app/human/grasp_demo.py``) with a randomised hand size, keypoint noise and
object pose error is retargeted frame by frame on a streaming session (as in teleoperation, keypoints in the
world frame, so the wrist frame is estimated from noisy keypoints); the simulated hand, palm down on a moving
base, follows the demonstrated wrist path and the retargeted joints. The base is sent to the grasp pose for
the object's *nominal* place; the object actually lies up to a few millimetres off and turned (the error a
real operator and camera make). Success: the object ends ≥ 5 cm above its start and stays ≥ 5 cm up for the
last 2 s. Completion time: from the start of the trial until the object first reaches 5 cm.

How far the operator closes and where the object sits in the hand come from the robot's own kinematics,
the same rule for every object (``GraspSuite.plan``): its width and grasp height are its only inputs.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pybullet as pb

from handretarget.config import load_config
from handretarget.errors import ConfigError, InvalidInput
from handretarget.human.grasp_demo import PHASES_S, R_WORLD_WRIST, grasp_demonstration, synergy
from handretarget.human.hand_model import HandShape, HumanHandModel
from handretarget.retarget.filters import FilterParams
from handretarget.retarget.vector import Retargeter
from handretarget.retarget.vector_config import VectorConfig
from handretarget.sim.contacts import contacts_between
from handretarget.sim.hand import SimHand
from handretarget.sim.objects import ObjectSpec, object_spec, spawn_object


@dataclass(frozen=True)
class Task:
    name: str
    grasp: str  # a grasp_demo synergy
    fingers: int
    objects: tuple[str, ...]


TASKS = (
    Task("four-finger grasp", "power", 4, ("apple", "peach", "building_block", "computer_mouse")),
    Task("three-finger grasp", "tripod", 3, ("plush_toy", "banana")),
    Task("two-finger pinch", "pinch", 2, ("water_bottle", "tissue")),
)
PAPER_SUCCESS = {  # %, the vision paper's Table 3, for comparison in the printed table
    "apple": 100, "peach": 100, "building_block": 90, "computer_mouse": 80,
    "plush_toy": 90, "banana": 100, "water_bottle": 90, "tissue": 60,
}  # fmt: skip
SUCCESS_LIFT_M, HOLD_S = 0.05, 2.0
HAND_LENGTH_M = (0.165, 0.195)  # demonstrators' hand lengths, uniform
POSITION_ERROR_M, YAW_ERROR_RAD = 0.004, np.radians(10.0)  # object pose error: per-axis std, uniform ±
# iid per keypoint and frame; 0.5 mm gives the real recording's jitter (mean |Δ²| of keypoints 1.5 mm and of
# retargeted joints 0.037 rad on shared/fixtures/human_hand_right_wrist_frame.npz; 0.5 mm noise: 1.3 mm, 0.036)
KEYPOINT_NOISE_M = 0.0005
PACE = (0.8, 1.25)  # operators differ in speed: reach, close, settle and lift last their nominal time × U(PACE)
NOMINAL_HAND_LENGTH_M = 0.18
TELEOP_FILTER = FilterParams(kind="lowpass", alpha=0.3)
PALM_GAP_M = 0.005  # the object's top stays this far below the palm
TABLE_CLEARANCE_M = 0.005  # and the pads this far above the table
# the robot's aperture closes this much past the object's width: with position control, the grip force.
# One value for every object, chosen by a sweep over the suite (docs/benchmarks.md).
SQUEEZE_M = 0.045
_WORKING = {"power": ("index", "middle", "ring"), "tripod": ("index", "middle"), "pinch": ("index",)}
# Soft fingertips: a rubber pad touches over a patch a few millimetres across, so it resists twisting about
# the contact normal and rolling, which PyBullet's point contacts do not: an object held by two pads swings
# about the line between them and rolls out. Bullet's spinning and rolling friction are lengths (torque per
# newton of normal force); a 5 mm patch with μ = 1 resists twisting with (2/3)·μ·a ≈ 3 mm, and the pressure
# centre of a rolling soft pad shifts about a millimetre. Measured effect: docs/benchmarks.md.
PAD_SPINNING_FRICTION_M, PAD_ROLLING_FRICTION_M = 0.003, 0.001
PALM_FACE_X = 0.0117  # base frame: the palm's front face (the palm box's +x side)
# R_world_base = R_world_wrist: the robot's wrist frame has the human wrist frame's axes (R_robot_human = I)
R_WORLD_BASE = R_WORLD_WRIST


@dataclass(frozen=True)
class Closing:
    """The robot closing a synergy: K closures, and per closure, base frame, metres."""

    closure: np.ndarray  # (K,) 0 … 1
    opposed: tuple[str, ...]  # (K,) the working finger whose pad is nearest the thumb's: the one it closes onto
    gap: np.ndarray  # (K,) thumb pad to the opposed finger's pad, surface to surface
    middle: np.ndarray  # (K, 3) midpoint of those two pads' centres
    reach: np.ndarray  # (K,) the deepest any working pad (or the thumb's) has gone below the base (along x) up to here
    axis: np.ndarray  # (K, 3) unit vector from the thumb's pad centre to the opposed finger's


def _first_at_most(values: np.ndarray, limit: float) -> int:
    """Index of the first value ≤ limit, or the last index when none is."""
    hits = np.nonzero(values <= limit)[0]
    return int(hits[0]) if hits.size else len(values) - 1


@dataclass(frozen=True)
class TrialResult:
    task: str
    object: str
    seed: int
    success: bool
    time_s: float | None  # to the first frame at ≥ 5 cm; None when never reached
    final_lift_m: float
    hold_contacts: int  # hand-object contact points in the middle of the hold
    hold_force_n: float  # their total normal force


def task_of(object_name: str) -> Task:
    for task in TASKS:
        if object_name in task.objects:
            return task
    raise InvalidInput(f"object: {object_name!r} is in no task; objects: {[o for t in TASKS for o in t.objects]}")


class GraspSuite:
    """Runs trials on one retargeter (a right-hand config on the project's Allegro)."""

    @classmethod
    def load(cls, config: str = "allegro_right_pinch", urdf: str | Path | None = None) -> GraspSuite:
        """A suite on ``config`` with the teleoperation filter (a low-pass on the joints, ``TELEOP_FILTER``):
        unfiltered, keypoint noise makes the fingers tremble (with 2 mm of it every object was shaken loose).
        ``urdf``: another description of the same hand (same joint and link names) in place of the config's,
        e.g. one with the maker's meshes."""
        if urdf is None:
            return cls(Retargeter(load_config(VectorConfig, config, filter=TELEOP_FILTER)))
        try:
            loaded = load_config(VectorConfig, config, filter=TELEOP_FILTER, urdf=Path(urdf).resolve())
        except ConfigError as exc:
            raise ConfigError(f"urdf {str(urdf)!r}: not usable in place of {config!r}'s: {exc}") from exc
        return cls(Retargeter(loaded))

    def __init__(self, retargeter: Retargeter):
        if retargeter.config.hand != "right":
            raise InvalidInput("grasp suite: the demonstrations are right hands; use a right-hand config")
        self.r = retargeter
        self._urdf = retargeter.config.urdf
        self._tips = {v.name: v.links[1] for v in retargeter.config.vectors}
        wrist = retargeter.config.wrist_link
        with SimHand.from_config(retargeter.config) as kin:  # base at the origin
            self.p_base_wrist = kin.link_position(wrist)
        self._closings: dict[str, Closing] = {}

    def _closing(self, grasp: str) -> Closing:
        """The robot closing the synergy, retargeted from the nominal demonstrator (cached per grasp). The
        aperture is measured to the finger the thumb closes onto (the nearest working pad), not to the fingers'
        mean: the robot's thumb sweeps across the palm onto the index, so an object centred on the fingers'
        mean is squeezed from one side by the thumb and the index and pushed out."""
        if grasp not in self._closings:
            model = HumanHandModel(HandShape(hand_length=NOMINAL_HAND_LENGTH_M))
            c = np.linspace(0.0, 1.0, 41)
            q = self.r.retarget_batch(model.keypoints(synergy(grasp, model, c)), frame="wrist").qpos
            links = [self._tips[f"wrist_{f}"] for f in ("thumb", *_WORKING[grasp])]
            by_pose: list[list[np.ndarray]] = []
            with SimHand.from_config(self.r.config) as kin:
                pads = [kin.pad(link) for link in links]
                for qk in q:
                    kin.reset(qk)
                    by_pose.append([kin.link_position(link, p) for link, (p, _) in zip(links, pads, strict=True)])
            centres = np.array(by_pose)  # (K, 1 + fingers, 3): the pad spheres' centres
            radius = np.array([r for _, r in pads])
            gaps = np.linalg.norm(centres[:, 1:] - centres[:, :1], axis=-1) - radius[0] - radius[1:]  # (K, fingers)
            nearest = gaps.argmin(axis=1)
            p_thumb, p_opposed = centres[:, 0], centres[np.arange(len(c)), 1 + nearest]
            self._closings[grasp] = Closing(
                closure=c,
                opposed=tuple(_WORKING[grasp][i] for i in nearest),
                gap=gaps.min(axis=1),
                middle=0.5 * (p_thumb + p_opposed),
                reach=np.maximum.accumulate((centres[..., 0] + radius).max(axis=1)),
                axis=(p_opposed - p_thumb) / np.linalg.norm(p_opposed - p_thumb, axis=-1, keepdims=True),
            )
        return self._closings[grasp]

    def plan(self, grasp: str, spec: ObjectSpec) -> tuple[float, np.ndarray, float]:
        """(closure, p_base_object (3,), yaw): the operator closes until the robot's aperture is the object's
        width less a squeeze; the object's grasp centre goes where the thumb and the finger it opposes touch it
        (their pads' midpoint at the closure whose aperture is the width), but never into the palm, and high
        enough in the hand that no pad has reached the table by the time they touch it (after that the object
        stops them); its grasp axis turned (yaw, world) onto the line from thumb to that finger, as an operator
        turns the hand to an oblong object."""
        k = self._closing(grasp)
        touch = _first_at_most(k.gap, spec.grasp_width)
        end = _first_at_most(k.gap, spec.grasp_width - SQUEEZE_M)
        p = k.middle[touch].copy()
        against_palm = PALM_FACE_X + spec.grasp_width / 2 + PALM_GAP_M
        above_table = k.reach[touch] + TABLE_CLEARANCE_M - spec.grasp_height
        p[0] = max(against_palm, above_table) if grasp == "power" else max(p[0], against_palm, above_table)
        a_world = R_WORLD_BASE @ k.axis[touch]
        yaw = float(np.arctan2(a_world[1], a_world[0])) - (0.0 if spec.grasp_axis == "x" else np.pi / 2)
        return float(k.closure[end]), p, yaw

    @staticmethod
    def _pace(rng: np.random.Generator) -> dict[str, float]:
        """Phase durations: each but the hold (the success criterion's 2 s) scaled by U(PACE)."""
        return {k: v if k == "hold" else v * rng.uniform(*PACE) for k, v in PHASES_S.items()}

    def run_trial(self, object_name: str, seed: int, observer: Callable[[int, int], None] | None = None) -> TrialResult:
        """One trial of a suite object; ``observer(client, frame)``, if given, runs after each frame."""
        spec, task = object_spec(object_name), task_of(object_name)
        rng = np.random.default_rng([seed, list(PAPER_SUCCESS).index(object_name)])
        return self.trial(spec, task, rng, seed, observer)

    def trial(
        self,
        spec: ObjectSpec,
        task: Task,
        rng: np.random.Generator,
        seed: int = 0,
        observer: Callable[[int, int], None] | None = None,
    ) -> TrialResult:
        """One trial of any object spec with any task's grasp; ``seed`` only labels the result."""
        hand_length = rng.uniform(*HAND_LENGTH_M)
        xy_error = rng.normal(0.0, POSITION_ERROR_M, 2)
        yaw = rng.uniform(-YAW_ERROR_RAD, YAW_ERROR_RAD)
        p_world_center = np.array([0.0, 0.0, spec.grasp_height])  # nominal: footprint at the origin
        closure, p_base_object, yaw_nominal = self.plan(task.grasp, spec)
        p_world_base = p_world_center - R_WORLD_BASE @ p_base_object
        p_world_wrist = p_world_base + R_WORLD_BASE @ self.p_base_wrist
        demo = grasp_demonstration(
            task.grasp, closure, p_world_wrist_grasp=p_world_wrist, hand_length=hand_length,
            noise=KEYPOINT_NOISE_M, rng=rng, phases_s=self._pace(rng),
        )  # fmt: skip
        p_world_base_path = p_world_base + (demo.p_world_wrist - p_world_wrist)  # (T, 3): the base follows the wrist
        T_world_base = np.eye(4)
        T_world_base[:3, :3], T_world_base[:3, 3] = R_WORLD_BASE, p_world_base_path[0]
        session = self.r.new_session()
        steps = max(1, round(1.0 / (demo.fps * self.r.config.sim.timestep)))
        lifted: list[float] = []  # m, the object's rise after each frame
        hold_contacts, hold_force = 0, 0.0
        with SimHand.from_config(self.r.config, T_world_base=T_world_base) as hand:
            pads = {self._tips[f"wrist_{f}"] for f in ("thumb", "index", "middle", "ring")}
            for link in (i for i, name in hand.link_names.items() if name in pads):
                pb.changeDynamics(hand.body, link, spinningFriction=PAD_SPINNING_FRICTION_M,
                                  rollingFriction=PAD_ROLLING_FRICTION_M, physicsClientId=hand.client)  # fmt: skip
            pb.createMultiBody(
                0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=hand.client), physicsClientId=hand.client
            )
            body = spawn_object(hand.client, spec, tuple(xy_error), yaw_nominal + yaw)
            z0 = pb.getBasePositionAndOrientation(body, physicsClientId=hand.client)[0][2]
            for k, p_world_kp in enumerate(demo.keypoints):
                q = session.retarget(p_world_kp, frame="world").qpos
                hand.move_base(p_world_base_path[k])
                if k == 0:
                    hand.reset(q)
                hand.drive(q, steps)
                if observer is not None:
                    observer(hand.client, k)
                lifted.append(pb.getBasePositionAndOrientation(body, physicsClientId=hand.client)[0][2] - z0)
                if k == len(demo.keypoints) - round(HOLD_S * demo.fps / 2):
                    contacts = contacts_between(hand.client, hand.body, body, hand.link_names)
                    hold_contacts, hold_force = len(contacts), sum(c.normal_force for c in contacts)
        lifts = np.array(lifted)
        n_hold = round(HOLD_S * demo.fps)
        success = bool((lifts[-n_hold:] >= SUCCESS_LIFT_M).all())
        reached = np.nonzero(lifts >= SUCCESS_LIFT_M)[0]
        time_s = float((reached[0] + 1) / demo.fps) if reached.size else None
        return TrialResult(task.name, spec.name, seed, success, time_s, float(lifts[-1]), hold_contacts, hold_force)


@dataclass(frozen=True)
class Row:
    task: str
    fingers: int
    object: str
    trials: int
    successes: int
    mean_time_s: float | None  # over the successful trials
    paper_success_pct: int

    @property
    def success_pct(self) -> float:
        return 100.0 * self.successes / self.trials


def summarise(results: list[TrialResult]) -> list[Row]:
    """One row per object, in the suite's order (Table 3's)."""
    rows = []
    for task in TASKS:
        for name in task.objects:
            mine = [r for r in results if r.object == name]
            if not mine:
                continue
            times = [r.time_s for r in mine if r.success and r.time_s is not None]
            mean = float(np.mean(times)) if times else None
            wins = sum(r.success for r in mine)
            rows.append(Row(task.name, task.fingers, name, len(mine), wins, mean, PAPER_SUCCESS[name]))
    return rows
