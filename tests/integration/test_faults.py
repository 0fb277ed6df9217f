"""Fault-injection and bad-input tests of the distributed service (issue 7): real chorus-actor /
chorus-learner / chorus-launch / chorus-monitor processes over real DDS, one domain per test.
Run by ctest: test_faults.py TEST --bin DIR --work DIR --domain N --source DIR."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chorus_processes import (Skip, TestFailure, check, expect_exit, load_json, main, read_curves, wait_for_log,
                              wait_for_step)
from test_distributed import EXIT_TIMEOUT, actor, learned, learner, udp_only

TASKS = ["goal0", "goal1", "goal2", "goal3"]
STATUS_LINE = re.compile(r": step (\d+) .* gaps \d+ v(\d+)$", re.M)


def wait_until(predicate, timeout, what):
    """Polls `predicate` until it returns a true value (returned), within `timeout` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        value = predicate()
        if value:
            return value
        time.sleep(0.05)
    raise TestFailure("no %s within %.0f s" % (what, timeout))


def wait_quiescent(process, since, timeout):
    """Waits until two consecutive status lines of learner `process` printed after its first
    `since` ones report the same step and parameter version (it consumed everything that
    reached it and publishes no more); returns that (step, version)."""
    def settled():
        lines = [(int(m.group(1)), int(m.group(2))) for m in STATUS_LINE.finditer(process.text())][since:]
        if process.poll() is not None:
            raise TestFailure("%s exited (%s) while waiting for it to settle" % (process.name, process.code))
        return lines[-1] if len(lines) >= 2 and lines[-1] == lines[-2] else None
    return wait_until(settled, timeout, process.name + " settling")


def status_lines(process):
    return len(STATUS_LINE.findall(process.text()))


def epoch_of(actor_process):
    """The epoch an actor logged at start ("actor ID epoch E: ...")."""
    return int(wait_for_log(actor_process, r"actor [0-9a-f]{16} epoch (\d+):", 30, "the actor's epoch").group(1))


