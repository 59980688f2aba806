"""The grasp suite (the vision paper's Tables 2/3): demonstrate → retarget → drive the simulated hand → lift.

A trial: a human demonstration (``app/human/grasp_demo.py``) with a randomised hand size, keypoint noise and
object pose error is retargeted frame by frame on a streaming session (as in teleoperation, keypoints in the
world frame, so the wrist frame is estimated from noisy keypoints); the simulated hand, palm down on a moving
base, follows the demonstrated wrist path and the retargeted joints. The base is sent to the grasp pose for
the object's *nominal* place; the object actually lies up to a few millimetres off and turned (the error a
real operator and camera make). Success: the object ends ≥ 5 cm above its start and stays ≥ 5 cm up for the
last 2 s. Completion time: from the start of the trial until the object first reaches 5 cm.

Where the hand closes, in the base frame, comes from the robot's own kinematics: the retargeted end pose of
the grasp's synergy puts the working fingertips somewhere; the object's centre goes to their mean (power:
their mean across the palm, at the palm's face plus half the object's width).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pybullet as pb

from app.errors import InvalidInput
from app.human.grasp_demo import R_WORLD_WRIST, grasp_demonstration, synergy
from app.human.hand_model import HandShape, HumanHandModel
from app.retarget.retargeter import Retargeter
from app.sim.contacts import contacts_between
from app.sim.hand import SimHand
from app.sim.objects import ObjectSpec, object_spec, spawn_object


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
KEYPOINT_NOISE_M = 0.002
NOMINAL_HAND_LENGTH_M = 0.18
# Added to the planned grasp centre, base frame, per grasp type: found once on calibration objects that are
# not in the suite (bench/grasp_calibration.py), the same for every object of a type.
GRASP_OFFSETS_M = {"power": (0.0, 0.0, 0.0), "tripod": (0.0, 0.0, 0.0), "pinch": (0.0, 0.0, 0.0)}
SQUEEZE_M = 0.015  # the robot's aperture closes this much past the object's width: the grip force
_WORKING = {"power": ("index", "middle", "ring"), "tripod": ("index", "middle"), "pinch": ("index",)}
PALM_FACE_X = 0.0117  # base frame: the palm's front face (the palm box's +x side)
# R_world_base = R_world_wrist: the robot's wrist frame has the human wrist frame's axes (R_robot_human = I)
R_WORLD_BASE = R_WORLD_WRIST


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

    def __init__(self, retargeter: Retargeter, offsets: dict[str, np.ndarray] | None = None):
        if retargeter.config.hand != "right":
            raise InvalidInput("grasp suite: the demonstrations are right hands; use a right-hand config")
        self.r = retargeter
        self.offsets = {g: np.asarray(v, dtype=float) for g, v in (offsets or GRASP_OFFSETS_M).items()}
        self._urdf = retargeter.config.urdf
        self._tips = {v.name: v.links[1] for v in retargeter.config.vectors}
        wrist = retargeter.config.wrist_link
        with SimHand(self._urdf, retargeter.joint_names) as kin:  # base at the origin
            self.p_base_wrist = kin.link_position(wrist)
        self._closings: dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]] = {}

    def _closing(self, grasp: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The robot closing the synergy, retargeted from the nominal demonstrator: closure (K,), robot
        aperture (K,) m (the gap between the thumb's pad and the working fingers' mean pad, surface to
        surface) and the midpoint of the pads' centres (K, 3), base frame."""
        if grasp not in self._closings:
            model = HumanHandModel(HandShape(hand_length=NOMINAL_HAND_LENGTH_M))
            c = np.linspace(0.0, 1.0, 41)
            q = self.r.retarget_batch(model.keypoints(synergy(grasp, model, c)), frame="wrist").qpos
            links = [self._tips[f"wrist_{f}"] for f in ("thumb", *_WORKING[grasp])]
            centres = []
            with SimHand(self._urdf, self.r.joint_names) as kin:
                pads = [kin.pad(link) for link in links]
                for qk in q:
                    kin.reset(qk)
                    centres.append([kin.link_position(link, p) for link, (p, _) in zip(links, pads, strict=True)])
            centres = np.array(centres)  # (K, 1 + fingers, 3): the pad spheres' centres
            fingers = centres[:, 1:].mean(axis=1)
            gap = np.linalg.norm(centres[:, 0] - fingers, axis=-1) - pads[0][1] - pads[1][1]  # surface to surface
            self._closings[grasp] = (c, gap, 0.5 * (centres[:, 0] + fingers))
        return self._closings[grasp]

    def plan(self, grasp: str, spec: ObjectSpec) -> tuple[float, np.ndarray]:
        """(closure, p_base_object (3,)): the operator closes until the robot's aperture is the object's width
        less a squeeze, and the object's grasp centre goes where the thumb and fingers touch it (the midpoint
        at the closure whose aperture is the width), never into the palm."""
        c, width, middle = self._closing(grasp)
        touch = _first_at_most(width, spec.grasp_width)
        closure = float(c[_first_at_most(width, spec.grasp_width - SQUEEZE_M)])
        p = middle[touch] + self.offsets[grasp]
        p[0] = max(p[0], PALM_FACE_X + spec.grasp_width / 2)
        return closure, p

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
        """One trial of any object with any task's grasp (calibration objects too)."""
        hand_length = rng.uniform(*HAND_LENGTH_M)
        xy_error = rng.normal(0.0, POSITION_ERROR_M, 2)
        yaw = rng.uniform(-YAW_ERROR_RAD, YAW_ERROR_RAD)
        p_world_center = np.array([0.0, 0.0, spec.grasp_height])  # nominal: footprint at the origin
        closure, p_base_object = self.plan(task.grasp, spec)
        p_world_base = p_world_center - R_WORLD_BASE @ p_base_object
        p_world_wrist = p_world_base + R_WORLD_BASE @ self.p_base_wrist
        demo = grasp_demonstration(
            task.grasp, closure, p_world_wrist_grasp=p_world_wrist, hand_length=hand_length,
            noise=KEYPOINT_NOISE_M, rng=rng,
        )  # fmt: skip
        T_world_base = np.eye(4)
        T_world_base[:3, :3], T_world_base[:3, 3] = (
            R_WORLD_BASE,
            p_world_base + [0.0, 0.0, demo.p_world_wrist[0, 2] - p_world_wrist[2]],
        )
        session = self.r.new_session()
        steps = max(1, round(1.0 / (demo.fps * self.r.config.sim.timestep)))
        lifts, hold_contacts, hold_force = [], 0, 0.0
        with SimHand(self._urdf, self.r.joint_names, self.r.config.sim, T_world_base=T_world_base) as hand:
            pb.createMultiBody(
                0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=hand.client), physicsClientId=hand.client
            )
            body = spawn_object(hand.client, spec, tuple(xy_error), yaw)
            z0 = pb.getBasePositionAndOrientation(body, physicsClientId=hand.client)[0][2]
            wrist_filtered = demo.keypoints[0, 0]
            first = True
            for k, p_world_kp in enumerate(demo.keypoints):
                q = session.retarget(p_world_kp, frame="world").qpos
                wrist_filtered = p_world_kp[0] if first else 0.5 * wrist_filtered + 0.5 * p_world_kp[0]
                first = False
                hand.move_base(p_world_base + (wrist_filtered - p_world_wrist))
                if k == 0:
                    hand.reset(q)
                hand.drive(q, steps)
                if observer is not None:
                    observer(hand.client, k)
                lifts.append(pb.getBasePositionAndOrientation(body, physicsClientId=hand.client)[0][2] - z0)
                if k == len(demo.keypoints) - round(HOLD_S * demo.fps / 2):
                    contacts = contacts_between(hand.client, hand.body, body, hand.link_names)
                    hold_contacts, hold_force = len(contacts), sum(c.normal_force for c in contacts)
        lifts = np.array(lifts)
        n_hold = round(HOLD_S * demo.fps)
        success = bool((lifts[-n_hold:] >= SUCCESS_LIFT_M).all())
        reached = np.nonzero(lifts >= SUCCESS_LIFT_M)[0]
        time_s = float((reached[0] + 1) / demo.fps) if reached.size else None
        return TrialResult(task.name, spec.name, seed, success, time_s, float(lifts[-1]), hold_contacts, hold_force)
