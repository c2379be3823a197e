"""Reads what the team wrote for Foxglove with tools that are not the writer's own.

    foxglove_check.py mcap FILE      the MCAP file, with the `mcap` package
    foxglove_check.py live ADDR [SECONDS [SUBPROTOCOL]]
                                     the live view, as a Foxglove WebSocket client that
                                     subscribes to every channel until the server closes,
                                     offering SUBPROTOCOL (default foxglove.sdk.v1; the older
                                     foxglove.websocket.v1 is what Lichtblick offers)

Both decode the protobuf messages with the descriptors the file or the server carries, and
print one JSON object on stdout for the Rust test that runs them to check.
"""

import asyncio
import base64
import json
import struct
import sys

from google.protobuf import descriptor_pb2, descriptor_pool, message_factory

SUBPROTOCOL = "foxglove.sdk.v1"
MESSAGE_DATA = 0x01


def message_class(schema_name, descriptor_set):
    """The protobuf class of `schema_name` from a serialized FileDescriptorSet."""
    files = list(descriptor_pb2.FileDescriptorSet.FromString(descriptor_set).file)
    pool = descriptor_pool.DescriptorPool()
    # Dependencies first, whatever order the set lists them in.
    while files:
        left = []
        for f in files:
            try:
                pool.Add(f)
            except (TypeError, KeyError):
                left.append(f)
        if len(left) == len(files):
            raise ValueError(f"cannot resolve the descriptors of {schema_name}")
        files = left
    return message_factory.GetMessageClass(pool.FindMessageTypeByName(schema_name))


def scene_summary(update):
    """The step of a SceneUpdate, how many primitives each entity has, and how many targets
    it draws green (covered)."""
    steps = set()
    entities = {}
    covered = 0
    for e in update.entities:
        if e.id == "targets":
            covered = sum(1 for c in e.cubes if c.color.g > c.color.r)
        steps.update(kv.value for kv in e.metadata if kv.key == "step")
        entities[e.id] = {
            "frame_id": e.frame_id,
            "cubes": len(e.cubes),
            "spheres": len(e.spheres),
            "texts": len(e.texts),
            "lines": len(e.lines),
            "line_points": sum(len(l.points) for l in e.lines),
        }
    if len(steps) != 1:
        raise ValueError(f"a scene update names steps {sorted(steps)}")
    return int(steps.pop()), entities, covered


def read_mcap(path):
    from mcap.reader import make_reader

    channels = {}
    counts = {}
    scene_steps = []
    scene_covered = []
    last_scene = None
    coverage = []
    logs = []
    classes = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            topic = channel.topic
            channels[topic] = {
                "schema": schema.name,
                "schema_encoding": schema.encoding,
                "message_encoding": channel.message_encoding,
            }
            counts[topic] = counts.get(topic, 0) + 1
            if channel.message_encoding == "protobuf":
                if schema.id not in classes:
                    classes[schema.id] = message_class(schema.name, schema.data)
                decoded = classes[schema.id].FromString(message.data)
                if topic == "/scene":
                    step, entities, covered = scene_summary(decoded)
                    scene_steps.append(step)
                    scene_covered.append(covered)
                    last_scene = entities
                elif topic == "/log":
                    logs.append({"level": decoded.level, "message": decoded.message})
            elif topic == "/coverage":
                coverage.append(json.loads(message.data))
    print(
        json.dumps(
            {
                "has_summary": summary is not None,
                "channels": channels,
                "counts": counts,
                "scene_steps": scene_steps,
                "scene_covered": scene_covered,
                "last_scene": last_scene,
                "coverage": coverage,
                "logs": logs,
            }
        )
    )


async def watch_live(address, seconds, subprotocol=SUBPROTOCOL):
    import websockets

    uri = f"ws://{address}"
    server_name = None
    advertised = {}
    subscribed = {}
    scene_steps = []
    coverage_steps = []
    counts = {}
    async with websockets.connect(uri, subprotocols=[subprotocol], max_size=None) as ws:
        negotiated = ws.subprotocol
        try:
            async with asyncio.timeout(seconds):
                async for frame in ws:
                    if isinstance(frame, str):
                        op = json.loads(frame)
                        if op["op"] == "serverInfo":
                            server_name = op.get("name")
                        elif op["op"] == "advertise":
                            wanted = []
                            for c in op["channels"]:
                                advertised[c["topic"]] = c
                                sid = len(subscribed) + 1
                                subscribed[sid] = c
                                wanted.append({"id": sid, "channelId": c["id"]})
                            if wanted:
                                await ws.send(json.dumps({"op": "subscribe", "subscriptions": wanted}))
                        continue
                    if frame[0] != MESSAGE_DATA:
                        continue
                    sid, _time = struct.unpack_from("<IQ", frame, 1)
                    payload = frame[13:]
                    c = subscribed[sid]
                    counts[c["topic"]] = counts.get(c["topic"], 0) + 1
                    if c["topic"] == "/scene":
                        if "class" not in c:
                            c["class"] = message_class(c["schemaName"], base64.b64decode(c["schema"]))
                        step, _, _ = scene_summary(c["class"].FromString(payload))
                        scene_steps.append(step)
                    elif c["topic"] == "/coverage":
                        coverage_steps.append(json.loads(payload)["step"])
        except (TimeoutError, websockets.ConnectionClosed):
            pass
    channels = {
        t: {"schema": c["schemaName"], "encoding": c["encoding"], "schema_encoding": c.get("schemaEncoding")}
        for t, c in advertised.items()
    }
    print(
        json.dumps(
            {
                "server": server_name,
                "subprotocol": negotiated,
                "channels": channels,
                "counts": counts,
                "scene_steps": scene_steps,
                "coverage_steps": coverage_steps,
            }
        )
    )


def main():
    if len(sys.argv) < 3 or sys.argv[1] not in ("mcap", "live"):
        sys.exit(__doc__)
    if sys.argv[1] == "mcap":
        read_mcap(sys.argv[2])
    else:
        seconds = float(sys.argv[3]) if len(sys.argv) > 3 else 120.0
        subprotocol = sys.argv[4] if len(sys.argv) > 4 else SUBPROTOCOL
        asyncio.run(watch_live(sys.argv[2], seconds, subprotocol))


if __name__ == "__main__":
    main()
