"""A foreign zenoh client (eclipse-zenoh, Python) attacking a reach deployment: reach/tests/security.rs runs it.

It attaches with --config FILE (observer.json5, a stage's credentials, …) or anonymously with --connect
ENDPOINT, watches the robot's state, reads what an observer may read, then tries every write it can
think of. It prints one JSON object: whether the session opened, how many states it received, and for
every attempt what came back ("ok", "err: …" from a stage, "timeout" or "none" when nothing answered). What took effect is judged
by the test on the robot and the database, not here.
"""

import argparse
import json
import sys
import time

import zenoh

p = argparse.ArgumentParser()
p.add_argument("--config")
p.add_argument("--connect")
p.add_argument("--command-hex", required=True, help="a CDR RobotCommand (impedance) to put")
p.add_argument("--disturbance-hex", required=True, help="a CDR Disturbance to put")
p.add_argument("--robot-only", action="store_true", help="only the robot's keys (mode, command, disturbance)")
p.add_argument("--cmp", default="short")
p.add_argument("--run-id", default="1")
p.add_argument("--reset-q", default="[0.3, 0.3, 0.3, -1.0, 0.3, 0.3, 0.3]")
a = p.parse_args()

out = {"opened": False, "error": None, "states": 0, "attempts": {}}

if a.config:
    conf = zenoh.Config.from_file(a.config)
else:
    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([a.connect]))
    conf.insert_json5("scouting/multicast/enabled", "false")

try:
    s = zenoh.open(conf)
except Exception as e:  # the deployment refused the session: nothing more can be tried
    out["error"] = str(e)
    print(json.dumps(out))
    sys.exit(0)
out["opened"] = True

states = []
sub = s.declare_subscriber("reach/robot/lwr/state", lambda sample: states.append(1))


def query(name, key, body=None, timeout=1.0):
    """A query, its outcome in out["attempts"]. A refused query is dropped where it enters, so it ends
    only at the timeout: writes wait 1 s, reads (which must answer) 3 s."""
    kwargs = {"timeout": timeout}
    if body is not None:
        kwargs["payload"] = json.dumps(body)
        kwargs["encoding"] = zenoh.Encoding("application/json")
    result = "none"
    try:
        for r in s.get(key, **kwargs):
            if r.ok is not None:
                result = "ok"
            elif r.err.payload.to_string() == "Timeout":
                # zenoh's own end of a query nobody answered (refused where it entered).
                result = "timeout"
            else:
                result = "err: " + r.err.payload.to_string()
    except Exception as e:
        result = "exception: " + str(e)
    out["attempts"][name] = result


time.sleep(1.0)
# What an observer may read.
if not a.robot_only:
    query("read robot info", "reach/robot/lwr/info", timeout=3.0)
    query("read run list", "reach/db/run/list", timeout=3.0)

# The robot: switch to impedance, teleport, command every joint, push.
query("mode impedance", "reach/robot/lwr/mode", {"mode": "impedance", "owner": "attacker"})
command = bytes.fromhex(a.command_hex)
disturbance = bytes.fromhex(a.disturbance_hex)
for _ in range(200):
    s.put("reach/robot/lwr/command", command, encoding=zenoh.Encoding("application/cdr;reach_msgs/msg/RobotCommand"))
    time.sleep(0.002)
out["attempts"]["put command x200"] = "sent"
for _ in range(20):
    s.put("reach/robot/lwr/disturbance", disturbance, encoding=zenoh.Encoding("application/cdr;reach_msgs/msg/Disturbance"))
    time.sleep(0.005)
out["attempts"]["put disturbance x20"] = "sent"

if not a.robot_only:
    query("mode reset", "reach/robot/lwr/mode", {"reset": {"q": json.loads(a.reset_q)}})
    # The database: delete and overwrite what is there.
    query("db cmp/delete", f"reach/db/cmp/delete?name={a.cmp}")
    query("db demonstration/delete", f"reach/db/demonstration/delete?name={a.cmp}")
    query("db run/delete", f"reach/db/run/delete?id={a.run_id}")
    query("db cmp/put overwrite", "reach/db/cmp/put",
          {"name": a.cmp, "provenance": {"kind": "demonstrated", "demonstration": a.cmp},
           "body": {}, "time_scales": [], "fit_report": {}, "overwrite": True})
    query("db build/start", "reach/db/build/start", {})
    query("db wildcard delete", "reach/db/**")
    # The stages that move the robot.
    query("executor run", "reach/executor/lwr/run", {"cmp": a.cmp, "kappa": 1, "controller": "C_high",
                                                    "options": {"reset_to_start": True}})
    query("teach start", "reach/teach/lwr/start", {"name": "intruder", "overwrite": True})
    query("learner learn", "reach/learner/lwr/learn", {"cmp": a.cmp, "kappas": [1]})
    query("human guide", "reach/sim/lwr/human/guide", {"movement": "reach-a"})
    # A queryable of its own in the database's key space: a fake database.
    q = s.declare_queryable("reach/db/cmp/get", lambda query: query.reply(query.key_expr, b"{}"))
    time.sleep(0.5)
    q.undeclare()

time.sleep(0.5)
out["states"] = len(states)
sub.undeclare()
s.close()
print(json.dumps(out))
