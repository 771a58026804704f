"""An independent client of the robot keys, written from docs/protocol.md alone.

Uses eclipse-zenoh (Python) for the transport and mcap-ros2-support's ROS 2 CDR decoder with the .msg
definition from the docs, so it checks that reach's CDR really is ROS 2 CDR. Prints one JSON line with
what it found; exits non-zero on any failure.
"""
import json
import sys

import zenoh
from mcap_ros2._dynamic import generate_dynamic

ROBOT_STATE_MSG = """
uint64 seq
float64 time
uint8 mode
uint8 hold_reason
float64[] q
float64[] qd
float64[] q_desired
float64[] tau_commanded
float64[] tau_measured
float64[] tau_external
uint8[] limit_flags
uint32 commands_rejected
uint32 commands_late
uint32 commands_missed
"""


def query(session, key, body=None):
    kwargs = {"timeout": 10.0}
    if body is not None:
        kwargs["payload"] = json.dumps(body)
    for reply in session.get(key, **kwargs):
        if reply.ok is not None:
            return True, json.loads(reply.ok.payload.to_bytes()), str(reply.ok.encoding)
        return False, json.loads(reply.err.payload.to_bytes()), str(reply.err.encoding)
    raise SystemExit(f"no reply on {key}")


def main():
    endpoint = sys.argv[1]
    conf = zenoh.Config()
    conf.insert_json5("mode", '"peer"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    decode_state = generate_dynamic("reach_msgs/msg/RobotState", ROBOT_STATE_MSG)["reach_msgs/msg/RobotState"]
    with zenoh.open(conf) as session:
        ok, info, info_enc = query(session, "reach/robot/lwr/info")
        assert ok, info
        ok, status, _ = query(session, "reach/robot/lwr/mode", {"mode": "teach"})
        assert ok and status["mode"] == "teach", status
        ok, err, err_enc = query(session, "reach/robot/lwr/mode", {"mode": "fly"})
        assert not ok and err["kind"] == "bad_request", err
        sub = session.declare_subscriber("reach/robot/lwr/state")
        sample = sub.recv()
        state = decode_state(sample.payload.to_bytes())
        assert state.mode == 1, state.mode  # teach
        assert len(state.q) == len(info["joint_names"]), state.q
        print(json.dumps({
            "joints": len(info["joint_names"]),
            "info_encoding": info_enc,
            "error_encoding": err_enc,
            "error": err["error"],
            "state_encoding": str(sample.encoding),
            "seq": state.seq,
            "q": list(state.q),
        }))


if __name__ == "__main__":
    main()