def test_actor_restart(h):
    """kill -9 the actor and restart it (same --actor-id): the new one has a new epoch, takes
    every learner's latest parameters (TRANSIENT_LOCAL) before its first step, and every
    learner resets its trace, keeps its parameters and goes on to the new stream's end.

    Every process of the restart uses the UDP-only profile. On shared memory, Fast DDS 2.9
    can lose the restarted actor's traffic for good (eProsima/Fast-DDS#4728, fixed upstream
    after 2.9): the new process may take over the killed one's shared-memory port, removing its
    segment while the surviving learners keep writing into the removed one; both sides stay
    matched and no data flows. This test hit it once in a loaded CI trial (the new actor,
    matched to 5 readers, never received a parameter, and the learners never saw its EnvSpec).
    docs/reliability.md says so."""
    actor_id = 4242
    udp = udp_only(h)
    # Two actors started together under one id get different epochs (with whole seconds of
    # time(nullptr) they mostly shared one). Another domain, no learners: they only announce.
    twins = [h.start("twin%d" % i, "chorus-actor", "--actor-id", actor_id, "--steps", 0, "--wait-learners", 1,
                     "--domain", h.domain + 1, dds=False) for i in range(2)]
    twin_epochs = [epoch_of(t) for t in twins]
    for t in twins:
        t.signal(signal.SIGKILL)
        t.wait(10)
    check(twin_epochs[0] != twin_epochs[1], "two actor starts got the same epoch %d" % twin_epochs[0])

    common = ["--actor-id", actor_id, "--behavior", "switching", "--flow", "lossless", "--seed", 21] + udp
    learners = {t: learner(h, t, "--publish-every", 100, *udp) for t in TASKS}
    first = h.start("actor-a", "chorus-actor", *common, "--steps", 0, "--rate", 20000, "--wait-learners", 4,
                    "--status-period", 0.25)
    epoch_a = epoch_of(first)
    killed_at = wait_for_step(first, 40000, 60)
    since = {t: status_lines(p) for t, p in learners.items()}
    first.signal(signal.SIGKILL)
    check(first.wait(10) == -signal.SIGKILL, "actor A was not killed")
    # What each learner last published (and the DDS history now holds for a new actor).
    last = {t: wait_quiescent(p, since[t], 30) for t, p in learners.items()}
    before_rows = {t: read_curves(os.path.join(h.out(t), "curves.csv")) for t in TASKS}

    # A monitor reading the stream from the new actor's first batches on: the actor waits for
    # 5 matched readers (4 learners + it) before it steps.
    # Paced slowly enough that its best-effort history (16 batches) keeps the first batches.
    echo = h.start("echo", "chorus-monitor", "echo", "transitions", "--json", "--full", "--count", 20, *udp)
    steps_b = 20000
    second = actor(h, *common, "--steps", steps_b, "--rate", 5000, "--wait-learners", 5)
    epoch_b = epoch_of(second)
    check(epoch_b != epoch_a, "the restarted actor reused epoch %d" % epoch_a)
    expect_exit(second, 0, EXIT_TIMEOUT)
    for p in learners.values():
        expect_exit(p, 0, EXIT_TIMEOUT)
    expect_exit(echo, 0, 30)

    # The restarted actor took the latest parameters of every task before stepping.
    joined = {m.group(1): (int(m.group(2)), int(m.group(3))) for m in re.finditer(
        r"task (\S+) joined the schedule at step (\d+) \(learner [0-9a-f]+, version (\d+)\)", second.text())}
    for t in TASKS:
        check(t in joined and joined[t][0] == 0 and joined[t][1] >= last[t][1],
              "%s: joined %s, learner's last version %d" % (t, joined.get(t), last[t][1]))
    batches = [json.loads(line)["data"] for line in echo.text().splitlines() if line.startswith("{")]
    batches = sorted((b for b in batches if b["epoch"] == epoch_b), key=lambda b: b["first_seq"])
    # The monitor's reader is best effort: the writer may count it matched (the actor waits
    # for that) a moment before the reader has matched the writer, and over UDP the first
    # batches can then pass it by. Step 0 itself is covered by "joined ... at step 0" above.
    check(batches and batches[0]["first_seq"] <= 500, "the monitor saw none of the new actor's first 5 batches: %s" % (
        [b["first_seq"] for b in batches]))
    seen_policies = set()
    for b in batches:
        for i, (policy, version) in enumerate(zip(b["behavior_policy"], b["param_version"])):
            check(policy >= 0, "step %d acted with the initial policy" % (b["first_seq"] + i))
            task = TASKS[policy]
            seen_policies.add(task)
            check(version >= last[task][1], "step %d acted with %s version %d, older than the learner's last %d" % (
                b["first_seq"] + i, task, version, last[task][1]))
    check(seen_policies == set(TASKS), "the first %d batches followed only %s" % (len(batches), sorted(seen_policies)))

    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    check(summary["epoch"] == epoch_b and summary["completed"], "actor B summary: %s" % summary)
    for t, p in learners.items():
        check(re.search(r"actor [0-9a-f]{16} restarted \(epoch %d -> %d\)" % (epoch_a, epoch_b), p.text()),
              t + " did not notice the restart")
        final = load_json(os.path.join(h.out(t), "final_params.json"))
        c = final["counters"]
        check(final["finished_by"] == "end_of_stream" and final["steps"] == steps_b and final["epoch"] == epoch_b,
              "%s: %s at step %s, epoch %s" % (t, final["finished_by"], final["steps"], final["epoch"]))
        check(c["epoch_changes"] == 1 and c["trace_resets"] >= 1 and c["gaps"] == 0 and c["duplicates"] == 0,
              "%s counters: %s" % (t, c))
        check(final["version"] > last[t][1], "%s: version %d did not continue past %d" % (
            t, final["version"], last[t][1]))
        # Parameters kept: the first evaluation on the new stream is near the last one on the old.
        rows = read_curves(os.path.join(h.out(t), "curves.csv"))
        before, after = before_rows[t], rows[len(before_rows[t]):]
        check(before and after and int(after[0][2]) < int(before[-1][2]), "%s: no curve rows after the restart" % t)
        initial, last_before, first_after = float(before[0][5]), float(before[-1][5]), float(after[0][5])
        check(first_after > 0.8 * last_before and first_after > 2 * initial,
              "%s: goal rate %.2f after the restart vs %.2f before (random %.2f)" % (t, first_after, last_before,
                                                                                      initial))
        print("%s: last version %d before, joined with %d, final %d; goal rate %.1f -> %.1f across the restart" % (
            t, last[t][1], joined[t][1], final["version"], last_before, first_after))
    print("actor killed at step ~%d (epoch %d); restarted as epoch %d; twin starts got epochs %s; %d batches "
          "checked from step %d" % (killed_at, epoch_a, epoch_b, twin_epochs, len(batches), batches[0]["first_seq"]))


