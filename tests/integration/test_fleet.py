"""Process-level tests of a fleet (issue 19, docs/fleet.md): several chorus-actor processes of
one named system feeding its chorus-learners over real DDS, one domain per test.
Run by ctest: test_fleet.py TEST --bin DIR --work DIR --domain N."""
import json
import os
import re
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chorus_processes import Skip, TestFailure, check, expect_exit, load_json, main, wait_for_log

EXIT_TIMEOUT = 120
SYSTEM = "fleettest"
BATCH_LINE = re.compile(r"fleet batch: actor (\d+) epoch (\d+) seq (\d+) size (\d+)")


def fleet_actor(h, actor_id, *args):
    """Starts chorus-actor ID of the test's system, writing actor.json to out/robotID."""
    name = "robot%d" % actor_id
    return h.start(name, "chorus-actor", "--env", "maze", "--actor-id", actor_id, "--system", SYSTEM,
                   "--out", h.out(name), "--status-period", "0.25", *args)


def fleet_learner(h, tasks, *args):
    """Starts a chorus-learner of the test's system (a fleet: no --actor-id) for `tasks`."""
    return h.start("learner", "chorus-learner", "--task", tasks, "--system", SYSTEM, "--out", h.out("learner"),
                   "--status-period", "0.5", *args)


def test_fleet_equivalence(h):
    """Two actors under the fixed behavior, lossless, and one learner of their system (two
    tasks): each task's θ equals bit for bit an in-process FleetLearner fed the same two streams
    (regenerated from the actors' seeds) in the order the learner logged it learned them. The
    fixed behavior makes each stream independent of every learner, so the streams are known;
    the order is the one thing the network decides, and the learner's log gives it. Negative
    control: the same batches fed one actor after the other give another θ."""
    reference = os.path.join(h.bin_dir, "chorus_fleet_reference")
    if not os.path.exists(reference):
        raise TestFailure("missing " + reference)
    tasks = "goal0,goal3"
    flags = ["--preset", "recommended"]
    p = fleet_learner(h, tasks, "--log-level", "debug", "--publish-every", 300, *flags)
    wait_for_log(p, r"learner [0-9a-f]{16} config", 30, "the learner started")
    seeds = {1: 41, 2: 42}
    # Paced so that both streams run at once and interleave; each waits for the learner.
    actors = [fleet_actor(h, a, "--behavior", "fixed", "--flow", "lossless", "--steps", 12000, "--rate", 6000,
                          "--seed", seed, "--wait-learners", 1) for a, seed in seeds.items()]
    for a in actors:
        expect_exit(a, 0, EXIT_TIMEOUT)
    expect_exit(p, 0, EXIT_TIMEOUT)
    order = [m.groups() for m in BATCH_LINE.finditer(p.text())]
    per_actor = {a: sum(int(o[3]) for o in order if int(o[0]) == a) for a in seeds}
    check(per_actor == {1: 12000, 2: 12000}, "the learner learned %s steps per actor, expected 12000 each" % per_actor)
    switches = sum(1 for x, y in zip(order, order[1:]) if x[0] != y[0])
    check(switches >= 4, "the two streams interleaved only %d times: the test would prove little" % switches)
    got = {}
    for t in tasks.split(","):
        final = load_json(os.path.join(h.out("learner"), t, "final_params.json"))
        check(final["finished_by"] == "end_of_stream", "%s finished by %s" % (t, final["finished_by"]))
        streams = {s["actor_id"]: s["counters"]["transitions_seen"] for s in final["fleet"]["streams"]}
        check(streams == per_actor, "%s's per-actor counts %s differ from its log's %s" % (t, streams, per_actor))
        got[t] = final["theta"]
        gamma = final["gamma"]  # the actors' (EnvSpec), as the learner took it

    def replay(lines, name):
        path = os.path.join(h.work, name)
        with open(path, "w") as f:
            f.write("".join(" ".join(o) + "\n" for o in lines))
        run = subprocess.run([reference, "--actors", ",".join("%d:%d" % kv for kv in seeds.items()), "--order", path,
                              "--tasks", tasks, "--spec-gamma", repr(gamma), *flags], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             timeout=120)
        check(run.returncode == 0, "chorus_fleet_reference failed (%d): %s" % (run.returncode, run.stderr[-2000:]))
        return json.loads(run.stdout)

    same = replay(order, "order.txt")
    check(same["batches"] == len(order), "the reference learned %d of %d batches" % (same["batches"], len(order)))
    for t in got:
        check(same["theta"][t] == got[t], "%s: θ differs from the in-process reference fed the logged order" % t)
    one_after_other = replay(sorted(order, key=lambda o: (int(o[0]), int(o[2]))), "sequential.txt")
    for t in got:
        check(one_after_other["theta"][t] != got[t], "%s: the sequential order gives the same θ: the comparison "
              "does not depend on the order, the test proves nothing" % t)
    print("%d batches, %d switches between the streams; θ of %s (%d values each) identical to the in-process "
          "reference; one actor after the other differs" % (len(order), switches, tasks, len(got["goal0"])))


