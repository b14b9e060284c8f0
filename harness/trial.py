"""Algorithm 1 written once against ``Hand``: grasp, then roll ccw and cw until the limits.

No PyBullet, CAN or SQLite here: the controller drives a ``Hand`` and returns a ``TrialRecord``
of plain values, which the runner stores and recognition reads.

Each step (lines 7-20): read a tactile frame; P1, P2 from the distal pads' centroids and the
kinematics (the tip's curvature included); d (eq. 1), G (eqs. 2-3), L1 and L2 (the contacts'
arc displacements on the pads), delta-alpha by eq. (8) and by the rolling estimator; F_i and the
force regulation of d_{i+1}; the next contact points on the circle of diameter d_{i+1} about G
(eqs. 4-5); the friction check (the paper's, and ours with the object's weight on the lower
contact, ``Controller.weigh``) and the workspace check (inverse kinematics of each finger for
the pad point now in contact, within the joint limits, and no contact heading into the last
``edge_margin_m`` of its pad's sensing area, where it could no longer be measured); then move,
or reverse.

The commanded geometry (targets, d for regulation) uses the commanded joint angles at the
measured contact locations: the pads are compliant, so commanding the measured d would let the
grip go. The estimates use the measured angles and the object-surface contact points.
"""

from __future__ import annotations

import time
from collections import deque
from dataclasses import dataclass, field
from datetime import datetime, timezone
from typing import Callable

import numpy as np

from harness import equations as eq
from harness import kinematics, sdh2
from harness.errors import GraspError, HandError
from harness.grasp import run_grasp
from harness.hand import Contact, ContactPair, Hand
from harness.rolling import ContactSample, PoseTracker
from harness.spec import ManipulationSpec, TrialSpec
from harness.tactile import TactileFrame, pack_values

CCW, CW = 1, -1
#: Which way a contact heads on its pad: the mean of its displacements over the last few moves
#: in the current direction (near a pad's edge single steps wobble); below TREND_MIN_M, no way.
TREND_MOVES = 5
TREND_MOVES_MIN = 3
TREND_MIN_M = 5e-5


@dataclass
class StepRecord:
    """One pass of the loop: what was measured, estimated and decided."""

    index: int
    direction: int
    #: "move", "reverse:<friction|weight|workspace|edge|circle|proximal|weak|spike>", or "hold:edge"
    #: (a reversal at a pad edge taken back, ``Controller.into_edge_margin``)
    event: str
    q: np.ndarray  # measured angles (deg)
    q_cmd: np.ndarray  # commanded angles before the step (deg)
    frame: np.ndarray  # 486 uint16 texels, all pads
    p1: np.ndarray  # pad-surface contact points (m), grasp frame
    p2: np.ndarray
    s1: np.ndarray  # object-surface contact points (m)
    s2: np.ndarray
    n1: np.ndarray  # outward pad normals
    n2: np.ndarray
    u1: float  # arc coordinates of the contacts on their pads (m)
    u2: float
    d: float
    l1: float  # signed arc displacement of each contact on its pad since the last step (m)
    l2: float
    delta_alpha: float  # rolling estimator (rad)
    alpha: float
    delta_alpha_paper: float  # eq. (8)
    alpha_paper: float
    force: float
    f1: float
    f2: float
    hand_s: float
    true_pose: tuple[float, float, float] | None  # (x, z, theta) in sim
    target: np.ndarray | None = None  # what was commanded after the step (deg), when it moved
    est_origin: np.ndarray | None = None  # the rolling estimator's object-frame origin (m)
    pad1: str = ""  # the pads carrying the contacts
    pad2: str = ""


