"""What a run writes into its MCAP log, topic by topic."""
from __future__ import annotations

import copy
import math

import numpy as np
from foxglove_schemas_protobuf.Color_pb2 import Color
from foxglove_schemas_protobuf.CylinderPrimitive_pb2 import CylinderPrimitive
from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
from foxglove_schemas_protobuf.FrameTransforms_pb2 import FrameTransforms
from foxglove_schemas_protobuf.Pose_pb2 import Pose
from foxglove_schemas_protobuf.Quaternion_pb2 import Quaternion
from foxglove_schemas_protobuf.SceneEntity_pb2 import SceneEntity
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from foxglove_schemas_protobuf.Vector3_pb2 import Vector3
from google.protobuf.timestamp_pb2 import Timestamp

from controllers.description.spatial import segment
from controllers.description.urdf import fixed_joints, shapes, urdf
from controllers.stability import virtual_power_flows
from plant_exudyn.plant import Snapshot

from orchestrator.cosim.network import KINDS, RECORD, Message
from orchestrator.cosim.timeline import SAME_INSTANT
from orchestrator.fmi import ports
from orchestrator.log.runlog import RunLog, ns

# where each logged quantity sits in a module's diagnostics (ports.DIAGNOSTICS)
_AT = {name: i for i, name in enumerate(ports.DIAGNOSTICS)}
ESTIMATES = ports.DIAGNOSTICS[_AT["theta_hat_A[1]"]:_AT["d_hat"] + 1]  # θ̂_A, θ̂_C, Î_m, d̂
_ORIGIN = Vector3(x=0.0, y=0.0, z=0.0)  # a joint frame turns about its origin


class Schedule:
    """A topic at a rate on the period grid: due at the first period start at or after each k/rate
    (k counted, not added up), so that it comes at the rate on average (30 Hz at 1 kHz periods:
    every 33 or 34 ms, not every 34). A rate of 0: never."""

    def __init__(self, rate: float):
        self.dt, self.k = (1.0 / rate if rate > 0 else math.inf), 0

    def __call__(self, t: float) -> bool:
        if not self.due(t):
            return False
        self.k = math.floor((t + SAME_INSTANT) / self.dt) + 1
        return True

    def due(self, t: float) -> bool:
        """Whether a call at t would say due (the schedule left as it is)."""
        return t >= self.k * self.dt - SAME_INSTANT


class PeriodRow:
    """The layout of the raw row a period hands to the writer: blocks of n numbers, one per module,
    then every module's diagnostics (n × len(ports.DIAGNOSTICS))."""

    BLOCKS = ("qd", "qd_dot", "q", "qdot", "q_A", "qdot_A", "tau")

    def __init__(self, n: int):
        self.at = {name: slice(i * n, (i + 1) * n) for i, name in enumerate(self.BLOCKS)}
        self.diag = slice(len(self.BLOCKS) * n, None)

    def pack(self, qd, qd_dot, q, qdot, A: np.ndarray, tau, diag: np.ndarray) -> np.ndarray:
        return np.concatenate([qd, qd_dot, q, qdot, A[:, 0], A[:, 1], tau, diag.ravel()])


def snapshot_width(n: int) -> int:
    """A period's snapshot from a block in C: whether /plant and /tf are due at its start, and there the
    plant's q, q̇, θ, θ̇ (θ = q when rigid), the torques it held and its hysteresis sliders (NaN: none)."""
    return 2 + 6 * n