def learner_step(p):
    """The learner's last logged step (the steps received from every actor)."""
    steps = re.findall(r"\] step (\d+) ", p.text())
    return int(steps[-1]) if steps else 0


def wait_until(condition, timeout, what, p):
    """Waits (deadline `timeout` s) until condition() holds; TestFailure naming `what` after."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if condition():
            return
        check(p.poll() is None, "%s exited (%s) before %s:\n%s" % (p.name, p.code, what, p.text()[-3000:]))
        time.sleep(0.05)
    raise TestFailure("no %s within %.0f s; %s log tail:\n%s" % (what, timeout, p.name, p.text()[-3000:]))


def test_fleet_faults(h):
    """Three actors of one system, switching behavior, realtime: the learner consumes robots 1
    and 2, picks robot 3 up when it starts late (its first batch soon after it joins, and robot 3
    takes the learner's parameters), drops robot 2's stream after a kill -9 (at its lease) and
    keeps learning from robots 1 and 3; ended by robots 1 and 3, its summary keeps their streams
    and not robot 2's."""
    udp = ["--profiles", os.path.join(h.source, "deploy", "qos", "chorus-udp.xml")]
    if not os.path.exists(udp[1]):
        raise TestFailure("missing " + udp[1])
    p = fleet_learner(h, "goal0", "--log-level", "debug", "--publish-every", 500, "--preset", "recommended", *udp)
    common = ["--behavior", "switching", "--flow", "realtime", "--steps", 0, "--rate", 3000, *udp]
    robots = {a: fleet_actor(h, a, "--seed", 60 + a, *common) for a in (1, 2)}

    def steps_of(actor_id):
        return sum(int(m.group(4)) for m in BATCH_LINE.finditer(p.text()) if int(m.group(1)) == actor_id)

    wait_until(lambda: steps_of(1) >= 3000 and steps_of(2) >= 3000, 60, "3000 steps from robots 1 and 2", p)
    robots[3] = fleet_actor(h, 3, "--seed", 63, *common)
    wait_for_log(p, r"fleet: actor 0000000000000003 epoch \d+ joined", 30, "robot 3 joining")
    wait_until(lambda: steps_of(3) > 0, 30, "a batch of robot 3", p)
    wait_for_log(robots[3], r"task goal0 joined the schedule", 30, "the learner's parameters at robot 3")
    robots[2].signal(signal.SIGKILL)
    killed = time.monotonic()
    wait_for_log(p, r"fleet: actor 0000000000000002 is gone without ending its stream", 30, "robot 2's stream dropped")
    dropped_after = time.monotonic() - killed
    at_drop = {a: steps_of(a) for a in (1, 2, 3)}
    wait_until(lambda: steps_of(1) >= at_drop[1] + 3000 and steps_of(3) >= at_drop[3] + 3000, 60,
               "3000 more steps from robots 1 and 3 after the drop", p)
    check(steps_of(2) == at_drop[2], "robot 2's stream grew after it was dropped")
    for a in (1, 3):
        robots[a].signal(signal.SIGTERM)
    for a in (1, 3):
        expect_exit(robots[a], 0, EXIT_TIMEOUT)
    expect_exit(p, 0, EXIT_TIMEOUT)
    final = load_json(os.path.join(h.out("learner"), "final_params.json"))
    check(final["finished_by"] in ("end_of_stream", "end_of_stream_incomplete"),
          "the learner finished by %s" % final["finished_by"])
    streams = {s["actor_id"]: s["counters"]["transitions_seen"] for s in final["fleet"]["streams"]}
    check(sorted(streams) == [1, 3] and all(v > 0 for v in streams.values()),
          "the learner's streams at the end: %s (expected robots 1 and 3)" % streams)
    check(final["fleet"]["departures"] == 1, "%d departures, expected 1" % final["fleet"]["departures"])
    for a in (1, 3):
        summary = load_json(os.path.join(h.out("robot%d" % a), "actor.json"))
        # Each robot also receives the samples bound to the other robots, and ignores them (foreign).
        check(summary["params_accepted"] > 0, "robot %d accepted no parameters (%s foreign)" % (
            a, summary["params_foreign"]))
    print("robot 2 dropped %.1f s after kill -9; learned per robot at the drop %s, at the end %s" % (
        dropped_after, at_drop, streams))


def test_crawler_fleet(h):
    """deploy/launch/crawler-fleet.yaml: three Bullet crawler actors (robots 1-3) and the forward
    and backward learners of one system, lossless: every process exits 0, each learner learned
    every step of all three robots (3 streams, 0 gaps, ended by every robot's end of stream),
    and every robot took the learners' parameters."""
    launch_file = os.path.join(h.source, "deploy", "launch", "crawler-fleet.yaml")
    if not os.path.exists(launch_file):
        raise TestFailure("missing " + launch_file)
    steps = 3000
    launch = h.start("launch", "chorus-launch", launch_file, "--domain", h.domain, "--out", h.out("fleet"),
                     "--set", "steps=%d" % steps, "--set", "eval_every=1500", "--system", SYSTEM, dds=False)
    code = launch.wait(EXIT_TIMEOUT)
    if code != 0 and "unknown environment 'crawler'" in launch.text():
        raise Skip("this build has no crawler (no Bullet)")
    expect_exit(launch, 0, EXIT_TIMEOUT)
    for task in ("forward", "backward"):
        final = load_json(os.path.join(h.out("fleet"), task, "final_params.json"))
        check(final["finished_by"] == "end_of_stream", "%s finished by %s" % (task, final["finished_by"]))
        streams = {s["actor_id"]: (s["counters"]["transitions_seen"], s["counters"]["gaps"])
                   for s in final["fleet"]["streams"]}
        check(streams == {a: (steps, 0) for a in (1, 2, 3)},
              "%s's streams (steps, gaps) per robot: %s, expected %d steps and 0 gaps from each of 3" % (
                  task, streams, steps))
        check(final["counters"]["steps_trained"] == 3 * steps, "%s trained %d steps, expected %d" % (
            task, final["counters"]["steps_trained"], 3 * steps))
    for a in (1, 2, 3):
        summary = load_json(os.path.join(h.out("fleet"), "robot%d" % a, "actor.json"))
        check(summary["params_accepted"] > 0, "robot %d accepted no parameters" % a)
    print("3 crawler robots x %d steps: forward and backward each learned %d steps, 0 gaps" % (steps, 3 * steps))


if __name__ == "__main__":
    sys.exit(main({"fleet_equivalence": test_fleet_equivalence, "fleet_faults": test_fleet_faults,
                  "crawler_fleet": test_crawler_fleet}))
