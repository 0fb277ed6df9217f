"""DDS-Security tests: identities from deploy/security/make-identities, secure profiles through
--profiles only, on the loopback interface with one domain id per test. Run by ctest:
test_security.py TEST --bin DIR --rogue FILE --work DIR --domain N --source DIR."""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "integration"))
from chorus_processes import (Harness, TestFailure, check, expect_exit, load_json,  # noqa: E402
                              print_log_tails, read_curves, wait_for_log)

SKIP = 77
EXIT_TIMEOUT = 120
ROGUE_ID = "0000000000000bad"  # learner id the rogue puts into its parameters (0xbad)
# Plain text a chorus stream carries: the maze file inside the EnvSpec (data) and a type name
# (endpoint discovery). None of it may be on the wire once security is on. (Topic names do
# appear: the permissions documents travel in clear in the authentication handshake.)
MARKERS = [b"goal 1 22 E", b"chorus::wire::TransitionBatch"]


class Secure:
    """One test's identities (made by make-identities) and processes."""

    def __init__(self, h, args):
        self.h, self.args = h, args
        self.dir = os.path.join(args.work, "identities")
        shutil.rmtree(self.dir, ignore_errors=True)
        self.make(self.dir)

    def make(self, out, *names):
        p = subprocess.run([os.path.join(self.args.source, "deploy", "security", "make-identities"), "--out", out]
                           + list(names), stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60)
        check(p.returncode == 0, "make-identities failed:\n" + p.stdout)
        return out

    def profile(self, name):
        return os.path.join(self.dir, name, "profiles.xml")

    def plain(self):
        return os.path.join(self.args.source, "deploy", "qos", "chorus-udp.xml")

    def actor(self, profiles, *args, domain=None):
        return self.h.start("actor", "chorus-actor", "--out", self.h.out("actor"), "--status-period", 0.25,
                            "--profiles", profiles, "--domain", domain or self.h.domain, *args, dds=False)

    def learner(self, task, profiles, *args, name=None, domain=None):
        return self.h.start(name or task, "chorus-learner", "--task", task, "--out", self.h.out(name or task),
                            "--status-period", 0.5, "--profiles", profiles, "--domain", domain or self.h.domain,
                            *args, dds=False)

    def rogue(self, name, profiles, topic, seconds, *args):
        return self.h.start(name, self.args.rogue, "--profiles", profiles, "--topic", topic, "--seconds", seconds,
                            "--domain", self.h.domain, *args, dds=False)


def rogue_result(p):
    """The JSON line chorus-rogue printed."""
    import json
    # Fast DDS writes its errors to the same log without always ending the line: the JSON may follow one.
    lines = [line[line.index('{"'):] for line in p.text().splitlines() if '{"' in line]
    check(lines, "%s printed no result:\n%s" % (p.name, p.text()[-2000:]))
    return json.loads(lines[-1])


def learned(h, task, factor=2.0):
    rows = [r for r in read_curves(os.path.join(h.out(task), "curves.csv")) if r[3] == task]
    check(len(rows) >= 2 and rows[0][4] == "exact_goal_rate", task + ": no exact goal-rate curve")
    first, last = float(rows[0][5]), float(rows[-1][5])
    check(last >= factor * first and last >= first + 10.0,
          "%s did not learn: goal rate %.2f -> %.2f" % (task, first, last))
    return first, last


def run_pair(s, actor_profile, learner_profiles, steps, seed, domain=None):
    """Actor (switching) and one learner per (task, profile); checks exits and learning."""
    learners = [s.learner(t, p, domain=domain) for t, p in learner_profiles]
    a = s.actor(actor_profile, "--behavior", "switching", "--steps", steps, "--seed", seed, "--wait-learners",
                len(learners), domain=domain)
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(s.h.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == steps, "actor did not complete %d steps" % steps)
    result = {}
    for t, _ in learner_profiles:
        final = load_json(os.path.join(s.h.out(t), "final_params.json"))
        check(final["steps"] == steps and final["finished_by"] == "end_of_stream",
              "%s: %s steps, finished by %s" % (t, final["steps"], final["finished_by"]))
        result[t] = learned(s.h, t)
    return result