@dataclass
class TrialRecord:
    object_name: str
    backend: str
    seed: int
    spec: TrialSpec
    started: str
    status: str = "running"
    message: str = ""
    ended: str = ""
    steps: list[StepRecord] = field(default_factory=list)
    grasp_steps: int = 0
    grasp_force_n: float = 0.0
    reversals: list[tuple[int, str]] = field(default_factory=list)
    #: (step index, finger) of every contact re-established during manipulation.
    regrasps: list[tuple[int, int]] = field(default_factory=list)
    wall_s: float = 0.0
    #: The backend's clock over the trial: simulated time on ``sim``, the wall clock on ``real``.
    hand_s: float = 0.0
    #: What the real hand's controller profiles and frame rate would need (``HandClock``).
    hand_model_s: float = 0.0
    commanded_velocity_deg_s: float = 0.0
    max_joint_speed_deg_s: float | None = None
    #: Pad name -> [row, column] of the cells the pads' frames showed dead (``harness.dead_cells``).
    dead_cells: dict[str, list[list[int]]] = field(default_factory=dict)
    interrupted: bool = False  # Ctrl-C: the caller stores the record, then stops

    @property
    def moves(self) -> int:
        return sum(1 for s in self.steps if s.event == "move")

    @property
    def cycles_completed(self) -> int:
        return len(self.reversals) // 2


#: How far into its edge margin a direction may go on when the other way is blocked
#: (``Controller.into_edge_margin``): half of it, the last row's centre at the default margin.
EDGE_MARGIN_SHARE = 0.5

#: ``Controller.plan``'s reason for a step the paper's friction check allows but the loaded
#: check (the object's weight, ``manipulation.weight_n``) does not. The loaded check judges a
#: trend, the lower contact's friction angle rising as the object turns, and at high tactile
#: noise one frame's contact can jump a cell (a dead cell under it) and the angle 15 deg with it:
#: so a direction ends on the second such step in a row (``Controller.weigh``), not the first,
#: with the reason ``weight`` (the paper's own check's is ``friction``). Measured with
#: ``harness nightly --noise high --seeds 30``: on the first warning the cylinder at seed 4
#: aborted; on the third, three ellipse trials fell as they did without the check.
WEIGHT_WARNING = "weight"
WEIGHT_STRIKES = 2


class Stop(Exception):
    """Raised inside the loop to end a trial with a status ('dropped', 'aborted')."""

    def __init__(self, status: str, message: str):
        super().__init__(message)
        self.status = status


def run_trial(hand: Hand, model, spec: TrialSpec, seed: int = 0,
              on_step: Callable[[StepRecord], None] | None = None) -> TrialRecord:
    """A whole trial: grasp, ccw/cw cycles, release. Never raises for a trial that went wrong:
    the record's status says how it ended ('ok', 'dropped', 'aborted', 'error'). Ctrl-C ends it
    as 'aborted' with ``interrupted`` set, the hand powered off; the caller stores it and stops."""
    record = TrialRecord(model.name, hand.backend, seed, spec, _now())
    start = time.perf_counter()
    clock0 = (hand.time_s(), hand.clock.hand_s)
    try:
        grasp = run_grasp(hand, model, spec)
        record.grasp_steps, record.grasp_force_n = grasp.steps, grasp.contacts.force_n
        hand.let_go()
        Controller(hand, spec, record, on_step).run()
        record.status = "ok"
        _release(hand, spec)
    except Stop as stop:
        record.status, record.message = stop.status, str(stop)
        _release(hand, spec)
    except GraspError as exc:
        record.status, record.message = "error", f"grasp failed: {exc}"
    except KeyboardInterrupt:
        record.status, record.message, record.interrupted = "aborted", "interrupted", True
        hand.power_off()
    except HandError as exc:
        record.status, record.message = "error", str(exc)
        hand.power_off()
    _finish(record, hand, start, clock0)
    return record


def _finish(record: TrialRecord, hand: Hand, start: float, clock0: tuple[float, float]) -> None:
    record.ended = _now()
    record.wall_s = time.perf_counter() - start
    record.hand_s = hand.time_s() - clock0[0]
    record.hand_model_s = hand.clock.hand_s - clock0[1]
    record.commanded_velocity_deg_s = hand.max_commanded_deg_s
    record.max_joint_speed_deg_s = hand.max_joint_speed_deg_s
    record.dead_cells = hand.dead_cells.found()


def _release(hand: Hand, spec: TrialSpec) -> None:
    """Open the fingers back to the preshape (the object is the experimenter's again)."""
    target = hand.last_target
    if target is None:
        return
    proximal, distal = spec.grasp.preshape_deg()
    target[[1, 5]], target[[2, 6]] = proximal, distal
    hand.move(target)


