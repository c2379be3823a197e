#!/usr/bin/env python3
"""A ROS 2 robot driver for a robot-node, in the wire format of rmw_zenoh (ROS 2 Jazzy).

It plays what a robot's own ROS 2 stack would publish: its pose (geometry_msgs/PoseStamped
on <ns>/pose) and its detections (vision_msgs/Detection3DArray on <ns>/detections), here
taken from one robot's sensor log (`launch --record-sensors DIR` writes DIR/robot-<id>.jsonl),
line k published in slot k of the team clock and stamped with the time it is published. It
reads what the robot-node decides: the goal (<ns>/goal), the primitive (<ns>/primitive) and
/diagnostics, written as JSON lines to --out with when each step was published.

No ROS install is needed: eclipse-zenoh carries the bytes and rosbags writes the CDR. A real
driver replaces `readings()` with its localization and detector. Keys, attachments and
liveliness tokens follow ros2/rmw_zenoh's docs/design.md; docs/ros2.md is the contract.

    python3 examples/ros2_driver.py --log logs/robot-3.jsonl --robot 3 \
        --connect tcp/127.0.0.1:7447 --epoch-ms E --period-ms 100 --out robot-3.out.jsonl
"""

import argparse
import json
import struct
import sys
import threading
import time

import numpy as np
import xxhash
import zenoh
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

# vision_msgs 4.1 (Jazzy) is not among rosbags' core types: registered from its .msg text.
VISION_MSGS = {
    "vision_msgs/msg/Detection3DArray": "std_msgs/Header header\nDetection3D[] detections\n",
    "vision_msgs/msg/Detection3D": "std_msgs/Header header\nObjectHypothesisWithPose[] results\n"
    "BoundingBox3D bbox\nstring id\n",
    "vision_msgs/msg/ObjectHypothesisWithPose": "ObjectHypothesis hypothesis\n"
    "geometry_msgs/PoseWithCovariance pose\n",
    "vision_msgs/msg/ObjectHypothesis": "string class_id\nfloat64 score\n",
    "vision_msgs/msg/BoundingBox3D": "geometry_msgs/Pose center\ngeometry_msgs/Vector3 size\n",
}

POSE = "geometry_msgs/msg/PoseStamped"
DETECTIONS = "vision_msgs/msg/Detection3DArray"
UINT8 = "std_msgs/msg/UInt8"
DIAGNOSTICS = "diagnostic_msgs/msg/DiagnosticArray"
QOS = "::,10:,:,:,,"  # rclcpp's QoS(10), as rmw_zenoh writes it in a token


def typestore():
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for name, text in VISION_MSGS.items():
        types.update(get_types_from_msg(text, name))
    store.register(types)
    return store


def dds_name(msgtype):
    package, _, name = msgtype.split("/")
    return f"{package}::msg::dds_::{name}_"


def mangle(name):
    return name.replace("/", "%")


class Node:
    """A ROS 2 node as rmw_zenoh declares one: a liveliness token for it and for each of its
    publishers and subscriptions, data keys <domain>/<topic>/<type>/<hash>."""

    def __init__(self, session, store, domain, namespace, name):
        self.session, self.store, self.domain = session, store, domain
        self.namespace, self.name = namespace, name
        self.zid = str(session.info.zid())
        self.next_id = 1
        self.tokens = []
        self._token(0, "NN")

    def resolve(self, topic):
        return topic if topic.startswith("/") else f"{self.namespace.rstrip('/')}/{topic}"

    def _token(self, entity, kind, topic=None):
        key = (f"@ros2_lv/{self.domain}/{self.zid}/0/{entity}/{kind}/%/"
               f"{mangle(self.namespace)}/{mangle(self.name)}")
        if topic is not None:
            name, msgtype = topic
            key += (f"/{mangle(name)}/{dds_name(msgtype)}/"
                    f"{self.store.hash_rihs01(msgtype)}/{QOS}")
        self.tokens.append(self.session.liveliness().declare_token(key))
        return key

    def key(self, topic, msgtype):
        name = self.resolve(topic).strip("/")
        return f"{self.domain}/{name}/{dds_name(msgtype)}/{self.store.hash_rihs01(msgtype)}"

    def publisher(self, topic, msgtype):
        token = self._token(self.next_id, "MP", (self.resolve(topic), msgtype))
        self.next_id += 1
        return Publisher(self, self.session.declare_publisher(self.key(topic, msgtype)),
                         msgtype, token)

    def subscribe(self, topic, msgtype, callback):
        self._token(self.next_id, "MS", (self.resolve(topic), msgtype))
        self.next_id += 1

        def on_sample(sample):
            received_ns = time.time_ns()
            callback(received_ns, self.store.deserialize_cdr(sample.payload.to_bytes(), msgtype))

        return self.session.declare_subscriber(self.key(topic, msgtype), on_sample)