def test_learn(s):
    """Secure actor and two secure learners, each identity confined to its task (learner-goal0,
    learner-goal2): both learn."""
    s.make(s.dir, "learner-goal0:learner:goal0", "learner-goal2:learner:goal2")
    rates = run_pair(s, s.profile("actor"), [("goal0", s.profile("learner-goal0")),
                                             ("goal2", s.profile("learner-goal2"))], 100000, 5)
    for t, (first, last) in rates.items():
        print("secure %s: exact goal rate %.2f -> %.2f per 1000 steps" % (t, first, last))


class Capture:
    """A capture on lo of the UDP packets to the ports of one domain (7400 + 250 * domain ...): every
    RTPS packet goes to one; other programs' ephemeral source ports may fall in the range."""

    def __init__(self, h, domain, name):
        base = 7400 + 250 * domain
        self.path = os.path.join(h.work, name + ".pcap")
        # dumpcap (tshark's capture engine) directly: one process, so the harness's kill stops it.
        self.p = h.start(name, shutil.which("dumpcap"), "-i", "lo", "-f", "udp dst portrange %d-%d" % (base, base + 249),
                         "-w", self.path, dds=False)
        wait_for_log(self.p, r"Capturing on", 20, "dumpcap capturing")

    def stop(self):
        self.p.signal(signal.SIGINT)
        self.p.wait(20)
        with open(self.path, "rb") as f:
            return f.read()


def test_encrypted(s):
    """The wire carries no plain text of the stream when secure (and does when not: control)."""
    if not shutil.which("dumpcap") or os.geteuid() != 0:
        print("SKIP encrypted: needs dumpcap (tshark) and root to capture on lo")
        return SKIP
    control_domain = s.h.domain + 1
    cap = Capture(s.h, control_domain, "capture-plain")
    run_pair(s, s.plain(), [("goal0", s.plain())], 30000, 3, domain=control_domain)
    plain = cap.stop()
    missing = [m for m in MARKERS if m not in plain]
    check(not missing, "control run (no security): %s not seen in %d captured bytes - the capture is blind" % (
        missing, len(plain)))
    cap = Capture(s.h, s.h.domain, "capture-secure")
    run_pair(s, s.profile("actor"), [("goal0", s.profile("learner"))], 30000, 3)
    secure = cap.stop()
    leaked = [m for m in MARKERS if m in secure]
    check(not leaked, "secure run: plain text %s on the wire" % leaked)
    floor = 30000 * 64  # transitions alone, at least 64 bytes per step
    check(len(secure) > floor, "secure run: only %d bytes captured (< %d): data did not go over UDP" % (len(secure), floor))
    print("plain run: %d bytes captured, all %d markers in clear; secure run: %d bytes, none of %s" % (
        len(plain), len(MARKERS), len(secure), [m.decode() for m in MARKERS]))


def accept_then_stop(s, a, profile, who):
    """Control: a rogue with `profile` writes goal0 parameters and actor `a` takes them; then
    both are stopped."""
    control = s.rogue("rogue-control", profile, "params", 15, "--task", "goal0")
    wait_for_log(a, r"task goal0 joined the schedule at step \d+ \(learner %s" % ROGUE_ID, 20,
                 "the control injection (%s) being accepted" % who)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    control.signal(signal.SIGINT)
    control.wait(30)


def test_no_identity(s):
    """A participant without identity sees no data and cannot inject parameters; the same
    injection with a learner identity (control) is accepted."""
    a = s.actor(s.profile("actor"), "--behavior", "switching", "--steps", 0, "--rate", 2000)
    wait_for_log(a, r"actor: step [1-9]", 30, "the actor stepping")
    blind = s.learner("goal0", s.plain(), "--wait-timeout", 4, name="blind")
    expect_exit(blind, 3, 30)
    rogue = s.rogue("rogue-plain", s.plain(), "params", 4)
    expect_exit(rogue, 0, 30)
    r = rogue_result(rogue)
    check(r["matched_max"] == 0, "an unauthenticated writer matched %d secure readers" % r["matched_max"])
    check(ROGUE_ID not in a.text(), "the actor took parameters from the unauthenticated rogue:\n" + a.text()[-2000:])
    check("joined the schedule" not in a.text(), "a task joined the schedule without any learner")
    accept_then_stop(s, a, s.profile("learner"), "learner identity")
    print("unauthenticated: learner saw no actor (exit 3), rogue wrote %d parameter samples, 0 matched, none taken; "
          "with the learner identity the same writer was accepted" % r["written"])