def _now() -> str:
    return datetime.now(timezone.utc).isoformat(timespec="seconds")


class Controller:
    """The manipulation loop (Algorithm 1, lines 6-21)."""

    def __init__(self, hand: Hand, spec: TrialSpec, record: TrialRecord, on_step=None):
        self.hand = hand
        self.spec = spec
        self.m = spec.manipulation
        self.record = record
        self.on_step = on_step
        self.direction = CCW
        self.alpha = 0.0
        self.alpha_paper = 0.0
        self.previous: tuple[ContactSample, ContactSample] | None = None
        self.tracker: PoseTracker | None = None
        self.stuck = 0
        self.weight_strikes = 0  # steps in a row the loaded friction check failed (``weigh``)
        # per finger, per direction: the contact's recent displacements on its pad
        self.trend = {f: {CCW: deque(maxlen=TREND_MOVES), CW: deque(maxlen=TREND_MOVES)} for f in (0, 2)}

    def run(self) -> None:
        for index in range(self.m.max_steps):
            self.step(index)
            if len(self.record.reversals) >= 2 * self.m.cycles:
                return
        raise Stop("aborted", f"no end after {self.m.max_steps} steps")

    def step(self, index: int) -> None:
        hand = self.hand
        frame = hand.read_tactile()
        q = hand.joint_angles()
        q_cmd = hand.last_target
        contacts = hand.contact_points(frame)
        if hand.object_dropped() or (contacts.p1 is None and contacts.p2 is None):
            raise Stop("dropped", "the object left the grasp")
        if not contacts.complete:
            frame, contacts = self.reestablish(index, contacts)
            q, q_cmd = hand.joint_angles(), hand.last_target
        samples = (_sample(contacts.p1), _sample(contacts.p2))
        l1 = l2 = delta = delta_paper = 0.0
        d = eq.distance(contacts.p1.point, contacts.p2.point)
        if self.tracker is None:
            self.tracker = PoseTracker.start(samples[0])
        elif self.previous is not None:
            (a1, a2), (b1, b2) = self.previous, samples
            l1 = b1.u - a1.u if a1.pad == b1.pad else 0.0
            l2 = b2.u - a2.u if a2.pad == b2.pad else 0.0
            delta = self.tracker.advance(a1, a2, b1, b2)
            delta_paper = eq.paper_delta_alpha(l1, l2, d, self.direction)
            last = self.record.steps[-1] if self.record.steps else None
            if last is not None and last.event == "move":  # a reversal moves nothing: its L is noise
                for finger, l in ((0, l1), (2, l2)):
                    self.trend[finger][last.direction].append(l)
        self.alpha += delta
        self.alpha_paper += delta_paper
        self.previous = samples
        step = StepRecord(
            index=index, direction=self.direction, event="", q=q, q_cmd=q_cmd, frame=pack_values(frame.values()),
            p1=contacts.p1.point, p2=contacts.p2.point, s1=samples[0].point, s2=samples[1].point,
            n1=contacts.p1.normal, n2=contacts.p2.normal, u1=samples[0].u, u2=samples[1].u, d=d, l1=l1, l2=l2,
            delta_alpha=delta, alpha=self.alpha, delta_alpha_paper=delta_paper, alpha_paper=self.alpha_paper,
            force=contacts.force_n, f1=contacts.p1.force_n, f2=contacts.p2.force_n, hand_s=hand.time_s(),
            true_pose=_truth(hand), est_origin=self.tracker.origin.copy(), pad1=samples[0].pad, pad2=samples[1].pad,
        )
        target, reason = self.weigh(*self.plan(contacts, q_cmd))
        if target is None and self.stuck and "edge" in (reason, self.record.reversals[-1][1]):
            target, reason = self.into_edge_margin(contacts, q_cmd, reason)
            step.direction = self.direction
        if target is None:
            self.direction = -self.direction
            self.record.reversals.append((index, reason))
            step.event = f"reverse:{reason}"
            self.stuck += 1
            if self.stuck >= 2:
                self.record.steps.append(step)
                raise Stop("aborted", "neither direction can move (both at a limit)")
        else:
            self.stuck = 0
            hand.move(target)
            step.event, step.target = "move", target
        self.record.steps.append(step)
        if self.on_step is not None:
            self.on_step(step)

    def weigh(self, target: np.ndarray | None, reason: str) -> tuple[np.ndarray | None, str]:
        """The step ``plan`` proposes, with the loaded friction check's warning counted: the
        ``WEIGHT_STRIKES``-th warning in a row ends the direction (reason ``weight``)."""
        if reason != WEIGHT_WARNING:
            self.weight_strikes = 0
            return target, reason
        self.weight_strikes += 1
        if self.weight_strikes >= WEIGHT_STRIKES:
            self.weight_strikes = 0
            return None, "weight"
        return target, ""

    def into_edge_margin(self, contacts: ContactPair, q_cmd: np.ndarray, reason: str) -> tuple[np.ndarray | None, str]:
        """Both ways are blocked, one of them only by a pad edge: go that way into the last part
        of ``edge_margin_m`` (down to ``EDGE_MARGIN_SHARE`` of it) rather than end the trial
        stuck. The margin is a precision preference; the contact is still measured there. A
        slipped grasp can leave one way at a pad edge and the other outside the friction cone or
        a part of a step from a joint limit. When the edge was the last reversal's reason, that
        reversal is taken back (its step becomes ``hold:edge``)."""
        back = reason != "edge"  # the edge blocked the way we came from
        if back:
            self.direction = -self.direction
        target, again = self.plan(contacts, q_cmd, EDGE_MARGIN_SHARE * self.m.edge_margin_m)
        if target is None:
            if back:
                self.direction = -self.direction
            return None, reason
        if back:
            self.record.reversals.pop()
            self.record.steps[-1].event = "hold:edge"  # it moved nothing, and the direction did not end
        return target, again

    def reestablish(self, index: int, contacts: ContactPair) -> tuple[TactileFrame, ContactPair]:
        """One finger lost its contact while the other still holds: close that finger until its
        force is back at F^d (``Hand.reestablish``), and turn the other way, since going on
        would roll the contact off again. No rolling step is estimated across the gap (the
        contact landed somewhere new on the object). The object is dropped only when this
        fails, or after ``max_regrasps`` of them."""
        finger = sdh2.FINGER0 if contacts.p1 is None else sdh2.FINGER2
        if len(self.record.regrasps) >= self.m.max_regrasps:
            raise Stop("dropped", f"finger {finger.index} lost its contact again after {self.m.max_regrasps} re-grasps")
        result = self.hand.reestablish(finger, self.spec.grasp, self.m.regrasp_steps)
        if result is None or not result.contacts.complete:
            raise Stop("dropped", f"finger {finger.index} lost its contact and closing it found the object no more")
        self.record.regrasps.append((index, finger.index))
        self.record.reversals.append((index, "contact"))
        self.direction = -self.direction
        self.previous = None
        return result.frame, result.contacts

    def heading(self, finger: int) -> int:
        """Which way the finger's contact heads on its pad in the current direction (+1 towards
        the tip, -1 towards the joint, 0 unknown). Until the direction has a few moves of its
        own, the contact is expected to go back the way it came in the other direction."""
        own, other = self.trend[finger][self.direction], self.trend[finger][-self.direction]
        if len(own) >= TREND_MOVES_MIN:
            mean = sum(own) / len(own)
        elif other:
            mean = -sum(other) / len(other)
        else:
            return 0
        return 0 if abs(mean) < TREND_MIN_M else int(np.sign(mean))

    def pad_warning(self, contacts: ContactPair) -> str:
        """What the pads show before a contact is lost: a finger's force falling far below the
        grip (the contact is rolling off a corner or an edge of the object, or slipping), or a
        force spike (a corner digging in, a second contact). Either ends the direction; only
        after a move in it (the move back is what the reversal is for)."""
        last = self.record.steps[-1] if self.record.steps else None
        if last is None or last.event != "move" or last.direction != self.direction:
            return ""
        weakest = min(contacts.p1.force_n, contacts.p2.force_n)
        if weakest < self.m.contact_min_n:
            return "weak"
        if contacts.force_n > self.m.force_spike_n:
            return "spike"
        return ""

    def plan(self, contacts: ContactPair, q_cmd: np.ndarray, edge_margin_m: float | None = None
             ) -> tuple[np.ndarray | None, str]:
        """Lines 12-15: the next targets, or the reason to reverse."""
        m = self.m
        margin = m.edge_margin_m if edge_margin_m is None else edge_margin_m
        reason = self.pad_warning(contacts)
        if reason:
            return None, reason
        placed = []
        for finger, contact in ((sdh2.FINGER0, contacts.p1), (sdh2.FINGER2, contacts.p2)):
            if contact.pad.layout.part != "distal":
                return None, "proximal"
            lo, hi = contact.pad.layout.u_range
            heading = self.heading(finger.index)
            if (heading > 0 and contact.u > hi - margin) or (heading < 0 and contact.u < lo + margin):
                return None, "edge"
            local, local_normal = (a.ravel() for a in contact.pad.layout.surface(contact.u))
            _, distal = kinematics.finger_links_deg(finger, q_cmd)
            placed.append((finger, local, local_normal, distal.to_grasp(local)))
        p1_cmd, p2_cmd = placed[0][3], placed[1][3]
        d_next = eq.distance(p1_cmd, p2_cmd) + eq.delta_d(contacts.force_n, m.force_min_n, m.force_max_n,
                                                          m.rho_mm / 1000.0)
        nxt = eq.next_contacts(p1_cmd, p2_cmd, d_next, step_angle(m, d_next), self.direction)
        if nxt is None:
            return None, "circle"
        target = q_cmd.copy()
        normals = []
        for (finger, local, local_normal, _), point in zip(placed, nxt):
            current = np.radians((q_cmd[finger.proximal_axis], q_cmd[finger.distal_axis]))
            solution = kinematics.solve_point_ik(finger, local, point, tuple(current))
            if solution is None or not kinematics.within_limits(finger, *solution, margin_deg=m.joint_margin_deg):
                return None, "workspace"
            target[finger.proximal_axis], target[finger.distal_axis] = np.degrees(solution)
            _, distal = kinematics.finger_links(finger, *solution)
            normals.append(distal.rotate(local_normal))
        if not eq.within_friction_cone(normals[0], normals[1], nxt[0], nxt[1], m.mu) \
                and not self.back_into_cone(placed, q_cmd, normals, nxt, contacts.force_n, 0.0):
            return None, "friction"
        if not eq.within_friction_cone(normals[0], normals[1], nxt[0], nxt[1], m.mu, contacts.force_n, m.weight_n) \
                and not self.back_into_cone(placed, q_cmd, normals, nxt, contacts.force_n, m.weight_n):
            return target, WEIGHT_WARNING
        return target, ""

    def back_into_cone(self, placed, q_cmd: np.ndarray, normals, nxt, squeeze_n: float, weight_n: float) -> bool:
        """A step outside the friction cone is still taken when the contacts are outside it
        already and the step brings them back towards it (the larger phi shrinks): after a slip
        has turned the object on the pads, both directions can start outside the cone, and the
        paper's check alone would leave the hand stuck. A step that leaves the cone, or goes
        further out, still ends the direction."""
        now = [kinematics.finger_links_deg(finger, q_cmd)[1].rotate(local_normal)
               for finger, _, local_normal, _ in placed]
        here = (placed[0][3], placed[1][3])
        return _larger_phi(normals, nxt, squeeze_n, weight_n) < _larger_phi(now, here, squeeze_n, weight_n)