class Publisher:
    def __init__(self, node, publisher, msgtype, token):
        self.node, self.publisher, self.msgtype = node, publisher, msgtype
        # rmw_zenoh's GID: XXH3-128 of the entity's token, low then high half, little-endian.
        self.gid = xxhash.xxh3_128_intdigest(token.encode()).to_bytes(16, "little")
        self.sequence = 0

    def put(self, message):
        self.put_bytes(bytes(self.node.store.serialize_cdr(message, self.msgtype)))

    def put_bytes(self, payload):
        """Puts `payload` as it is (a malformed one too), with rmw_zenoh's attachment."""
        self.sequence += 1
        # The attachment: sequence number, source timestamp (ns), then the GID as zenoh-ext
        # serializes a sequence (its length as one LEB128 byte).
        attachment = struct.pack("<qqB", self.sequence, time.time_ns(), 16) + self.gid
        self.publisher.put(payload, attachment=attachment)


def graph_tokens(session, domain):
    replies = session.liveliness().get(f"@ros2_lv/{domain}/**", timeout=2.0)
    return sorted(str(r.ok.key_expr) for r in replies if r.ok is not None)


def wait_for_tracker(session, node, domain, timeout_s=120.0):
    """Waits until the robot-node's subscriptions to this robot's pose and detections are in
    the ROS graph (as `ros2 topic info` would show them), so that no step is published
    before it listens; returns the graph's tokens then."""
    wanted = [f"/MS/%/{mangle(node.namespace)}/target_tracker/{mangle(node.resolve(t))}/"
              for t in ("pose", "detections")]
    give_up = time.time() + timeout_s
    while True:
        tokens = graph_tokens(session, domain)
        if all(any(w in t for t in tokens) for w in wanted):
            return tokens
        if time.time() > give_up:
            sys.exit(f"no robot-node subscribed to {node.resolve('pose')} within {timeout_s} s")
        time.sleep(0.1)


def readings(log, robot):
    """The robot's readings, a sensor-log line per step."""
    with open(log) as lines:
        for line in lines:
            if line.strip():
                reading = json.loads(line)
                if reading["robot"] == robot:
                    yield reading