def test_wrong_role(s):
    """Writers outside an identity's permissions cannot be created (control: the actor's can)."""
    s.make(s.dir, "intruder:monitor")
    cases = [("learner", "transitions"), ("learner", "env_spec"), ("monitor", "params"), ("intruder", "transitions"),
             ("actor", "params")]
    for who, topic in cases:
        p = s.rogue("%s-%s" % (who, topic), s.profile(who), topic, 1)
        expect_exit(p, 4, 30)
        r = rogue_result(p)
        check(r["participant"] and not r["writer"], "%s writing %s: %s" % (who, topic, r))
    allowed = s.rogue("actor-transitions", s.profile("actor"), "transitions", 0.5)
    expect_exit(allowed, 0, 30)
    print("refused writers: %s; the actor identity's transitions writer was created" % (
        ", ".join("%s->%s" % c for c in cases)))


def test_foreign_task(s):
    """A learner identity of task goal0 cannot write goal1's parameters: its writer in goal1's
    partition is refused (the rogue, and a chorus-learner --task goal1, with the hint naming the
    partition); goal1's key in goal0's own partition reaches the actor, which refuses it by the
    partition; goal1 never joins the schedule. Control: the same identity's goal0 parameters are taken."""
    s.make(s.dir, "learner-goal0:learner:goal0")
    own = s.profile("learner-goal0")
    a = s.actor(s.profile("actor"), "--behavior", "switching", "--steps", 0, "--rate", 2000)
    wait_for_log(a, r"actor: step [1-9]", 30, "the actor stepping")
    # 1. Writer in the other task's partition: not created.
    p = s.rogue("rogue-goal1", own, "params", 1, "--task", "goal1")
    expect_exit(p, 4, 30)
    r = rogue_result(p)
    check(r["participant"] and not r["writer"], "goal0 identity writing goal1: %s" % r)
    check("DDS-Security refused it" in r["error"] and "partition chorus.task.goal1" in r["error"],
          "the refusal does not name security and the partition: %s" % r["error"])
    # 2. The learner service with the wrong task fails at start with the same hint.
    wrong = s.learner("goal1", own, "--wait-timeout", 4, name="learner-wrong-task")
    code = wrong.wait(30)
    text = re.sub(r"\x1b\[[0-9;]*m", "", wrong.text())
    check(code not in (0, 3) and "DDS-Security refused it" in text and "chorus.task.goal1" in text,
          "chorus-learner --task goal1 with the goal0 identity: exit %s:\n%s" % (code, text[-2000:]))
    # 3. goal1's key inside goal0's partition (allowed to write there): matched, but refused.
    inside = s.rogue("rogue-goal1-in-goal0", own, "params", 4, "--task", "goal1", "--partition", "goal0")
    expect_exit(inside, 0, 30)
    r_inside = rogue_result(inside)
    check(r_inside["matched_max"] >= 1 and r_inside["written"] > 0, "the in-partition rogue did not reach the actor: %s"
          % r_inside)
    wait_for_log(a, r"rejected parameters of task 'goal1' .* written in the partition of task 'goal0'", 20,
                 "the actor refusing goal1 parameters from goal0's partition")
    check("task goal1 joined" not in a.text(), "goal1 joined the schedule:\n" + a.text()[-2000:])
    # 4. Control: the identity's own task.
    accept_then_stop(s, a, own, "goal0 identity, goal0 parameters")
    summary = load_json(os.path.join(s.h.out("actor"), "actor.json"))
    joined = sorted({e["task"] for e in summary["schedule_events"] if e["event"] == "joined"})
    check(joined == ["goal0"], "tasks joined: %s (expected only goal0)" % joined)
    check(summary["params_rejected"] >= 1, "the actor counted no refusal: %s" % summary["params_rejected"])
    print("goal0 identity: writer of goal1 refused (%s); chorus-learner --task goal1 exit %d; goal1 key in goal0's "
          "partition: %d written, matched %d, actor refused %d; goal0 control accepted; joined %s" % (
              r["error"][:80], code, r_inside["written"], r_inside["matched_max"], summary["params_rejected"], joined))