def long_lease_profiles(h, seconds):
    """deploy/qos/chorus-shm-udp.xml with a participant lease of `seconds` (a stopped process
    sends no announcements; with the default 4 s it would be dropped as dead)."""
    with open(os.path.join(h.source, "deploy", "qos", "chorus-shm-udp.xml")) as f:
        text = f.read()
    lease = "<leaseDuration><sec>4</sec></leaseDuration>"
    check(lease in text, "chorus-shm-udp.xml has no 4 s lease to lengthen")
    path = os.path.join(h.work, "long-lease.xml")
    with open(path, "w") as f:
        f.write(text.replace(lease, "<leaseDuration><sec>%d</sec></leaseDuration>" % seconds))
    return path


def test_lossless_pause(h):
    """lossless: a learner stopped (SIGSTOP) stalls the actor, which resumes after SIGCONT;
    nothing is lost: every learner consumes every step once, in order. With Fast DDS data sharing,
    where the learners read the samples in place in the actor's pool (2 gaps before the lossless
    profile's extra_samples)."""
    steps = 200000
    profiles = long_lease_profiles(h, 20)
    sharing = ["--data-sharing", "auto"]
    learners = {t: learner(h, t, "--profiles", profiles, *sharing) for t in ["goal0", "goal1", "goal2"]}
    a = actor(h, "--behavior", "switching", "--flow", "lossless", "--steps", steps, "--rate", 40000,
              "--wait-learners", 3, "--seed", 12, "--profiles", profiles, *sharing)
    wait_for_step(a, 40000, 60)
    learners["goal1"].signal(signal.SIGSTOP)
    stopped_at = time.monotonic()
    stall = wait_for_log(a, r"lossless: batch at step (\d+) waiting", 30, "the actor waiting for the slowest learner")
    stalled_step = int(stall.group(1))
    # Nothing moved while it waited: no status line beyond the batch it is stuck on.
    progress = [int(s) for s in re.findall(r"actor: step (\d+) ", a.text())]
    check(max(progress) <= stalled_step, "the actor went on to step %d past its stall at %d" % (max(progress),
                                                                                          stalled_step))
    other = learners["goal0"]
    quiet = wait_quiescent(other, status_lines(other), 30)
    check(quiet[0] <= stalled_step, "goal0 is at step %d beyond the stall at %d" % (quiet[0], stalled_step))
    check(a.poll() is None, "the actor finished while a learner was stopped")
    learners["goal1"].signal(signal.SIGCONT)
    paused_for = time.monotonic() - stopped_at
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners.values():
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == steps, "actor: %s" % summary)
    check(summary["write_failures"] >= 1, "no write waited out its blocking time: %s" % summary)
    check([e for e in summary["schedule_events"] if e["event"] == "left"] == [],
          "a learner left the schedule: %s" % summary["schedule_events"])
    for t in learners:
        final = load_json(os.path.join(h.out(t), "final_params.json"))
        c = final["counters"]
        check(final["finished_by"] == "end_of_stream" and final["steps"] == steps, "%s: %s at %s" % (
            t, final["finished_by"], final["steps"]))
        check(c["gaps"] == 0 and c["steps_missed"] == 0 and c["duplicates"] == 0 and c["transitions_seen"] == steps
              and c["bad_batches"] == 0, "%s lost or repeated steps: %s" % (t, c))
    print("goal1 stopped %.1f s; the actor stalled at step %d (%d write timeouts, blocked %.1f s) and finished; "
          "3 learners consumed all %d steps, zero gaps" % (paused_for, stalled_step, summary["write_failures"],
                                                          summary["blocked_seconds"], steps))


