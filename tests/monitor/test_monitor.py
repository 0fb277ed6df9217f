"""Process-level tests of chorus-monitor against a live chorus-actor and two chorus-learners.

Run as: test_monitor.py TEST --bin DIR --work DIR --domain N --source DIR
Each test uses its own domain id, waits with deadlines (never a fixed sleep for discovery),
checks exit codes and JSON, and kills and reaps every process it started, even on failure.
Exit codes: 0 pass, 1 fail, 77 skipped (tshark cannot capture here)."""
import argparse
import json
import os
import shutil
import signal
import subprocess
import sys
import queue
import threading
import time

SKIP = 77
CHORUS_TOPICS = ["chorus/env_spec", "chorus/transitions", "chorus/end_of_stream", "chorus/params",
                 "chorus/learner_status", "chorus/actor_status"]


class TestFailure(Exception):
    """A checked expectation did not hold."""


class Skip(Exception):
    """The test cannot run here (missing tool or permission)."""


def check(condition, message):
    if not condition:
        raise TestFailure(message)


class Harness:
    """Starts the processes of one test, logs each to WORK/NAME.log, and reaps all at exit."""

    def __init__(self, args):
        self.bin = args.bin
        self.work = args.work
        self.domain = args.domain
        self.source = args.source
        self.processes = []
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for name, p in self.processes:
            if p.poll() is None:
                p.kill()
            p.wait()
        return False

    def profiles(self, name):
        return os.path.join(self.source, "deploy", "qos", name)

    def start(self, name, argv):
        log = open(os.path.join(self.work, name + ".log"), "wb")
        p = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.processes.append((name, p))
        return p

    def log(self, name):
        with open(os.path.join(self.work, name + ".log"), errors="replace") as f:
            return f.read()

    def start_system(self, profiles, rate=3000, before_learners=None):
        """chorus-actor (paced, waiting for 2 learners) and learners for goal0 and goal1 on this
        test's domain; `before_learners()`, when given, runs between the two."""
        common = ["--domain", str(self.domain), "--profiles", profiles]
        actor = self.start("actor", [os.path.join(self.bin, "chorus-actor"), "--rate", str(rate), "--wait-learners",
                                     "2"] + common)
        if before_learners:
            before_learners()
        learners = {task: self.start("learner-" + task, [os.path.join(self.bin, "chorus-learner"), "--task", task] + common)
                    for task in ("goal0", "goal1")}
        return actor, learners

    def monitor(self, *args, timeout=30, expect=0):
        """Runs chorus-monitor ARGS --domain N to completion; returns its stdout."""
        argv = [os.path.join(self.bin, "chorus-monitor")] + [str(a) for a in args] + ["--domain", str(self.domain)]
        try:
            done = subprocess.run(argv, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise TestFailure("%s did not finish within %d s" % (" ".join(argv), timeout))
        check(done.returncode == expect, "%s exited %d, expected %d; stderr:\n%s" %
              (" ".join(argv), done.returncode, expect, done.stderr[-2000:]))
        return done.stdout

    def monitor_json(self, *args, **kwargs):
        out = self.monitor(*args, **kwargs)
        try:
            return json.loads(out)
        except ValueError as e:
            raise TestFailure("chorus-monitor %s printed no JSON (%s):\n%s" % (" ".join(map(str, args)), e, out[-2000:]))

    def check_running(self):
        """TestFailure when a started service (or tool) has exited."""
        for name, p in self.processes:
            if p.poll() is not None:
                path = os.path.join(self.work, name + ".log")
                tail = open(path, errors="replace").read()[-2000:] if os.path.exists(path) else ""
                raise TestFailure("%s exited early (%s); log tail:\n%s" % (name, p.returncode, tail))


def poll(what, timeout, attempt):
    """Calls attempt() until it returns a true value or `timeout` s pass; returns that value."""
    deadline = time.monotonic() + timeout
    last = None
    while time.monotonic() < deadline:
        result = attempt()
        if result:
            return result
        last = result
        time.sleep(0.2)
    raise TestFailure("no %s within %.0f s (last: %r)" % (what, timeout, last))


def learners_running(status):
    """Both learners alive with a non-zero rate, and the actor alive, in a status snapshot."""
    rows = {l["task"]: l for l in status["learners"]}
    ok = (set(rows) >= {"goal0", "goal1"} and all(rows[t]["state"] == "alive" and rows[t]["steps_per_second"] > 0
                                                  for t in ("goal0", "goal1"))
          and any(a["state"] == "alive" and a["steps_per_second"] > 0 for a in status["actors"]))
    return status if ok else None


def test_status_json(h):
    """list / hz / echo / status --once --json against a live actor + 2 learners; before the
    learners start, the actor waiting for them is listed with 0 steps and 0 learners."""
    def waiting_actor():
        h.check_running()
        return h.monitor_json("status", "--once", "--json", "--duration", "2.5")["actors"]
    waiting = []
    h.start_system(h.profiles("chorus-shm-udp.xml"),
                   before_learners=lambda: waiting.extend(poll("status of the waiting actor", 30, waiting_actor)))
    check(waiting[0]["steps"] == 0 and waiting[0]["matched_learners"] == 0 and waiting[0]["state"] == "alive",
          "the actor waiting for its learners: %s" % waiting[0])

    def snapshot():
        h.check_running()
        return learners_running(h.monitor_json("status", "--once", "--json", "--duration", "2.5"))
    status = poll("status snapshot with both learners running", 60, snapshot)
    rows = {l["task"]: l for l in status["learners"]}
    for task in ("goal0", "goal1"):
        row = rows[task]
        check(row["transitions_seen"] > 0, "%s consumed no transitions: %s" % (task, row))
        check(row["participant"].startswith("chorus-learner-" + task), "%s participant %r" % (task, row["participant"]))
        check(row["mean_rho"] is not None and row["effective_sample_size"] is not None, "%s lacks rho/ESS" % task)
        check(row["params_age_s"] is not None, "%s: no parameters seen" % task)
    actor = status["actors"][0]
    check(actor["env_name"] == "maze" and actor["flow"] == "lossless", "actor row: %s" % actor)
    check(actor["current_policy"] in ("initial", "goal0", "goal1"), "actor policy %r" % actor["current_policy"])

    listing = h.monitor_json("list", "--json", "--duration", "2")
    names = {p["name"]: p for p in listing["participants"]}
    check({"chorus-actor", "chorus-learner-goal0", "chorus-learner-goal1"} <= set(names), "list: %s" % sorted(names))
    for name, p in names.items():
        check(p["same_host"] and p["pid"] > 0, "list: %s has no local pid: %s" % (name, p))
    actor_pid = [proc.pid for n, proc in h.processes if n == "actor"][0]
    check(names["chorus-actor"]["pid"] == actor_pid, "list: actor pid %s, expected %s" % (names["chorus-actor"]["pid"], actor_pid))
    topics = {t["name"]: t for t in listing["topics"]}
    check(set(CHORUS_TOPICS) <= set(topics), "list: topics %s" % sorted(topics))
    check(topics["chorus/transitions"]["writer_count"] == 1 and topics["chorus/transitions"]["reader_count"] == 2,
          "list: transitions %s" % topics["chorus/transitions"])
    check(topics["chorus/learner_status"]["writer_count"] == 2, "list: learner_status %s" % topics["chorus/learner_status"])
    check(topics["chorus/transitions"]["types"] == ["chorus::wire::TransitionBatch"], "list: type %s" % topics["chorus/transitions"])

    hz = h.monitor_json("hz", "transitions", "--once", "--json", "--duration", "3")
    check(hz["samples"] > 10 and hz["rate_hz"] > 0 and hz["steps_per_second"] > 1000,
          "hz transitions: %s" % {k: hz.get(k) for k in ("samples", "rate_hz", "steps_per_second")})
    check(hz["min_interval_s"] <= hz["mean_interval_s"] <= hz["max_interval_s"], "hz intervals: %s" % hz)

    echo = h.monitor_json("echo", "chorus/learner_status", "--once", "--json")
    check(echo["data"]["task"] in ("goal0", "goal1") and echo["writer"].startswith("chorus-learner-"), "echo: %s" % echo)
    batch = h.monitor_json("echo", "transitions", "--once", "--json", "--max-items", "4")
    check(batch["data"]["behavior_prob"]["n"] == 100 and len(batch["data"]["behavior_prob"]["head"]) == 4,
          "echo transitions did not summarise behavior_prob: %s" % batch["data"]["behavior_prob"])

    check(len(status["versions"]) == 1, "one build running, but versions %s" % status["versions"])
    text = h.monitor("status", "--once", "--duration", "2.5")
    check("chorus versions on this domain" not in text, "mixed-version warning with one build:\n" + text)
    h.start("inject-status", [os.path.join(h.bin, "chorus_wire_injector"), "status", str(h.domain),
                              h.profiles("chorus-shm-udp.xml")])

    def mixed():
        h.check_running()
        seen = h.monitor_json("status", "--once", "--json", "--duration", "2.5")["versions"]
        return seen if len(seen) == 2 else None
    versions = poll("two chorus versions in the status", 30, mixed)
    check(versions.get("0.0.0-injected") == ["goal3"], "the injected build is not listed: %s" % versions)
    text = h.monitor("status", "--once", "--duration", "2.5")
    check("warning: 2 chorus versions on this domain: " in text and "0.0.0-injected (goal3)" in text,
          "no mixed-version warning:\n" + text)

    transport = h.monitor_json("status", "--once", "--json", "--transport", "--duration", "2")
    check(transport["transport"]["statistics_samples"] == 0,
          "statistics received although the services run without chorus-statistics.xml: %s" % transport["transport"]["by_topic"])


def test_learner_gone(h):
    """A SIGKILLed learner shows as gone in the live status within the --lease."""
    lease = 2.0
    _, learners = h.start_system(h.profiles("chorus-shm-udp.xml"))
    argv = [os.path.join(h.bin, "chorus-monitor"), "status", "--json", "--period", "0.5", "--lease", str(lease),
            "--domain", str(h.domain)]
    stderr = open(os.path.join(h.work, "monitor.stderr"), "w")
    monitor = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=stderr, text=True)
    h.processes.append(("monitor", monitor))
    lines = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in monitor.stdout], daemon=True).start()

    def next_snapshots():
        check(monitor.poll() is None, "monitor exited (%s)" % monitor.returncode)
        out = []
        while True:
            try:
                line = lines.get_nowait()
            except queue.Empty:
                return out
            out.append(json.loads(line))

    def running():
        h.check_running()
        for s in next_snapshots():
            if learners_running(s):
                return s
        return None
    poll("live status with both learners running", 60, running)

    learners["goal1"].kill()
    learners["goal1"].wait()
    killed = time.monotonic()

    def gone():
        for s in next_snapshots():
            rows = {l["task"]: l for l in s["learners"]}
            if rows.get("goal1", {}).get("state") == "gone":
                return s
        return None
    s = poll("goal1 shown as gone", 20, gone)
    elapsed = time.monotonic() - killed
    rows = {l["task"]: l for l in s["learners"]}
    # the last status came up to one status period (1 s) before the kill; one refresh period of slack
    check(elapsed <= lease + 0.5 + 1.0, "goal1 shown as gone only %.1f s after the kill (lease %.1f s)" % (elapsed, lease))
    print("goal1 shown as gone %.2f s after SIGKILL (lease %.1f s): %s" % (elapsed, lease, rows["goal1"]["gone_reason"]))
    check(rows["goal0"]["state"] == "alive", "goal0 should still be alive: %s" % rows["goal0"])
    check(rows["goal1"]["gone_reason"], "no reason given for goal1 gone")
    monitor.send_signal(signal.SIGINT)
    code = monitor.wait(timeout=10)
    check(code == 0, "monitor exited %s after SIGINT" % code)