def check_identity(s, profile):
    """(exit code, output) of deploy/security/check-identity PROFILE."""
    p = subprocess.run([os.path.join(s.args.source, "deploy", "security", "check-identity"), profile],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=30)
    return p.returncode, p.stdout.strip()


def test_tampered(s):
    """A tampered or foreign-signed permissions document is rejected at start: the service
    exits non-zero (Fast DDS refuses the participant) and check-identity names the reason."""
    check_start = s.learner("goal0", s.profile("learner"), "--wait-timeout", 1, name="intact")
    expect_exit(check_start, 3, 30)  # the intact identity starts and waits for an actor
    code, said = check_identity(s, s.profile("learner"))
    check(code == 0 and "ok" in said, "check-identity refuses the intact identity: " + said)
    tampered = os.path.join(s.args.work, "tampered")
    shutil.rmtree(tampered, ignore_errors=True)
    shutil.copytree(os.path.join(s.dir, "learner"), tampered)
    signed = os.path.join(tampered, "permissions.p7s")
    with open(signed) as f:
        text = f.read()
    check("<topic>chorus/params</topic>" in text, "permissions.p7s is not a clear-signed document")
    with open(signed, "w") as f:  # a learner granting itself the transitions topic
        f.write(text.replace("<topic>chorus/params</topic>", "<topic>chorus/transitions</topic>", 1))
    foreign = s.make(os.path.join(s.args.work, "foreign"), "learner")
    forged = os.path.join(s.args.work, "forged")
    shutil.rmtree(forged, ignore_errors=True)
    shutil.copytree(os.path.join(s.dir, "learner"), forged)
    shutil.copy(os.path.join(foreign, "learner", "permissions.p7s"), os.path.join(forged, "permissions.p7s"))
    learner_dir = os.path.join(s.dir, "learner")
    for name, directory in [("tampered", tampered), ("forged", forged)]:
        with open(s.profile("learner")) as f:
            xml = f.read().replace(learner_dir + "/permissions.p7s", directory + "/permissions.p7s")
        profile = os.path.join(directory, "profiles.xml")
        with open(profile, "w") as f:
            f.write(xml)
        p = s.learner("goal0", profile, "--wait-timeout", 1, name=name)
        code = p.wait(30)
        text = re.sub(r"\x1b\[[0-9;]*m", "", p.text())
        check(code not in (0, 3), "%s permissions: the learner started (exit %s):\n%s" % (name, code, text[-2000:]))
        fatal = [line for line in text.splitlines() if "fatal" in line]
        check(any("cannot create a participant" in line and "with the DDS-Security identity in " + directory in line
                  and "check-identity" in line for line in fatal),
              "%s permissions: exit %s without the participant error naming the identity:\n%s" % (
                  name, code, text[-2000:]))
        checked, said = check_identity(s, profile)
        check(checked == 1 and "permissions.p7s: signature does not verify" in said,
              "check-identity on the %s permissions: exit %d: %s" % (name, checked, said))
        print("%s permissions: service exit %d (%s); check-identity: %s" % (name, code, fatal[-1].strip(), said))


def test_monitor(s):
    """The monitor identity reads the secure stream; a monitor without identity reads nothing."""
    import json
    a = s.actor(s.profile("actor"), "--steps", 0, "--rate", 5000)
    wait_for_log(a, r"actor: step [1-9]", 30, "the actor stepping")
    seen = {}
    for name, profile in [("monitor", s.profile("monitor")), ("plain", s.plain())]:
        p = s.h.start("hz-" + name, "chorus-monitor", "hz", "transitions", "--once", "--duration", 3, "--json",
                      "--profiles", profile, "--domain", s.h.domain, dds=False)
        expect_exit(p, 0, 30)
        seen[name] = json.loads(p.text()[p.text().index("{"):])
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    check(seen["monitor"]["samples"] > 0 and seen["monitor"]["steps_per_second"] > 1000,
          "the monitor identity saw %s" % seen["monitor"])
    check(seen["plain"]["samples"] == 0 and seen["plain"]["writers"] == 0, "a monitor without identity saw %s" %
          seen["plain"])
    print("monitor identity: %d batches in 3 s (%.0f steps/s); without identity: %d samples, %d writers" % (
        seen["monitor"]["samples"], seen["monitor"]["steps_per_second"], seen["plain"]["samples"],
        seen["plain"]["writers"]))