def clean_shm():
    """`fastdds shm clean`: removes the shared-memory files no live process holds."""
    subprocess.run(["fastdds", "shm", "clean"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=60)


def test_lossless_stop_stalled(h):
    """lossless: the actor stopped (SIGINT) while a stopped learner stalls it announces as its
    end only the steps it wrote; after SIGCONT every learner consumes them all and finishes by
    end of stream (the unsent batch was once counted, and the learners waited for it)."""
    profiles = long_lease_profiles(h, 20)
    learners = {t: learner(h, t, "--profiles", profiles) for t in ["goal0", "goal1"]}
    a = actor(h, "--behavior", "switching", "--flow", "lossless", "--steps", 0, "--rate", 40000,
              "--wait-learners", 2, "--seed", 15, "--profiles", profiles)
    wait_for_step(a, 20000, 60)
    learners["goal1"].signal(signal.SIGSTOP)
    stall = wait_for_log(a, r"lossless: batch at step (\d+) waiting", 30, "the actor waiting for the slowest learner")
    a.signal(signal.SIGINT)  # stop while the batch at the stall cannot be written
    # The running learner sees the end announced while goal1 is still stopped.
    announced = int(wait_for_log(learners["goal0"], r"end of its stream at (\d+) steps", 30, "the end").group(1))
    learners["goal1"].signal(signal.SIGCONT)
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners.values():
        expect_exit(p, 0, EXIT_TIMEOUT)
    check(announced >= int(stall.group(1)), "end announced at %d, before the stall at %s" % (announced, stall.group(1)))
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    check(summary["steps"] == announced, "actor.json: %s steps, %d announced" % (summary["steps"], announced))
    for t in learners:
        final = load_json(os.path.join(h.out(t), "final_params.json"))
        c = final["counters"]
        check(final["finished_by"] == "end_of_stream" and final["steps"] == announced and c["gaps"] == 0,
              "%s: %s at step %s of the %d announced, %s" % (t, final["finished_by"], final["steps"], announced, c))
    print("stopped while stalled at step %s: end announced at %d; both learners consumed all of it, 0 gaps" % (
        stall.group(1), announced))


def shm_files():
    return set(os.listdir("/dev/shm")) if os.path.isdir("/dev/shm") else set()


def test_shm_leftovers(h):
    """kill -9 of every process leaves Fast DDS shared-memory files in /dev/shm; the next run on
    the same domain starts, learns and finishes all the same."""
    if not os.path.isdir("/dev/shm"):
        raise TestFailure("no /dev/shm on this machine")
    clean_shm()  # leftovers of earlier runs on this domain would hide this run's
    before = shm_files()
    tasks = ["goal0", "goal2"]
    crashed = [h.start("crashed-" + t, "chorus-learner", "--task", t, "--status-period", 0.5) for t in tasks]
    a = h.start("crashed-actor", "chorus-actor", "--steps", 0, "--rate", 20000, "--wait-learners", 2,
                "--status-period", 0.25)
    wait_for_step(a, 20000, 60)
    for p in crashed + [a]:
        p.signal(signal.SIGKILL)
    for p in crashed + [a]:
        check(p.wait(10) == -signal.SIGKILL, p.name + " was not killed")
    ports = range(7400 + 250 * h.domain, 7400 + 250 * (h.domain + 1))
    left = sorted(shm_files() - before)
    ours = [f for f in left if re.fullmatch(r"fastrtps_port(\d+)(_el)?", f) and int(re.sub(r"\D", "", f)) in ports]
    check(ours, "no shared-memory port files of domain %d left after kill -9 (new files: %s)" % (h.domain, left))
    print("left in /dev/shm after kill -9: %d files, %d of them port files of domain %d (%s ...)" % (
        len(left), len(ours), h.domain, ", ".join(ours[:4])))

    steps = 100000
    learners = [learner(h, t) for t in tasks]
    second = actor(h, "--behavior", "switching", "--steps", steps, "--wait-learners", 2, "--seed", 5)
    expect_exit(second, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    for t in tasks:
        final = load_json(os.path.join(h.out(t), "final_params.json"))
        check(final["steps"] == steps and final["counters"]["gaps"] == 0 and final["finished_by"] == "end_of_stream",
              "%s after the crash: %s steps, %s" % (t, final["steps"], final["counters"]))
        first_rate, last_rate = learned(h, t)
        print("%s on the same domain after the crash: goal rate %.1f -> %.1f, %d steps, 0 gaps" % (
            t, first_rate, last_rate, steps))
    clean_shm()


def test_bad_output_dir(h):
    """chorus-actor / chorus-learner --out that cannot be created or written: exit 2 at start
    (no actor needed, none waited for), naming the directory and the reason. The same cases
    for every user: a read-only directory is a mode-0555 directory, or as root (whom modes do
    not stop) a read-only mount in a mount namespace of its own (skipped without unshare)."""
    blocker = os.path.join(h.work, "a-file")
    with open(blocker, "w") as f:
        f.write("not a directory\n")
    services = [("chorus-actor", ["--steps", 0]), ("chorus-learner", ["--task", "goal0", "--wait-timeout", 60])]
    cases = [(os.path.join(blocker, "out"), "Not a directory"), ("/proc/chorus-out", "cannot create")]
    for i, (out, reason) in enumerate(cases):
        for exe, args in services:
            p = h.start("%s-%d" % (exe, i), exe, *args, "--out", out)
            expect_exit(p, 2, 20)
            check("--out '%s'" % out in p.text() and reason in p.text(), "%s --out %s: message does not name it:\n%s" % (
                exe, out, p.text()))
    readonly = os.path.join(h.work, "read-only")
    os.makedirs(readonly, exist_ok=True)
    if os.geteuid() == 0 and not shutil.which("unshare"):
        raise Skip("root without unshare(1): no way to make a directory root cannot write")
    for exe, args in services:
        command = [os.path.join(h.bin_dir, exe)] + [str(a) for a in args] + ["--domain", str(h.domain), "--out", readonly]
        if os.geteuid() == 0:  # a read-only mount stops root
            command = ["unshare", "-m", "sh", "-c", "mount -t tmpfs -o ro tmpfs %s && exec %s" % (
                readonly, " ".join(command))]
        else:
            os.chmod(readonly, 0o555)
        p = subprocess.run(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=30)
        check(p.returncode == 2 and "--out '%s': the directory is not writable" % readonly in p.stdout,
              "%s --out on a read-only directory: exit %d\n%s" % (exe, p.returncode, p.stdout))
    print("%d unusable --out cases exit 2 at start for both services (%s)" % (
        len(cases) + 1, "read-only mount, as root" if os.geteuid() == 0 else "read-only directory"))


BAD_VALUES = [
    # (executable, arguments, what the message must name) - beyond integration.bad_arguments
    ("chorus-actor", ["--switch-every", "0"], "--switch-every 0"),
    ("chorus-actor", ["--gamma", "1.5"], "--gamma 1.5"),
    ("chorus-actor", ["--status-period", "0"], "--status-period 0"),
    ("chorus-actor", ["--batch", "100001"], "--batch 100001"),
    ("chorus-actor", ["--steps", "-1"], "--steps: -1 is out of range"),  # was read as 2^64 - 1
    ("chorus-actor", ["--max-lag", "-1"], "--max-lag: -1 is out of range"),
    ("chorus-actor", ["--seed", "x"], "--seed"),
    ("chorus-actor", ["--log-level", "loud"], "loud"),
    ("chorus-learner", ["--task", "goal0", "--publish-every", "0"], "--publish-every 0"),
    ("chorus-learner", ["--task", "goal0", "--ownership-strength", "-1"], "--ownership-strength -1"),
    ("chorus-learner", ["--task", "goal0", "--ownership-strength", "2147483648"], "--ownership-strength = 2147483648"),
    ("chorus-learner", ["--task", "goal0", "--system", "a.b"], "system name 'a.b'"),
    ("chorus-learner", ["--task", "goal0", "--system", "lab", "--history", "/nonexistent"],
     "--history with --system lab and no --actor-id"),
    ("chorus-actor", ["--system", "lab*"], "system name 'lab*'"),
    ("chorus-monitor", ["list", "--system", "a b"], "system name 'a b'"),
    ("chorus-record", ["--system", "a/b", "--out", "/tmp/unused"], "system name 'a/b'"),
    ("chorus-learner", ["--task", "goal0", "--checkpoint-every", "0"], "--checkpoint-every 0"),
    ("chorus-learner", ["--task", "goal0", "--wait-timeout", "0"], "--wait-timeout 0"),
    ("chorus-learner", ["--task", "goal0", "--end-grace", "-1"], "--end-grace -1"),
    ("chorus-learner", ["--task", "goal0", "--alpha", "-3"], "alpha -3"),
    ("chorus-learner", ["--task", "goal0", "--truncate", "-1"], "truncate -1"),
    ("chorus-learner", ["--task", "goal0", "--baseline", "median"], "median"),
    ("chorus-learner", ["--task", "goal0", "--step", "sideways"], "sideways"),
    ("chorus-learner", ["--task", "goal0", "--eval-every", "-1"], "--eval-every: -1 is out of range"),
    ("chorus-learner", ["--task", "goal0", "--domain", "233"], "--domain 233"),
    ("chorus-experiment", ["--steps", "-1"], "--steps: -1 is out of range"),
    ("chorus-launch", ["--progress", "-1", "x.yaml"], "--progress"),
    ("chorus-launch", ["--set", "novalue", "x.yaml"], "novalue"),
    ("chorus-launch", ["--system", "a.b", os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "deploy",
                                                      "launch", "maze-4tasks.yaml")], "system name 'a.b'"),
]


def test_bad_values(h):
    """Out-of-range and malformed flag values of every tool: exit 2 at once, naming the flag
    and the value (a negative value of an unsigned flag is no longer read as 2^64 - 1)."""
    for i, (exe, args, needle) in enumerate(BAD_VALUES):
        p = h.start("bad%d" % i, exe, *args, dds=False)
        expect_exit(p, 2, 20)
        check(needle in p.text(), "%s %s: message does not name %r:\n%s" % (exe, " ".join(args), needle, p.text()))
    print("%d bad values exit 2 naming the flag and value" % len(BAD_VALUES))


LAUNCH_CASES = [
    # (file name, content, what the message must say)
    ("syntax.yaml", "processes:\n  - name: a\n    command: /bin/true\n    args: [x, y\n",
     r"syntax\.yaml:\d+: YAML syntax error"),
    ("unknown-key.yaml", "name: t\nstop_timout: 3\nprocesses:\n  - name: a\n    command: /bin/true\n",
     r"unknown-key\.yaml:2: unknown key 'stop_timout' in the launch file"),
    ("unknown-process-key.yaml", "processes:\n  - name: a\n    comand: /bin/true\n",
     r"unknown-process-key\.yaml:3: unknown key 'comand' in a process"),
    ("no-command.yaml", "processes:\n  - name: a\n    args: [x]\n", r"no-command\.yaml:2: process 'a' has no 'command'"),
    ("empty-command.yaml", "processes:\n  - name: a\n    command: ''\n", r"empty-command\.yaml:3: .*empty command"),
    ("no-processes.yaml", "name: t\n", r"no-processes\.yaml: 'processes' must be a non-empty list"),
    ("not-a-map.yaml", "- a\n- b\n", r"not-a-map\.yaml: a launch file is a YAML map"),
    ("bad-timeout.yaml", "stop_timeout: soon\nprocesses:\n  - name: a\n    command: /bin/true\n",
     r"bad-timeout\.yaml:1: stop_timeout: 'soon' is not a number"),
    ("negative-timeout.yaml", "stop_timeout: -1\nprocesses:\n  - name: a\n    command: /bin/true\n",
     r"negative-timeout\.yaml:1: stop_timeout must be > 0"),
    ("bad-respawn.yaml", "processes:\n  - name: a\n    command: /bin/true\n    respawn: maybe\n",
     r"bad-respawn\.yaml:4: respawn: 'maybe' is not true or false"),
    ("bad-max-respawns.yaml", "processes:\n  - name: a\n    command: /bin/true\n    max_respawns: -2\n",
     r"bad-max-respawns\.yaml: process a: max_respawns must be >= 0"),
    ("args-not-list.yaml", "processes:\n  - name: a\n    command: /bin/true\n    args: x\n",
     r"args-not-list\.yaml:4: args of process 'a' must be a list"),
    ("twice.yaml", "processes:\n  - name: a\n    command: /bin/true\n  - name: a\n    command: /bin/true\n",
     r"twice\.yaml:4: process name 'a' used twice"),
    ("unknown-var.yaml", "processes:\n  - name: a\n    command: /bin/true\n    args: ['${nope}']\n",
     r"unknown-var\.yaml: process a: unknown variable \$\{nope\}"),
]


def test_bad_launch_files(h):
    """Malformed launch files: chorus-launch exits 2 with a message naming the file (and line)
    and the problem, and starts nothing."""
    for i, (name, text, pattern) in enumerate(LAUNCH_CASES):
        path = os.path.join(h.work, name)
        with open(path, "w") as f:
            f.write(text)
        p = h.start("launch-%d" % i, "chorus-launch", path, dds=False)
        expect_exit(p, 2, 20)
        check(re.search(r"chorus-launch: error: " + re.escape(os.path.dirname(path)) + "/" + pattern, p.text()),
              "%s: message does not match %r:\n%s" % (name, pattern, p.text()))
        check("exited with code" not in p.text(), name + ": a process was started")
    print("%d malformed launch files: exit 2, file, line and problem named, nothing started" % len(LAUNCH_CASES))


TESTS = {name[len("test_"):]: f for name, f in list(globals().items()) if name.startswith("test_") and callable(f)}

if __name__ == "__main__":
    sys.exit(main(TESTS))