def quaternion(R: np.ndarray) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation matrix (Shepperd's method: the largest diagonal term first)."""
    tr = np.trace(R)
    cands = [tr, R[0, 0], R[1, 1], R[2, 2]]
    i = int(np.argmax(cands))
    if i == 0:
        w = 0.5 * np.sqrt(1 + tr)
        x, y, z = (R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w)
    elif i == 1:
        x = 0.5 * np.sqrt(1 + 2 * R[0, 0] - tr)
        w, y, z = (R[2, 1] - R[1, 2]) / (4 * x), (R[0, 1] + R[1, 0]) / (4 * x), (R[0, 2] + R[2, 0]) / (4 * x)
    elif i == 2:
        y = 0.5 * np.sqrt(1 + 2 * R[1, 1] - tr)
        w, x, z = (R[0, 2] - R[2, 0]) / (4 * y), (R[0, 1] + R[1, 0]) / (4 * y), (R[1, 2] + R[2, 1]) / (4 * y)
    else:
        z = 0.5 * np.sqrt(1 + 2 * R[2, 2] - tr)
        w, x, y = (R[1, 0] - R[0, 1]) / (4 * z), (R[0, 2] + R[2, 0]) / (4 * z), (R[1, 2] + R[2, 1]) / (4 * z)
    return float(x), float(y), float(z), float(w)


def _stamp(t: float) -> Timestamp:
    total = ns(t)
    return Timestamp(seconds=total // 1_000_000_000, nanos=total % 1_000_000_000)


def _cylinder(p0, p1, diameter, rgba) -> CylinderPrimitive:
    """A cylinder from p0 to p1 (in its frame): Foxglove's cylinders stand on their z axis."""
    mid, R, length = segment(p0, p1)
    x, y, z, w = quaternion(R)
    return CylinderPrimitive(pose=Pose(position=Vector3(x=mid[0], y=mid[1], z=mid[2]),
                                       orientation=Quaternion(x=x, y=y, z=z, w=w)),
                             size=Vector3(x=diameter, y=diameter, z=max(length, 1e-3)),
                             bottom_scale=1.0, top_scale=1.0, color=Color(r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]))


class Recorder:
    """The run's side of the log: once per period it hands over the raw numbers (one PeriodRow), the
    period's messages (one block of network.RECORD) and the plant's snapshot when a derived topic is
    due; the records themselves (/joints … /network, the energies, poses and power flows) are made by
    a RecordWriter where the file is written, off the run's path. Field names follow ROS 2's rule
    (lower case) so that any ros2msg reader decodes them."""

    def __init__(self, log: RunLog, sim):
        self.log, self.sim = log, sim
        self.n = sim.n
        self.row = PeriodRow(self.n)
        self.writer = RecordWriter(log, sim, self.row)
        log.helper("rec", self.writer)
        self.tick_topic, self.delivery_topic = self.writer.sensors, self.writer.deliveries
        self._block = np.full((len(RECORD), 4 * self.n), np.nan)  # the period's messages so far
        self._count, self._period = 0, None
        lg = sim.sc.logging
        self.display_due, self.plant_due = Schedule(lg.display_rate), Schedule(lg.plant_rate)
        # (t0) → whether the power flows are due now; they need the plant's accelerations
        self.power_due = Schedule(lg.power_flow_rate if sim.plant.gives_accelerations else 0.0)
        self._scene()
        log.commit()  # the channels and the robot reach the file before any FMU runs

    def _scene(self) -> None:
        """The links as Foxglove primitives, each fixed in its frame (the URDF's visuals)."""
        entities = [SceneEntity(timestamp=_stamp(0.0), frame_id=link, id=f"{link}/{i}", frame_locked=True,
                                cylinders=[_cylinder(s.p0, s.p1, s.diameter, s.rgba)])
                    for i, (link, s) in enumerate((s.link, s) for s in shapes(self.sim.robot))]
        self.log.write_proto("/robot", 0.0, SceneUpdate(entities=entities))
        description = urdf(self.sim.robot)  # the same arm for viewers that draw a URDF posed by /tf
        self.log.attach("robot.urdf", "application/xml", description.encode())
        self.log.write_text("/robot_description", 0.0, description)

    def period(self, t: float, q, qdot, qd, qd_dot, A: np.ndarray, tau: np.ndarray, diag: np.ndarray, plant) -> None:
        self.log.call("rec", "periods", [t], self.row.pack(qd, qd_dot, q, qdot, A, tau, diag).tobytes())
        plant_due, display_due = self.plant_due(t), self.display_due(t)
        if plant_due or display_due:
            self.log.call("rec", "plant", t, plant.snapshot(), plant_due, display_due)

    def due(self, t: float) -> bool:
        """Whether a period starting at t has a record due that a block of periods in C
        (InstantCycle.periods) cannot take: power flows (they need the plant's accelerations), or
        poses and energies where the plant's snapshot is more than its state (hysteresis sliders)."""
        return self.power_due.due(t) or (not self.sim.plant.snapshot_is_state and (self.display_due.due(t) or
                                                                                   self.plant_due.due(t)))

    def snapshots_due(self, ts) -> np.ndarray:
        """Per period start of a block: (/plant due, /tf due), as period() will find them, the schedules
        left as they are (periods() moves them over the periods the block did)."""
        plant, display = copy.copy(self.plant_due), copy.copy(self.display_due)
        return np.array([(plant(t), display(t)) for t in ts], dtype=float).reshape(len(ts), 2)

    def periods(self, first: int, rows: np.ndarray, cycled: int, snapshots: np.ndarray,
                messages: np.ndarray | None = None) -> None:
        """Periods from first whose rows (PeriodRow, one each) and snapshots (snapshot_width) a block in
        C recorded; the first cycled of them completed their cycle, each of those a /network record
        after its own: its messages (a network's: cycled × network.RECORD × 4n), or its ideal network's."""
        ts = (first + np.arange(len(rows))) * self.sim.T
        for t in ts:
            self.plant_due(t), self.display_due(t)
        self.log.call("rec", "periods", ts, rows.tobytes(), first, cycled, snapshots.tobytes(),
                      b"" if messages is None else messages[:cycled].tobytes())

    def power_flows(self, t: float, *motion) -> None:
        """The virtual power flows (41), (42) at step 6 from the cycle's A and C and the true motion."""
        self.log.call("rec", "power", t, *motion)

    def tick(self, t: float, sensors: np.ndarray, tau: np.ndarray) -> None:
        """/sensors: what the controllers read at a slave tick and the torques the plant got there."""
        self.log.write(self.tick_topic, t, np.concatenate([[t], sensors[:, 0], sensors[:, 1], sensors[:, 2], tau]))

    def delivered(self, t: float, k: int, kind: str, values) -> None:
        """/deliveries: a B or D as module controller k (0-based) got it, its values in the order of
        ports.FIELDS; no values (NaN): a B that did not come, where the controller was stepped and
        answered all the same (policy hold). With /sensors, every input of the controllers and every
        instant they were stepped at: a replay elsewhere needs no more."""
        if self.delivery_topic is not None:
            rec = np.full(self.delivery_topic.size, np.nan)
            rec[:3] = t, k + 1, KINDS.index(kind)
            rec[3:3 + len(values)] = values
            self.log.write(self.delivery_topic, t, rec)

    def message(self, msg: Message) -> None:
        """One message of the period, as it happened (every period accounts for each of its 4n once)."""
        if self._count < self._block.shape[1]:
            self._block[:, self._count] = msg.record()
        if self._period is None:
            self._period = msg.period
        self._count += 1

    def messages(self, period: int, block: np.ndarray, at: float | None = None) -> None:
        """All of a period's messages at once, logged at `at` (default: the period's start, where an
        ideal network's cycle has them all)."""
        self.log.call("rec", "network", period, block.tobytes(), at)

    def flush(self, t: float) -> None:
        """At a period's end t: its messages as one /network record, logged at t, when they are all
        known (its `t` field stays the period's start), so that records stay in log-time order; then
        the log's end of period (the periodic flush of the file, a supervised run's batch)."""
        if self._count:
            self.messages(self._period, self._block, t)
            self._block.fill(np.nan)
            self._count, self._period = 0, None
        self.log.end_period(t)


class RecordWriter:
    """The records of a run, made from its raw numbers where the log is written (it pickles: the
    robot, the kinematic chain, the settings and the topics' handles)."""

    def __init__(self, log: RunLog, sim, row: PeriodRow):
        n = self.n = sim.n
        self.T, self.robot, self.chain, self.row = sim.T, sim.robot, sim.chain, row
        self.outputs = sim.plant.outputs_model
        self._fixed = [(f, quaternion(f.R)) for f in fixed_joints(sim.robot)]  # the URDF's constant transforms
        self.lam = sim.sc.controller.lambda_
        self.instant = sim.net.instant.copy()  # an ideal network's cycle (NetworkModel.instant_cycle), times apart
        self._take = None  # periods()' columns, for rows of one width
        self.joints = log.topic("/joints", [("t", 1), ("qd", n), ("qd_dot", n), ("q", n), ("qdot", n),
                                            ("q_measured", n), ("qdot_measured", n), ("error", n)],
                                "vdcsim/msg/Joints")
        # tau: the controllers' command; tau_applied: what the actuators deliver (clipped to the torque limits)
        self.torques = log.topic("/torques", [("t", 1), ("tau", n), ("tau_star", n), ("tau_a", n), ("tau_applied", n)],
                                 "vdcsim/msg/Torques")
        self.adaptation = [log.topic(f"/module{k + 1}/estimates", [("t", 1), ("theta_hat_a", 13), ("theta_hat_c", 13),
                                                                    ("i_m_hat", 1), ("d_hat", 1)],
                                     "vdcsim/msg/Estimates") for k in range(n)]
        self.stability = log.topic("/stability", [("t", 1), ("nu_a", n), ("nu_c", n), ("nu_joint", n), ("nu_m", n),
                                                  ("nu", 1)], "vdcsim/msg/Stability")
        # the link-angle estimate (controller.compliance): τ̄_s, φ̂ = Φ(τ̄_s), δ̂, and the drive damping's
        # give; zeros without them
        self.drive = log.topic("/drive", [("t", 1), ("tau_s_hat", n), ("phi_hat", n), ("delta_hat", n),
                                          ("drive_damping", n)], "vdcsim/msg/DriveEstimate")
        self.plant_topic = log.topic("/plant", [("t", 1), ("kinetic", 1), ("potential", 1), ("total", 1),
                                                ("theta", n), ("deflection", n), ("spring_torque", n),
                                                ("hysteresis_torque", n)],
                                     "vdcsim/msg/Plant")
        self.power_topic = log.topic("/power", [("t", 1), ("p_b", n), ("p_t", n)], "vdcsim/msg/PowerFlows")
        m = 4 * n  # every period accounts for each of its 4n messages once
        self.network_topic = log.topic("/network", [("t", 1), ("period", 1), ("kind", m), ("module", m),
                                                    ("t_send", m), ("t_arrival", m), ("fate", m), ("bits", m)],
                                       "vdcsim/msg/Messages")
        self._period_topics = [self.joints, self.torques, *self.adaptation, self.stability, self.drive]  # in order
        self.sensors = (log.topic("/sensors", [("t", 1), ("q", n), ("qdot", n), ("q_link", n), ("tau", n)],
                                  "vdcsim/msg/Sensors") if sim.sc.logging.sensors else None)
        # kind as in /network (1 B, 3 D); values: B's fields, or D's one and NaN
        self.deliveries = (log.topic("/deliveries", [("t", 1), ("module", 1), ("kind", 1),
                                                     ("values", ports.words("B"))], "vdcsim/msg/Delivery")
                           if sim.sc.logging.sensors else None)

    def periods(self, log: RunLog, ts, raw: bytes, first: int = 0, cycled: int = 0, snapshots: bytes = b"",
                messages: bytes = b"") -> None:
        """The records of periods starting at ts from their rows (PeriodRow) in raw, period by period;
        after a period's own, /plant and /tf where its snapshot (snapshot_width) says so; the first
        cycled of them (numbered from first) then their /network record: their messages (network.RECORD
        × 4n each, a network's), logged at each period's end as the event path logs them, or without
        messages their ideal network's cycle (its messages delivered at the period's start)."""
        ts = np.asarray(ts, dtype=float)
        at, P = self.row.at, len(ts)
        row = np.frombuffer(raw).reshape(P, -1)
        take = self._columns(row.shape[1])
        # every field of every record is a column of [t | the row | e | τ_a | τ applied | ν]
        ext = np.empty((P, take["width"]))
        ext[:, 0], ext[:, 1:1 + row.shape[1]] = ts, row
        tau = row[:, at["tau"]]
        ext[:, take["error"]] = row[:, at["qd"]] - row[:, at["q"]]
        ext[:, take["tau_a"]] = tau - ext[:, take["tau_star"]]
        ext[:, take["applied"]] = self.robot.applied(tau)
        ext[:, take["nu"]] = ext[:, take["nu_m"]].sum(axis=1)
        records = [(topic, ext[:, take[topic.channel]]) for topic in self._period_topics]
        net = []
        if cycled:
            net = np.empty((cycled, self.network_topic.size))
            net[:, 0], net[:, 1] = ts[:cycled], first + np.arange(cycled)
            if messages:
                net[:, 2:] = np.frombuffer(messages).reshape(cycled, -1)
                net = [(self.network_topic, net, ts[:cycled] + self.T)]
            else:
                block = self.instant
                net[:, 2:] = block.ravel()
                m = block.shape[1]
                net[:, 2 + 2 * m:2 + 4 * m] = ts[:cycled, None]  # t_send, t_arrival: the period's start
                net = [(self.network_topic, net)]
        snaps = np.frombuffer(snapshots).reshape(P, -1) if snapshots else np.zeros((P, 2))

        own, network = log.payloads(ts, records), log.payloads(ts, net)  # made once for the whole block
        lo = 0
        for i in np.flatnonzero(snaps[:, :2].any(axis=1)):  # each such period: its own, the plant, its /network
            log.write_payloads(own + network, lo, i)
            log.write_payloads(own, i, i + 1)
            self.plant(log, ts[i], self._snapshot(ts[i], snaps[i]), bool(snaps[i, 0]), bool(snaps[i, 1]))
            log.write_payloads(network, i, i + 1)
            lo = i + 1
        log.write_payloads(own + network, lo, P)

    def _snapshot(self, t: float, snap: np.ndarray) -> Snapshot:
        n = self.n
        q, qdot, theta, theta_dot, tau, sliders = (snap[2 + i * n:2 + (i + 1) * n] for i in range(6))
        return Snapshot(float(t), q, qdot, theta, theta_dot, tau, sliders)

    def _columns(self, width: int) -> dict:
        """Where each period record's fields lie in periods()' extended row, for rows of width (the
        diagnostics in ports.DIAGNOSTICS' order, module by module): by topic channel, and the derived."""
        if self._take is not None and self._take["row"] == width:
            return self._take
        n, at = self.n, self.row.at
        nd = (width - self.row.diag.start) // n

        def col(block):  # a PeriodRow block's columns
            return list(range(1 + at[block].start, 1 + at[block].stop))

        def diag(name):  # one diagnostic of every module
            return [1 + self.row.diag.start + k * nd + _AT[name] for k in range(n)]

        error, tau_a, applied = (list(range(1 + width + i * n, 1 + width + (i + 1) * n)) for i in range(3))
        nu = 1 + width + 3 * n
        take = {"row": width, "width": nu + 1, "error": error, "tau_a": tau_a, "applied": applied, "nu": nu,
                "tau_star": diag("tau_star"), "nu_m": diag("nu_m"),
                self.joints.channel: [0, *range(1 + at["qd"].start, 1 + at["qdot_A"].stop), *error],
                self.torques.channel: [0, *col("tau"), *diag("tau_star"), *tau_a, *applied],
                self.stability.channel: [0, *(c for x in ("nu_A", "nu_C", "nu_joint", "nu_m") for c in diag(x)), nu],
                self.drive.channel: [0, *(c for x in ("tau_s_hat", "phi_hat", "delta_hat", "drive_damping")
                                        for c in diag(x))]}
        for k, topic in enumerate(self.adaptation):
            take[topic.channel] = [0, *(1 + self.row.diag.start + k * nd + _AT[x] for x in ESTIMATES)]
        self._take = take
        return take

    def plant(self, log: RunLog, t, snapshot, plant_due: bool, display_due: bool) -> None:
        if plant_due:
            out = self.outputs.at(snapshot)
            log.write(self.plant_topic, t, np.concatenate([[t, out.kinetic_energy, out.potential_energy,
                                                            out.total_energy], out.theta, out.deflection,
                                                           out.spring_torque, out.hysteresis_torque]))
        if display_due:
            self._poses(log, t, snapshot.q)

    def _poses(self, log: RunLog, t: float, q) -> None:
        """/tf as the URDF's tree: its fixed joints and each joint's turn Rz(q_k) of {A_k} in {C_k}."""
        stamp = _stamp(t)
        tfs = [FrameTransform(timestamp=stamp, parent_frame_id=f.parent, child_frame_id=f.child,
                              translation=Vector3(x=f.p[0], y=f.p[1], z=f.p[2]),
                              rotation=Quaternion(x=x, y=y, z=z, w=w)) for f, (x, y, z, w) in self._fixed]
        for k, qk in enumerate(q, start=1):
            tfs.append(FrameTransform(timestamp=stamp, parent_frame_id=f"C{k}", child_frame_id=f"A{k}",
                                      translation=_ORIGIN,  # explicit: readers such as Rerun require it
                                      rotation=Quaternion(x=0.0, y=0.0, z=math.sin(qk / 2), w=math.cos(qk / 2))))
        log.write_proto("/tf", t, FrameTransforms(transforms=tfs))

    def power(self, log: RunLog, t, q_A, qd, qd_dot, A_Fstar_r, C_Fstar_r, q, qdot, qddot) -> None:
        p_B, p_T = virtual_power_flows(self.chain, self.robot, self.lam, q_A, qd, qd_dot, A_Fstar_r, C_Fstar_r,
                                       q, qdot, qddot)
        log.write(self.power_topic, t, np.concatenate([[t], p_B, p_T]))

    def network(self, log: RunLog, period: int, raw: bytes, at: float | None = None) -> None:
        t0 = period * self.T
        rec = np.frombuffer(raw).reshape(len(RECORD), -1)
        log.write(self.network_topic, t0 if at is None else at, np.concatenate([[t0, period], rec.ravel()]))