def test_dashboard(s):
    """chorus-monitor serve with the monitor identity shows a secured system's learners and
    their curves; the same dashboard without an identity shows nothing of it."""
    sys.path.insert(0, os.path.join(os.path.dirname(HERE), "dashboard"))
    from test_dashboard import TASKS, fetch, wait_for_curves  # the dashboard test's HTTP part
    import json
    dashboards = {}
    for name, profile in [("monitor", s.profile("monitor")), ("plain", s.plain())]:
        d = s.h.start("serve-" + name, "chorus-monitor", "serve", "--port", 0, "--profiles", profile, "--domain",
                      s.h.domain, dds=False)
        dashboards[name] = wait_for_log(d, r"serving (http://\S+/)", 30, "the %s dashboard's address" % name).group(1)
    # The dashboards first, and a 20-s run: every secure pair authenticates on its own, and under
    # load the dashboard's handshake with a learner can outlast a 5-s run (seen locally).
    learners = [s.learner(t, s.profile("learner"), "--eval-every", 1000, "--preset", "recommended") for t in TASKS]
    a = s.actor(s.profile("actor"), "--behavior", "switching", "--steps", 40000, "--rate", 2000, "--wait-learners",
                len(TASKS))
    state = wait_for_curves(dashboards["monitor"], 3, 90)
    check({l["task"] for l in state["learners"]} == set(TASKS), "secure dashboard learners: %s" % state["learners"])
    check(state["actors"], "the secure dashboard shows no actor")
    plain = json.loads(fetch(dashboards["plain"] + "api/state")[2])
    check(not plain["learners"] and not plain["actors"] and not any(plain["curves"].values()),
          "a dashboard without identity saw the secure system: %s" % json.dumps(plain)[:1000])
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    print("secure dashboard (monitor identity): learners %s, curve points %s; without identity: %d learners, "
          "%d actors" % (sorted(l["task"] for l in state["learners"]),
                         {t: len(state["curves"][t]) for t in TASKS}, len(plain["learners"]), len(plain["actors"])))


def test_rediscover(s):
    """A secure learner that hears no actor joins again with a new participant every 10 s (Fast
    DDS 2.9.1 can leave one secure pair unauthenticated for good); the new participant is a
    full one: an actor started after the rejoin is followed, and its stream learned whole."""
    learner = s.learner("goal0", s.profile("learner"), "--wait-timeout", 60)
    wait_for_log(learner, r"joining again with a new participant", 30, "the waiting learner's rejoin")
    a = s.actor(s.profile("actor"), "--behavior", "switching", "--steps", 4000, "--wait-learners", 1)
    expect_exit(a, 0, EXIT_TIMEOUT)
    expect_exit(learner, 0, EXIT_TIMEOUT)
    final = load_json(os.path.join(s.h.out("goal0"), "final_params.json"))
    check(final["counters"]["transitions_seen"] == 4000 and final["finished_by"] == "end_of_stream",
          "the rejoined learner saw %s of 4000 steps, finished by %s" % (final["counters"]["transitions_seen"],
                                                                        final["finished_by"]))
    print("secure learner without an actor: joined again after 10 s; then followed an actor and saw 4000 of 4000 "
          "steps")


def refused_at_start(s, name, task, profile, domain=None):
    """A learner with `profile` that must not get a participant: its exit code and the fatal
    line (TestFailure when it started, or failed without naming the identity)."""
    p = s.learner(task, profile, "--wait-timeout", 1, name=name, domain=domain)
    code = p.wait(30)
    text = re.sub(r"\x1b\[[0-9;]*m", "", p.text())
    fatal = [line for line in text.splitlines() if "cannot create a participant" in line]
    check(code not in (0, 3) and fatal, "%s: exit %s without the participant error:\n%s" % (name, code, text[-2000:]))
    return code, fatal[-1].strip()