def test_statistics(h):
    """With chorus-statistics.xml the monitor receives the _fastdds_statistics_* topics."""
    h.start_system(h.profiles("chorus-statistics.xml"))

    def received():
        h.check_running()
        s = h.monitor_json("status", "--once", "--json", "--transport", "--duration", "2.5")
        t = s["transport"]
        latency = [l for l in t["latency"] if l["writer"]["topic"] == "chorus/transitions"
                   and l["reader"]["participant"].startswith("chorus-learner-")]
        throughput = [e for e in t["endpoints"] if e["topic"] == "chorus/transitions" and e["kind"] == "writer"
                      and e["throughput_Bps"]]
        ok = t["statistics_samples"] > 0 and len(latency) >= 2 and throughput and learners_running(s)
        return (s, latency, throughput) if ok else None
    s, latency, throughput = poll("statistics with transitions latency to both learners", 60, received)
    by_topic = s["transport"]["by_topic"]
    for topic in ("history2history_latency", "publication_throughput", "subscription_throughput"):
        check(by_topic.get(topic, 0) > 0, "no %s samples: %s" % (topic, by_topic))
    for row in latency:
        check(row["samples_total"] > 0 and row["mean_ns"] and row["mean_ns"] > 0, "latency row %s" % row)
    check(throughput[0]["throughput_Bps"] > 0, "throughput %s" % throughput[0])
    check(len(s["transport"]["reporters"]) >= 3, "statistics from %s" % s["transport"]["reporters"])
    print("statistics samples by topic: %s; transitions latency means (us): %s" %
          (by_topic, [round(row["mean_ns"] / 1e3, 1) for row in latency]))