def _larger_phi(normals, points, squeeze_n: float, weight_n: float) -> float:
    """The larger of the two contacts' friction angles phi (rad), loaded as the check loads them."""
    return max(eq.worst_friction_angles(normals[0], normals[1], points[0], points[1], squeeze_n, weight_n))


def step_angle(m: ManipulationSpec, d: float) -> float:
    """Delta-alpha^d (rad) for contacts ``d`` (m) apart. With ``step_arc_mm`` set, the step is
    the angle that moves each contact that far round the circle of diameter d (Table III's
    1 deg at d = 80 mm for 0.7 mm), within ``delta_alpha_min_deg``..``delta_alpha_max_deg``: a
    small object then turns by steps the joints can make (1 deg on a 16 mm object is 0.14 mm
    of fingertip travel, below the SDH2's smallest reliable move), a large one by steps that
    keep the contacts' travel per move as on Table II's objects. Else ``delta_alpha_deg``."""
    if m.step_arc_mm <= 0.0 or d <= 0.0:
        return float(np.radians(m.delta_alpha_deg))
    angle = np.degrees(m.step_arc_mm / 1000.0 / (d / 2.0))
    return float(np.radians(np.clip(angle, m.delta_alpha_min_deg, m.delta_alpha_max_deg)))


def _sample(contact: Contact) -> ContactSample:
    return ContactSample(contact.surface, contact.tangent, contact.u, contact.pad.name)