def bad_identity_names(s):
    """make-identities refuses malformed identity specifications, exit 2 naming the value."""
    bad = [("learner-x:learner:goal 1", "task 'goal 1'"), ("learner-x:learner:go/al", "task 'go/al'"),
           ("learner-x:learner:" + "g" * 65, "task '%s'" % ("g" * 65)), ("learner-x:learner:goal0,", "tasks 'goal0,'"),
           ("pilot-1:pilot", "role 'pilot'"), ("bad/name:learner", "identity name 'bad/name'")]
    for spec, named in bad:
        p = subprocess.run([os.path.join(s.args.source, "deploy", "security", "make-identities"), "--out",
                            os.path.join(s.args.work, "bad-names"), spec], stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, timeout=60)
        check(p.returncode == 2 and named in p.stdout, "make-identities %r: exit %d, expected 2 naming %r: %s" % (
            spec, p.returncode, named, p.stdout.strip()))
    s.make(os.path.join(s.args.work, "good-name"), "learner-x:learner:goal_1-b")  # control: accepted
    return len(bad)


def expired_identity(s):
    """An identity whose permissions expired (made with make-identities' clock two days back)."""
    fake = os.path.join(s.args.work, "fakebin")
    os.makedirs(fake, exist_ok=True)
    with open(os.path.join(fake, "date"), "w") as f:
        f.write('#!/bin/sh\n# two days back: validity from two days ago to yesterday\n'
                'case "$*" in *days*) exec /bin/date -u -d "1 day ago" +%Y-%m-%dT%H:%M:%S ;; esac\n'
                'exec /bin/date -d "2 days ago" "$@"\n')
    os.chmod(os.path.join(fake, "date"), 0o755)
    out = os.path.join(s.args.work, "expired")
    shutil.rmtree(out, ignore_errors=True)
    env = dict(os.environ, PATH=fake + os.pathsep + os.environ["PATH"])
    p = subprocess.run([os.path.join(s.args.source, "deploy", "security", "make-identities"), "--out", out, "learner"],
                       stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=60, env=env)
    check(p.returncode == 0, "make-identities (clock two days back) failed:\n" + p.stdout)
    return os.path.join(out, "learner", "profiles.xml")


def test_identities(s):
    """Identity edge cases: expired permissions and a domain the documents do not cover are
    refused at start (control: the same identity inside its domains starts); one learner
    identity for several tasks serves each of them and no other; malformed names are refused."""
    expired = expired_identity(s)
    code, fatal = refused_at_start(s, "expired", "goal0", expired)
    checked, said = check_identity(s, expired)
    check(checked == 1 and "expired at" in said, "check-identity on the expired identity: exit %d: %s" % (checked, said))
    narrow = s.make(os.path.join(s.args.work, "narrow"), "--domains", "0-10", "learner")
    narrow_profile = os.path.join(narrow, "learner", "profiles.xml")
    uncovered = s.learner("goal0", narrow_profile, "--wait-timeout", 1, name="uncovered-domain")
    code_domain = uncovered.wait(30)
    text = re.sub(r"\x1b\[[0-9;]*m", "", uncovered.text())
    check(code_domain not in (0, 3) and "DDS-Security refused it" in text and "do not cover domain %d" % s.h.domain
          in text, "domains 0-10 on domain %d: exit %s without naming the domain:\n%s" % (
              s.h.domain, code_domain, text[-2000:]))
    inside = s.learner("goal0", narrow_profile, "--wait-timeout", 1, name="covered-domain", domain=7)
    expect_exit(inside, 3, 30)  # control: a participant on domain 7, waiting for an actor
    s.make(s.dir, "learner-multi:learner:goal0,goal2")
    multi = s.profile("learner-multi")
    rates = run_pair(s, s.profile("actor"), [("goal0", multi), ("goal2", multi)], 30000, 3)
    wrong = s.learner("goal1", multi, "--wait-timeout", 4, name="multi-goal1")
    wrong_code = wrong.wait(30)
    text = re.sub(r"\x1b\[[0-9;]*m", "", wrong.text())
    check(wrong_code not in (0, 3) and "DDS-Security refused it" in text and "chorus.task.goal1" in text,
          "chorus-learner --task goal1 with the goal0,goal2 identity: exit %s:\n%s" % (wrong_code, text[-2000:]))
    names = bad_identity_names(s)
    print("expired: exit %d (%s), check-identity: %s; domains 0-10 on domain %d: exit %d, on 7: starts; identity "
          "for goal0,goal2: both learn (%s), goal1 refused (exit %d); %d malformed names refused" % (
              code, fatal[:90], said, s.h.domain, code_domain, rates, wrong_code, names))