def tshark_can_capture(work):
    """None when tshark can capture on lo, else the reason it cannot."""
    if not shutil.which("tshark"):
        return "tshark is not installed"
    probe = os.path.join(work, "probe.pcapng")
    try:
        done = subprocess.run(["tshark", "-i", "lo", "-a", "duration:1", "-w", probe], capture_output=True, text=True,
                              timeout=20)
    except subprocess.TimeoutExpired:
        return "tshark probe capture did not finish"
    if done.returncode != 0 or not os.path.exists(probe):
        return "tshark cannot capture on lo (exit %d): %s" % (done.returncode, done.stderr.strip()[-300:])
    return None


def test_tshark(h):
    """A tshark capture on loopback of a system on the UDP-only profile shows every chorus topic."""
    reason = tshark_can_capture(h.work)
    if reason:
        raise Skip(reason)
    capture = os.path.join(h.work, "chorus.pcapng")
    tshark_log = os.path.join(h.work, "tshark.log")
    with open(tshark_log, "w") as log:
        tshark = subprocess.Popen(["tshark", "-i", "lo", "-a", "duration:60", "-w", capture],
                                  stdout=log, stderr=subprocess.STDOUT)
    h.processes.append(("tshark", tshark))

    def started():
        check(tshark.poll() is None, "tshark exited (%s): %s" % (tshark.returncode, open(tshark_log).read()))
        return "Capturing on" in open(tshark_log).read() and os.path.exists(capture)
    poll("tshark capture start", 20, started)
    # topic names travel in discovery (DATA(w)/DATA(r)), so start the system after the capture
    h.start_system(h.profiles("chorus-udp.xml"), rate=1000)

    def both_learning():
        h.check_running()
        return learners_running(h.monitor_json("status", "--once", "--json", "--duration", "2",
                                               "--profiles", h.profiles("chorus-udp.xml")))
    poll("both learners running over UDP", 60, both_learning)
    tshark.send_signal(signal.SIGINT)
    check(tshark.wait(timeout=20) == 0, "tshark exited %s: %s" % (tshark.returncode, open(tshark_log).read()[-1000:]))
    done = subprocess.run(["tshark", "-r", capture, "-Y", 'rtps.param.topicName contains "chorus/"', "-T", "fields",
                           "-e", "rtps.param.topicName"], capture_output=True, text=True, timeout=120)
    check(done.returncode == 0, "tshark -r exited %d: %s" % (done.returncode, done.stderr[-1000:]))
    seen = set()
    for line in done.stdout.splitlines():
        seen.update(name.strip() for name in line.split(","))
    missing = [t for t in CHORUS_TOPICS if t not in seen]
    check(not missing, "topics missing from the capture: %s (seen: %s)" % (missing, sorted(seen)))
    print("capture %s: %d RTPS submessages tagged with a chorus topic" % (capture, len(done.stdout.splitlines())))