def _truth(hand: Hand) -> tuple[float, float, float] | None:
    pose = hand.object_truth()
    return None if pose is None else (pose.x, pose.z, pose.theta)


def summary(record: TrialRecord) -> dict:
    """The figures a trial is judged by (JSON-ready). The alpha range and error are those of the
    estimator the spec reports (``manipulation.estimator``); both estimators' errors are kept."""
    estimator = record.spec.manipulation.estimator
    rolling = np.array([s.alpha for s in record.steps]) if record.steps else np.zeros(0)
    alpha_paper = np.array([s.alpha_paper for s in record.steps]) if record.steps else np.zeros(0)
    alpha = alpha_paper if estimator == "paper" else rolling
    truth = [s.true_pose for s in record.steps]
    out = {
        "status": record.status,
        "estimator": estimator,
        "steps": record.moves,
        "cycles_completed": record.cycles_completed,
        "reversals": len(record.reversals),
        "reversal_reasons": _reasons(record),
        "regrasps": len(record.regrasps),
        "edge_holds": sum(1 for s in record.steps if s.event == "hold:edge"),
        "alpha_min_deg": _deg(alpha.min()) if alpha.size else None,
        "alpha_max_deg": _deg(alpha.max()) if alpha.size else None,
        "alpha_error_rms_deg": None,
        "alpha_rolling_error_rms_deg": None,
        "alpha_paper_error_rms_deg": None,
        "true_alpha_min_deg": None,
        "true_alpha_max_deg": None,
        "grasp_force_n": round(record.grasp_force_n, 3),
        "wall_s": round(record.wall_s, 3),
        "hand_s": round(record.hand_s, 3),
        "sim_s": round(record.hand_s, 3) if record.backend == "sim" else None,
        "hand_model_s": round(record.hand_model_s, 3),
        "commanded_velocity_deg_s": round(record.commanded_velocity_deg_s, 3),
        "max_joint_speed_deg_s": (None if record.max_joint_speed_deg_s is None
                                  else round(record.max_joint_speed_deg_s, 3)),
        "dead_cells": record.dead_cells,
    }
    if alpha.size and all(t is not None for t in truth):
        true_alpha = np.unwrap(np.array([t[2] for t in truth]))
        true_alpha = true_alpha - true_alpha[0]
        out["alpha_rolling_error_rms_deg"] = _deg(np.sqrt(np.mean((rolling - true_alpha) ** 2)))
        out["alpha_paper_error_rms_deg"] = _deg(np.sqrt(np.mean((alpha_paper - true_alpha) ** 2)))
        out["alpha_error_rms_deg"] = out[f"alpha_{estimator}_error_rms_deg"]
        out["true_alpha_min_deg"] = _deg(true_alpha.min())
        out["true_alpha_max_deg"] = _deg(true_alpha.max())
    return out


def _reasons(record: TrialRecord) -> dict[str, int]:
    """How many directions each reversal condition ended."""
    counts: dict[str, int] = {}
    for _, reason in record.reversals:
        counts[reason] = counts.get(reason, 0) + 1
    return dict(sorted(counts.items()))


def _deg(value: float) -> float:
    return round(float(np.degrees(value)), 3)