class Messages:
    def __init__(self, store, frame):
        self.t, self.frame = store.types, frame

    def header(self, stamp_ns):
        time_type = self.t["builtin_interfaces/msg/Time"]
        stamp = time_type(sec=stamp_ns // 10**9, nanosec=stamp_ns % 10**9)
        return self.t["std_msgs/msg/Header"](stamp=stamp, frame_id=self.frame)

    def pose(self, x, y):
        point = self.t["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)
        level = self.t["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
        return self.t["geometry_msgs/msg/Pose"](position=point, orientation=level)

    def pose_stamped(self, stamp_ns, x, y):
        return self.t[POSE](header=self.header(stamp_ns), pose=self.pose(x, y))

    def detection(self, stamp_ns, kind, ident, x, y):
        t = self.t
        hypothesis = t["vision_msgs/msg/ObjectHypothesis"](class_id=kind, score=1.0)
        with_pose = t["vision_msgs/msg/ObjectHypothesisWithPose"](
            hypothesis=hypothesis,
            pose=t["geometry_msgs/msg/PoseWithCovariance"](
                pose=self.pose(x, y), covariance=np.zeros(36, dtype=np.float64)))
        size = t["geometry_msgs/msg/Vector3"](x=1.0, y=1.0, z=1.0)
        return t["vision_msgs/msg/Detection3D"](
            header=self.header(stamp_ns), results=[with_pose],
            bbox=t["vision_msgs/msg/BoundingBox3D"](center=self.pose(x, y), size=size),
            id=str(ident))

    def detections(self, stamp_ns, reading):
        px, py = reading["pose"]
        found = [("robot", r["id"], r["offset"]) for r in reading["robots"]]
        found += [("target", d["id"], d["offset"]) for d in reading["targets"]]
        # Positions in the map frame: the robot's pose plus each offset.
        items = [self.detection(stamp_ns, kind, ident, px + dx, py + dy)
                 for kind, ident, (dx, dy) in found]
        return self.t[DETECTIONS](header=self.header(stamp_ns), detections=items)


class Misbehaviour:
    """One bad message a step, in turn, each before the step's good ones: what the robot-node
    must skip with a warning naming the topic, and go on deciding."""

    def __init__(self, pose, detections, wrong_type, messages, period_ms):
        self.pose, self.detections, self.wrong_type = pose, detections, wrong_type
        self.messages, self.period_ns = messages, period_ms * 10**6

    def publish(self, step, now, reading):
        x, y = reading["pose"]
        kind = step % 6
        if kind == 0:  # malformed CDR: a pose cut short
            payload = bytes(self.pose.node.store.serialize_cdr(
                self.messages.pose_stamped(now, x, y), POSE))[:30]
            self.pose.put_bytes(payload)
        elif kind == 1:  # another type on the pose topic
            self.wrong_type.put(self.wrong_type.node.store.types[UINT8](data=7))
        elif kind == 2:  # another frame
            message = self.messages.pose_stamped(now, x + 5, y)
            message.header.frame_id = "odom"
            self.pose.put(message)
        elif kind == 3:  # not a number
            self.pose.put(self.messages.pose_stamped(now, float("nan"), y))
        elif kind == 4:  # a stamp an hour ahead
            self.detections.put(self.messages.detections(now + 3600 * 10**9, {
                "pose": reading["pose"], "robots": [], "targets": []}))
        else:  # an old stamp: three slots ago
            self.pose.put(self.messages.pose_stamped(now - 3 * self.period_ns, x + 3, y))


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--log", required=True, help="the robot's sensor log")
    parser.add_argument("--robot", type=int, required=True)
    parser.add_argument("--connect", action="append", required=True,
                        help="a zenoh endpoint, the router's (repeatable)")
    parser.add_argument("--epoch-ms", type=int, required=True, help="the team clock's epoch")
    parser.add_argument("--period-ms", type=int, required=True, help="the team clock's period")
    parser.add_argument("--offset-ms", type=float, default=1.0,
                        help="how far into its slot a step is published")
    parser.add_argument("--domain", type=int, default=0)
    parser.add_argument("--namespace", help="default /robot_<id>")
    parser.add_argument("--frame", default="map")
    parser.add_argument("--steps", type=int, help="play only the log's first STEPS steps")
    parser.add_argument("--out", required=True, help="what the robot-node published, JSON lines")
    parser.add_argument("--graph", help="write the ROS graph's liveliness tokens here once the robot-node is in it")
    parser.add_argument("--misbehave", action="store_true",
                        help="also publish, from step 2 on, one bad message a step (malformed CDR, "
                        "another type, another frame, NaN, a stamp from the future, an old stamp)")
    args = parser.parse_args()
    namespace = args.namespace or f"/robot_{args.robot}"

    config = zenoh.Config()
    config.insert_json5("mode", '"peer"')
    config.insert_json5("connect/endpoints", json.dumps(args.connect))
    config.insert_json5("scouting/multicast/enabled", "false")
    store = typestore()
    messages = Messages(store, args.frame)
    seen, lock = [], threading.Lock()

    def keep(topic):
        def record(received_ns, message):
            with lock:
                seen.append((topic, received_ns, message))
        return record

    with zenoh.open(config) as session:
        node = Node(session, store, args.domain, namespace, "driver")
        pose = node.publisher("pose", POSE)
        detections = node.publisher("detections", DETECTIONS)
        # A second node on the same topic with another type, as a misconfigured stack would.
        wrong = Node(session, store, args.domain, namespace, "wrong").publisher("pose", UINT8)
        bad = Misbehaviour(pose, detections, wrong, messages, args.period_ms)
        subscriptions = [
            node.subscribe("goal", POSE, keep("goal")),
            node.subscribe("primitive", UINT8, keep("primitive")),
            node.subscribe("/diagnostics", DIAGNOSTICS, keep("diagnostics")),
        ]
        # rosbags compiles a type's serializer on its first use: done now, not in slot 0.
        for msgtype, message in ((POSE, messages.pose_stamped(0, 0, 0)),
                                 (DETECTIONS, messages.detections(0, {
                                     "pose": [0, 0], "robots": [],
                                     "targets": [{"id": 0, "offset": [0, 0]}]}))):
            store.serialize_cdr(message, msgtype)
        graph = wait_for_tracker(session, node, args.domain)
        if args.graph:
            with open(args.graph, "w") as out:
                json.dump({"tokens": graph,
                           "hashes": {t: store.hash_rihs01(t)
                                      for t in (POSE, DETECTIONS, UINT8, DIAGNOSTICS)}}, out)
        last = -1
        for reading in readings(args.log, args.robot):
            step = reading["step"]
            if args.steps is not None and step >= args.steps:
                break
            at = (args.epoch_ms + step * args.period_ms + args.offset_ms) / 1000.0
            if time.time() > at + (args.period_ms / 2 - args.offset_ms) / 1000.0:
                # Too late for this step's slot: stamped now, it would play in a later one.
                print(f"step {step}: its slot is half over, not published", file=sys.stderr)
                continue
            time.sleep(max(0.0, at - time.time()))
            now = time.time_ns()
            if args.misbehave and step >= 2:
                bad.publish(step, now, reading)
            pose.put(messages.pose_stamped(now, *reading["pose"]))
            detections.put(messages.detections(now, reading))
            with lock:
                seen.append(("published", time.time_ns(), step))
            last = step
        # The last decisions arrive within their slot.
        end = (args.epoch_ms + (last + 2) * args.period_ms) / 1000.0
        time.sleep(max(0.0, end - time.time()))
        del subscriptions
    with open(args.out, "w") as out:
        for topic, received_ns, message in seen:
            line = {"topic": topic, "received_ns": received_ns}
            if topic == "published":
                line["step"] = message
            elif topic == "goal":
                p = message.pose.position
                line.update(frame=message.header.frame_id, x=p.x, y=p.y,
                            stamp_ns=message.header.stamp.sec * 10**9 + message.header.stamp.nanosec)
            elif topic == "primitive":
                line["primitive"] = int(message.data)
            else:
                for status in message.status:
                    if status.hardware_id != f"robot_{args.robot}":
                        continue
                    line.update(level=int(status.level), name=status.name,
                                values={kv.key: kv.value for kv in status.values})
                if "values" not in line:
                    continue
            out.write(json.dumps(line) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