def test_fleet(h):
    """deploy/launch/maze-fleet.yaml (three actors, ids 1, 2, 3, and four learners in one system):
    status shows every actor with its rate and current policy, under ids that stay distinct, and
    the fleet line: actors alive, their rate in all, and every learner (each learns the whole
    fleet) under every actor with the steps it received from it."""
    system = "fleetmon"
    launch = h.start("launch", [os.path.join(h.bin, "chorus-launch"),
                                os.path.join(h.source, "deploy", "launch", "maze-fleet.yaml"),
                                "--domain", str(h.domain), "--system", system, "--out", os.path.join(h.work, "out"),
                                "--set", "steps=0", "--set", "rate=400"])
    ids = ["%016x" % robot for robot in (1, 2, 3)]
    tasks = ["goal0", "goal1", "goal2", "goal3"]

    def snapshot():
        h.check_running()
        s = h.monitor_json("status", "--once", "--json", "--duration", "2.5", "--system", system)
        alive = sorted(a["actor_id"] for a in s["actors"] if a["state"] == "alive" and a["steps_per_second"] > 0)
        learning = sorted(l["task"] for l in s["learners"] if l["state"] == "alive" and
                          len([n for n in l.get("stream_transitions", []) if n > 0]) == 3)
        return s if alive == ids and learning == tasks else None
    try:
        status = poll("status with three actors running and four learners learning", 90, snapshot)
        for a in status["actors"]:
            check(a["current_policy"] in ["initial"] + tasks, "actor %s policy %r" % (a["actor_id"], a["current_policy"]))
        fleet = status["fleet"]
        check(fleet["actors_alive"] == 3, "fleet: %s" % fleet)
        rates = sum(a["steps_per_second"] for a in status["actors"])
        check(abs(fleet["steps_per_second"] - rates) <= 1e-6 * max(1.0, rates), "fleet rate %s, actors' %s" % (fleet, rates))
        # "goal0 1.2k": the task, and the steps it received from that actor.
        listed = {actor: sorted(entry.split()[0] for entry in entries)
                  for actor, entries in fleet["learners_by_actor"].items()}
        check(listed == {actor: tasks for actor in ids}, "learners by actor %s, expected every task under "
              "every actor" % fleet["learners_by_actor"])
        for l in status["learners"]:
            check(sorted("%016x" % a for a in l["stream_actors"]) == ids,
                  "%s keeps the streams of %s" % (l["task"], l["stream_actors"]))
        text = h.monitor("status", "--once", "--duration", "2.5", "--system", system)
        rows = [line for line in text.splitlines() if line.split()[:1] and line.split()[0] in ids]
        check(len(rows) == 3, "three actor rows under their full ids expected:\n" + text)
        check("fleet: 3 actors alive" in text, "no fleet line:\n" + text)
        print(text)
    finally:
        launch.send_signal(signal.SIGINT)
        try:
            launch.wait(timeout=40)
        except subprocess.TimeoutExpired:
            raise TestFailure("chorus-launch did not stop within 40 s of SIGINT")