def test_multi_task(s):
    """One learner process of two tasks under one identity covering both (learner-mix:learner:
    goal0,goal2): both tasks' parameters reach the secure actor from their partitions and both
    learn. The same process asked for a task its identity lacks (goal1) exits 2 at start,
    naming the task and the one-identity rule."""
    s.make(s.dir, "learner-mix:learner:goal0,goal2")
    mix = s.profile("learner-mix")
    wrong = s.h.start("multi-wrong", "chorus-learner", "--task", "goal0,goal1", "--wait-timeout", 1, "--profiles", mix,
                      "--domain", s.h.domain, dds=False)
    code = wrong.wait(30)
    text = re.sub(r"\x1b\[[0-9;]*m", "", wrong.text())
    check(code == 2 and "task goal1" in text and "DDS-Security refused it" in text and "one identity" in text,
          "goal0,goal1 with the goal0,goal2 identity: exit %s (expected 2):\n%s" % (code, text[-2000:]))
    multi = s.h.start("multi", "chorus-learner", "--task", "goal0,goal2", "--out", s.h.out("multi"),
                      "--status-period", 0.5, "--profiles", mix, "--domain", s.h.domain, dds=False)
    a = s.actor(s.profile("actor"), "--behavior", "switching", "--steps", 60000, "--seed", 5, "--wait-learners", 1)
    expect_exit(a, 0, EXIT_TIMEOUT)
    expect_exit(multi, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(s.h.out("actor"), "actor.json"))
    joined = sorted({e["task"] for e in summary["schedule_events"] if e["event"] == "joined"})
    check(joined == ["goal0", "goal2"], "tasks joined the secure actor's schedule: %s (expected goal0, goal2)" % joined)
    rates = []
    for t in ("goal0", "goal2"):
        final = load_json(os.path.join(s.h.out("multi"), t, "final_params.json"))
        check(final["steps"] == 60000 and final["finished_by"] == "end_of_stream",
              "%s: %s steps, finished by %s" % (t, final["steps"], final["finished_by"]))
        rows = read_curves(os.path.join(s.h.out("multi"), t, "curves.csv"))
        first, last = float(rows[0][5]), float(rows[-1][5])
        check(last >= 2.0 * first and last >= first + 10.0, "%s did not learn: %.2f -> %.2f" % (t, first, last))
        rates.append("%s %.2f -> %.2f" % (t, first, last))
    print("one identity for goal0,goal2: goal1 refused (exit 2); both joined and learned: %s" % "; ".join(rates))


TESTS = {"rediscover": test_rediscover, "identities": test_identities, "learn": test_learn, "monitor": test_monitor,
         "dashboard": test_dashboard,
         "encrypted": test_encrypted, "no_identity": test_no_identity, "wrong_role": test_wrong_role, "tampered": test_tampered, "foreign_task": test_foreign_task,
         "multi_task": test_multi_task}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=sorted(TESTS))
    parser.add_argument("--bin", required=True)
    parser.add_argument("--rogue", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--source", required=True)
    args = parser.parse_args()
    args.bin, args.rogue, args.work = (os.path.abspath(x) for x in (args.bin, args.rogue, args.work))
    if not shutil.which("openssl"):
        print("SKIP %s: openssl not found" % args.test)
        return SKIP
    start = time.monotonic()
    h = Harness(args.bin, args.work, args.domain)
    try:
        with h:
            code = TESTS[args.test](Secure(h, args))
    except TestFailure as e:
        print("FAIL %s (%.1f s): %s" % (args.test, time.monotonic() - start, e))
        print_log_tails(h)
        return 1
    if code == SKIP:
        return SKIP
    print("PASS %s (%.1f s)" % (args.test, time.monotonic() - start))
    return 0


if __name__ == "__main__":
    sys.exit(main())