def test_bad_arguments(h):
    """Bad arguments: a clear message naming the value, exit code 2; --help exits 0."""
    monitor = os.path.join(h.bin, "chorus-monitor")
    cases = [
        ([], "a subcommand is required"),
        (["frobnicate"], "frobnicate"),
        (["list", "--domain", "999"], "--domain 999"),
        (["hz", "chorus/nope"], "unknown topic 'chorus/nope'"),
        (["echo", "params", "--max-items", "0"], "--max-items"),
        (["status", "--lease", "-1"], "--lease"),
        (["status", "--profiles", "/nonexistent.xml"], "/nonexistent.xml"),
        (["hz", "transitions", "--window", "0"], "--window"),
    ]
    for args, expected in cases:
        done = subprocess.run([monitor] + args, capture_output=True, text=True, timeout=20)
        check(done.returncode == 2, "%s exited %d, expected 2: %s" % (args, done.returncode, done.stderr))
        check(expected in done.stderr, "%s: message lacks %r: %s" % (args, expected, done.stderr))
    for sub in ([], ["status"]):
        done = subprocess.run([monitor] + sub + ["--help"], capture_output=True, text=True, timeout=20)
        check(done.returncode == 0 and "Usage" in done.stdout, "%s --help exited %d" % (sub, done.returncode))


TESTS = {"status_json": test_status_json, "learner_gone": test_learner_gone, "statistics": test_statistics,
         "tshark": test_tshark, "bad_arguments": test_bad_arguments, "fleet": test_fleet}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=sorted(TESTS))
    parser.add_argument("--bin", required=True, help="directory of chorus-monitor, chorus-actor, chorus-learner")
    parser.add_argument("--work", required=True)
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--source", required=True)
    args = parser.parse_args()
    start = time.monotonic()
    try:
        with Harness(args) as h:
            TESTS[args.test](h)
    except Skip as e:
        print("SKIP %s: %s" % (args.test, e))
        return SKIP
    except TestFailure as e:
        print("FAIL %s (%.1f s): %s" % (args.test, time.monotonic() - start, e))
        return 1
    print("PASS %s (%.1f s)" % (args.test, time.monotonic() - start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
