"""Process-level tests of claims that had none (issue 15's gap list): a learner stopped longer
than the lease, the --max-lag bound, on-policy learners and the crawler over DDS, checkpoint
refusals, and the monitor's read-only guarantees. Each has a control that would fail with the
fault it looks for. Run by ctest: test_gaps.py TEST --bin DIR --work DIR --domain N."""
import json
import os
import re
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chorus_processes import (Process, check, expect_exit, load_json, main, read_curves, wait_for_count,  # noqa: E402
                              wait_for_log, wait_for_step)
from test_distributed import EXIT_TIMEOUT, actor, learned, learner, udp_only  # noqa: E402


def finals(h, tasks):
    """{task: final_params.json}."""
    return {t: load_json(os.path.join(h.out(t), "final_params.json")) for t in tasks}


def test_lease_rejoin(h):
    """lossless: a learner stopped longer than the participant lease is dropped from the stream
    and the schedule; after SIGCONT it is rediscovered, rejoins, sees exactly one gap and
    finishes the stream. Control: the other learner, never stopped, has no gap."""
    udp = udp_only(h)
    goal0, goal1 = learner(h, "goal0", *udp), learner(h, "goal1", *udp)
    a = actor(h, "--behavior", "switching", "--steps", 0, "--rate", 20000, "--wait-learners", 2, "--seed", 4, *udp)
    wait_for_step(a, 20000, 60)
    goal1.signal(signal.SIGSTOP)
    wait_for_log(a, r"task goal1 left the schedule at step (\d+)", 30, "goal1 dropped after the lease")
    resumed_from = wait_for_step(a, 0, 10)
    wait_for_step(a, resumed_from + 20000, 30)  # the actor goes on without it
    goal1.signal(signal.SIGCONT)
    wait_for_count(a, r"task goal1 joined the schedule", 2, 30, "goal1 rejoining")
    rejoined = wait_for_step(a, 0, 10)
    wait_for_step(a, rejoined + 20000, 30)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    for p in [goal0, goal1]:
        expect_exit(p, 0, EXIT_TIMEOUT)
    steps = load_json(os.path.join(h.out("actor"), "actor.json"))["steps"]
    f = finals(h, ["goal0", "goal1"])
    stopped, control = f["goal1"]["counters"], f["goal0"]["counters"]
    check(f["goal1"]["finished_by"] == "end_of_stream" and f["goal1"]["steps"] == steps,
          "goal1 finished by %s at step %s of %s" % (f["goal1"]["finished_by"], f["goal1"]["steps"], steps))
    check(stopped["gaps"] == 1 and stopped["steps_missed"] > 0, "goal1: %d gaps, %d steps missed, expected 1 gap" % (
        stopped["gaps"], stopped["steps_missed"]))
    check(stopped["transitions_seen"] + stopped["steps_missed"] == steps,
          "goal1: %d seen + %d missed != %d steps" % (stopped["transitions_seen"], stopped["steps_missed"], steps))
    check(control["gaps"] == 0 and control["transitions_seen"] == steps, "goal0 (never stopped): %s" % control)
    print("goal1 stopped past the lease: dropped, rejoined, 1 gap of %d steps, %d + %d = %d steps; goal0: 0 gaps" % (
        stopped["steps_missed"], stopped["transitions_seen"], stopped["steps_missed"], steps))


def max_lag_run(h, name, max_lag):
    """Actor (lossless, full speed, `--max-lag max_lag`) + goal0/goal1 learners publishing every
    100 steps; goal1 is stopped until the actor reports it waits (for fresh θ with a bound, for
    the stopped reader's acknowledgements without one), then resumed. The actor's summary."""
    prefix = name + "-"
    learners = [h.start(prefix + t, "chorus-learner", "--task", t, "--out", h.out(prefix + t), "--publish-every", 100,
                        "--status-period", 0.5) for t in ["goal0", "goal1"]]
    a = h.start(prefix + "actor", "chorus-actor", "--out", h.out(prefix + "actor"), "--status-period", 0.25,
                "--behavior", "switching", "--flow", "lossless", "--batch", 64, "--steps", 400000, "--seed", 8,
                "--wait-learners", 2, "--max-lag", max_lag)
    wait_for_step(a, 50000, 60)
    stopped_at = len(a.text())  # only what the actor logs after the stop counts
    learners[1].signal(signal.SIGSTOP)
    waiting = r"waiting [0-9.]+ s for parameters newer than" if max_lag else r"lossless: batch at step \d+ waiting"
    # Either wait may hold the actor first (with a bound, lossless writes can block before θ is
    # stale), each in pieces too short for its 2-s warning: a status line under 1000 steps/s
    # also shows the actor held back by the stopped learner.
    waiting = "(%s)|(step \\d+ \\d{1,3} steps/s)" % waiting
    wait_for_log(a, waiting, 30, "the actor waiting for the stopped learner", after=stopped_at)
    learners[1].signal(signal.SIGCONT)
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    return load_json(os.path.join(h.out(prefix + "actor"), "actor.json"))


def test_max_lag_bound(h):
    """--max-lag N (lossless): at every batch start the stalest θ the behavior uses is at most
    max(N, publish_every + batch) steps old, even while a learner is stopped. Control: without
    the bound the same run lets θ fall far behind."""
    bound = max(300, 100 + 64)
    bounded = max_lag_run(h, "bounded", 300)
    free = max_lag_run(h, "free", 0)
    check(bounded["max_params_lag_steps"] <= bound and bounded["lag_wait_seconds"] > 0,
          "--max-lag 300: θ up to %d steps old (bound %d), waited %.2f s" % (
              bounded["max_params_lag_steps"], bound, bounded["lag_wait_seconds"]))
    check(free["max_params_lag_steps"] > 4 * bound, "without --max-lag θ stayed within %d steps: the run cannot "
          "show the bound" % free["max_params_lag_steps"])
    print("--max-lag 300: stalest θ %d steps (bound %d), %.2f s waited; without: %d steps" % (
        bounded["max_params_lag_steps"], bound, bounded["lag_wait_seconds"], free["max_params_lag_steps"]))


def test_onpolicy_over_dds(h):
    """--mode onpolicy learners over DDS learn only from their own policy's steps (the others
    counted as skipped) and still learn; control: an off-policy learner of the same run trains on
    every step."""
    on = [learner(h, t, "--mode", "onpolicy") for t in ["goal0", "goal2"]]
    off = learner(h, "goal3")
    a = actor(h, "--behavior", "switching", "--steps", 150000, "--wait-learners", 3, "--seed", 5)
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in on + [off]:
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    f = finals(h, ["goal0", "goal2", "goal3"])
    for t in ["goal0", "goal2"]:
        c = f[t]["counters"]
        own = summary["steps_by_policy"].get(t, 0)
        check(f[t]["method"] == "onpolicy" and c["steps_trained"] == own and c["steps_skipped_other"] ==
              150000 - own, "%s: trained %d, skipped %d; the actor followed it %d of 150000 steps" % (
                  t, c["steps_trained"], c["steps_skipped_other"], own))
        first, last = learned(h, t, factor=1.5)
        print("%s on-policy: trained on its own %d steps, skipped %d; goal rate %.1f -> %.1f" % (
            t, own, c["steps_skipped_other"], first, last))
    c = f["goal3"]["counters"]
    check(c["steps_trained"] == 150000 and c["steps_skipped_other"] == 0, "off-policy goal3: %s" % c)


def test_crawler_equivalence(h):
    """The crawler over DDS (grid features, fixed behavior, lossless): the forward and backward
    learners' θ and curves equal chorus-experiment's bit for bit."""
    check_crawler_equivalence(h, [])


# A spread that changes every part of the behavior: factor, floor, a share, from a later step.
SPREAD_FLAGS = ["--behavior-widen", 1.5, "--behavior-sigma-floor", 0.2, "--behavior-explore-share", 0.5,
                "--behavior-widen-from", 1000]


def test_crawler_spread_equivalence(h):
    """The same with chorus-actor's behavior spread (SPREAD_FLAGS): the actor publishes the
    mixture's density, so the learners' θ and curves still equal chorus-experiment's (given the
    same flags) bit for bit; an actor that ignored the flags would give other θ. actor.json
    records the spread, and the steps drawn from the widened policy are within 5 binomial
    standard errors of share x (steps - from)."""
    steps = check_crawler_equivalence(h, SPREAD_FLAGS)
    spread = load_json(os.path.join(h.out("actor"), "actor.json"))["behavior_spread"]
    given = dict(zip([f[2:].replace("-", "_") for f in SPREAD_FLAGS[::2]], SPREAD_FLAGS[1::2]))
    check(all(spread[k] == v for k, v in given.items()), "actor.json behavior_spread %s, expected %s" % (spread, given))
    n = steps - given["behavior_widen_from"]
    print("actor.json: %d of %d steps widened (expected %s)" % (
        spread["widened_steps"], n, check_widened_share(spread, n, given["behavior_explore_share"])))


def check_widened_share(spread, n, p):
    """Checks actor.json's widened_steps against a share `p` of `n` steps, within 5 binomial
    standard errors; returns the band as text."""
    band = 5 * (n * p * (1 - p)) ** 0.5
    check(abs(spread["widened_steps"] - n * p) <= band,
          "%d widened steps, expected %.0f +- %.0f" % (spread["widened_steps"], n * p, band))
    return "%.0f +- %.0f" % (n * p, band)


def test_crawler_launch_spread(h):
    """deploy/launch/crawler-2tasks.yaml passes its preset to the actor as to the learners: with
    its default, recommended, actor.json records the preset's behavior spread (floor 0.01, share
    0.1) and a share 0.1 of the steps widened (5 binomial standard errors), and both learners
    finish the stream. Control: with --set preset=paper no step is widened."""
    steps, share = 3000, 0.1
    spreads = {}
    for name, extra in [("recommended", []), ("paper", ["--set", "preset=paper"])]:
        launch = h.start(name, "chorus-launch", os.path.join(h.source, "deploy", "launch", "crawler-2tasks.yaml"),
                         "--domain", h.domain, "--out", h.out(name), "--set", "steps=%d" % steps, "--set",
                         "eval_every=1000", "--set", "eval_steps=200", *extra, dds=False)
        expect_exit(launch, 0, EXIT_TIMEOUT)
        for t in ["forward", "backward"]:
            final = load_json(os.path.join(h.out(name), t, "final_params.json"))
            check(final["steps"] == steps, "%s %s: %s steps of %d" % (name, t, final["steps"], steps))
        actor_summary = load_json(os.path.join(h.out(name), "actor", "actor.json"))
        check(actor_summary["preset"] == name, "%s: actor.json preset %s" % (name, actor_summary.get("preset")))
        spreads[name] = actor_summary["behavior_spread"]
    got, plain = spreads["recommended"], spreads["paper"]
    check(got["behavior_sigma_floor"] == 0.01 and got["behavior_explore_share"] == share,
          "actor.json behavior_spread %s" % got)
    expected = check_widened_share(got, steps, share)
    check(plain["widened_steps"] == 0 and plain["behavior_explore_share"] == 1, "preset paper: %s" % plain)
    print("crawler-2tasks.yaml: %d of %d steps widened with preset recommended (expected %s), 0 with paper"
          % (got["widened_steps"], steps, expected))


def check_crawler_equivalence(h, spread_flags):
    """Runs the forward and backward learners over DDS with a fixed-behavior crawler actor (and
    `spread_flags`), then chorus-experiment with the same flags; compares θ and curves bit for
    bit. Returns the steps."""
    steps, seed = 4000, 3
    learners = [learner(h, t, "--eval-every", 2000) for t in ["forward", "backward"]]
    a = actor(h, "--env", "crawler", "--features", "grid", "--behavior", "fixed", "--flow", "lossless", "--batch", 64,
              "--steps", steps, "--wait-learners", 2, "--seed", seed, *spread_flags)
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    ref = h.start("experiment", "chorus-experiment", "--env", "crawler", "--features", "grid", "--methods", "fixed",
                  "--trials", 1, "--seed", seed, "--steps", steps, "--eval-every", 2000, "--out", h.out("experiment"),
                  "--quiet", *spread_flags, dds=False)
    expect_exit(ref, 0, EXIT_TIMEOUT)
    expected = load_json(os.path.join(h.out("experiment"), "final_params.json"))["fixed"]["0"]
    expected_rows = read_curves(os.path.join(h.out("experiment"), "curves.csv"))
    for index, t in enumerate(["forward", "backward"]):
        got = load_json(os.path.join(h.out(t), "final_params.json"))["theta"]
        want = [e for e in expected if e["task"] == index][0]["theta"]
        differing = [i for i, (x, y) in enumerate(zip(got, want)) if x.hex() != y.hex()]
        check(len(got) == len(want) and not differing, "%s: %d of %d parameters differ" % (t, len(differing), len(want)))
        rows = [r[2:] for r in read_curves(os.path.join(h.out(t), "curves.csv"))]
        want_rows = [r[2:] for r in expected_rows if r[3] == t]
        check(rows == want_rows, "%s: curve %s, expected %s" % (t, rows, want_rows))
    print("crawler (grid, fixed, lossless, %d steps%s): forward and backward θ (%d values each) and curves bit for "
          "bit equal to chorus-experiment" % (steps, ", " + " ".join(map(str, spread_flags)) if spread_flags else "",
                                              len(want)))
    return steps


def test_checkpoint_refusals(h):
    """--checkpoint that cannot be used is refused with exit 2 and a message naming the problem:
    another task's checkpoint, a truncated one, and a path that cannot be written. Control: the
    learner that wrote the checkpoint resumes from it."""
    ckpt = os.path.join(h.work, "goal0.ckpt")
    if os.path.exists(ckpt):
        os.remove(ckpt)  # from an earlier run of this test
    writer = learner(h, "goal0", "--checkpoint", ckpt, "--checkpoint-every", 0.2)
    a = actor(h, "--behavior", "switching", "--steps", 0, "--rate", 5000, "--wait-learners", 1, "--seed", 2)
    wait_for_step(a, 5000, 60)
    writer.signal(signal.SIGINT)
    expect_exit(writer, 0, 30)
    check(os.path.isfile(ckpt), "no checkpoint written")
    with open(ckpt, "rb") as f:
        data = f.read()
    truncated = os.path.join(h.work, "truncated.ckpt")
    with open(truncated, "wb") as f:
        f.write(data[: len(data) // 2])
    not_a_dir = os.path.join(h.work, "a-file")
    with open(not_a_dir, "w") as f:
        f.write("not a directory\n")
    cases = [("another task's", ["--task", "goal1", "--checkpoint", ckpt], "a checkpoint of task 'goal0', not 'goal1'"),
             ("truncated", ["--task", "goal0", "--checkpoint", truncated], "truncated"),
             ("under a file", ["--task", "goal0", "--checkpoint", os.path.join(not_a_dir, "c.ckpt")], "a-file"),
             ("in /proc", ["--task", "goal0", "--checkpoint", "/proc/chorus-test.ckpt"], "/proc")]
    for what, args, needle in cases:
        p = h.start("refused-" + re.sub(r"[^a-z]+", "-", what), "chorus-learner", *args, "--wait-timeout", 30)
        expect_exit(p, 2, 40)
        check(needle in p.text(), "%s checkpoint: the message does not name %r:\n%s" % (what, needle, p.text()[-800:]))
    resumed = learner(h, "goal0", "--checkpoint", ckpt)
    wait_for_log(resumed, r"resumed from \S+: parameter version \d+", 30, "the control's resume")
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    expect_exit(resumed, 0, 30)
    print("refused with exit 2: another task's, a truncated, and two unwritable checkpoints; the good one resumed")


def monitor_writers(h, list_args):
    """{pid: participant} from `chorus-monitor list --json`."""
    argv = [os.path.join(h.bin_dir, "chorus-monitor"), "list", "--json", "--duration", "3", "--domain",
            str(h.domain)] + list_args
    run = subprocess.run(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
    check(run.returncode == 0, "chorus-monitor list failed (%d): %s" % (run.returncode, run.stderr[-1000:]))
    return {p["pid"]: p for p in json.loads(run.stdout)["participants"]}


def test_monitor_read_only(h):
    """Every chorus-monitor command is a reader only: no DataWriter, not even Fast DDS statistics
    writers when the profile and FASTDDS_STATISTICS ask for them; and a stopped `hz transitions`
    never holds back a lossless actor. Controls: the actor and learner, started with the same
    statistics profile, do show their writers."""
    stats = ["--profiles", os.path.join(h.source, "deploy", "qos", "chorus-statistics.xml")]
    goal0 = learner(h, "goal0", *stats)
    a = actor(h, "--behavior", "switching", "--steps", 0, "--rate", 20000, "--wait-learners", 1, *stats)
    wait_for_step(a, 2000, 60)
    monitor = os.path.join(h.bin_dir, "chorus-monitor")
    env = ["env", "FASTDDS_STATISTICS=HISTORY_LATENCY_TOPIC;PUBLICATION_THROUGHPUT_TOPIC"]
    commands = {"status": ["status", "--period", "0.5"], "hz": ["hz", "chorus/transitions"],
                "echo": ["echo", "chorus/params"], "status-transport": ["status", "--transport"]}
    monitors = {}
    for name, args in commands.items():
        p = Process(h.work, "monitor-" + name, env + [monitor] + args + ["--domain", str(h.domain)] + stats)
        h.processes.append(p)
        monitors[name] = p
    for name, p in monitors.items():
        wait_for_log(p, r"\S", 30, "output of monitor " + name)
    seen = monitor_writers(h, ["--all"] + stats)
    for name, p in monitors.items():
        info = seen.get(p.popen.pid)
        check(info is not None, "monitor %s (pid %d) not discovered" % (name, p.popen.pid))
        check(info["writers"] == [], "monitor %s has DataWriters: %s" % (name, info["writers"]))
    for name, p in [("actor", a), ("goal0", goal0)]:
        writers = seen.get(p.popen.pid, {}).get("writers", [])
        check(any(w.startswith("chorus/") for w in writers) and any("statistics" in w for w in writers),
              "control %s shows writers %s (expected chorus and statistics topics)" % (name, writers))
    # A stopped reliable reader would block the lossless actor until the 4 s lease dropped it;
    # the monitor's best-effort transitions reader must cost it nothing.
    monitors["hz"].signal(signal.SIGSTOP)
    at, blocked_before = wait_for_step(a, 0, 10), blocked_seconds(a)
    wait_for_step(a, at + 100000, 30)  # 5 s at 20 000 steps/s: past the lease
    blocked = blocked_seconds(a) - blocked_before
    monitors["hz"].signal(signal.SIGCONT)
    check(blocked < 2.0, "the actor was blocked %.1f s while hz transitions was stopped (a reliable reader: the "
          "4 s lease)" % blocked)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    expect_exit(goal0, 0, 30)
    for p in monitors.values():
        p.signal(signal.SIGINT)
        expect_exit(p, 0, 30)
    print("4 monitor commands: 0 writers each (statistics requested); actor and learner show theirs; while hz "
          "transitions was stopped for 100 000 steps the lossless actor was blocked %.1f s" % blocked)


def blocked_seconds(actor_process):
    """The cumulative write-blocked seconds of the actor's last status line."""
    found = re.findall(r"actor: step \d+ .* blocked ([0-9.]+)s", actor_process.text())
    check(found, "no actor status line yet")
    return float(found[-1])


def test_silent_actor_rejoin(h):
    """A learner that hears nothing from its actor for 12 s joins again with a new participant
    (the answer to the one-sided discovery state a discovery server can leave: docs/reliability.md).
    Here the silence is an actor stopped for 14 s in realtime flow: the learner rejoins once,
    and after SIGCONT the actor's steps reach it through the new participant and goal0 is
    in the actor's schedule again; the actor, paced by --rate, does not make up the stop with a
    burst. Control: the number of rejoins is counted, and it is 1."""
    goal0 = learner(h, "goal0")
    a = actor(h, "--behavior", "switching", "--steps", 0, "--rate", 2000, "--wait-learners", 1, "--flow", "realtime")
    wait_for_log(goal0, r"learner goal0: step [1-9]\d{3,} ", 60, "goal0 learning")
    a.signal(signal.SIGSTOP)
    wait_for_log(goal0, r"joining again with a new participant", 40, "the learner's rejoin after 12 s of silence")
    paused_at = int(re.findall(r"learner goal0: step (\d+) ", goal0.text())[-1])
    actor_lines = len(re.findall(r"actor: step \d+ ", a.text()))
    actor_before = wait_for_step(a, 0, 10)
    a.signal(signal.SIGCONT)
    after = wait_for_count(a, r"actor: step (\d+) ", actor_lines + 1, 10, "an actor status line after SIGCONT")
    resumed_at = int(after[actor_lines].group(1))
    # --rate paces like a robot: the stop (12 s, 24 000 steps at 2000/s) is not made up by a burst.
    check(resumed_at < actor_before + 4000, "the actor burst from step %d to %d after the stop" % (
        actor_before, resumed_at))
    wait_for_step(goal0, paused_at + 4000, 30, who=r"learner goal0")
    # The actor acts with goal0's policy again (it may or may not have seen the old participant
    # leave first: "left the schedule" then "joined", or neither).
    lines, deadline = len(re.findall(r"actor: step \d+ ", a.text())), time.monotonic() + 15
    while "1" not in re.findall(r"actor: step \d+ .* tasks (\d+) ", a.text())[lines:]:
        check(time.monotonic() < deadline, "goal0 is not in the actor's schedule within 15 s of the rejoin")
        time.sleep(0.1)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    expect_exit(goal0, 0, EXIT_TIMEOUT)
    final = finals(h, ["goal0"])["goal0"]
    check(final["rejoins"] == 1, "rejoins %s, expected 1" % final["rejoins"])
    check(final["steps"] > paused_at + 4000, "the learner ended at step %d, paused at %d" % (final["steps"], paused_at))
    print("silent for 12 s at step %d: rejoined once with a new participant, learned on to step %d" % (
        paused_at, final["steps"]))


TESTS = {
    "lease_rejoin": test_lease_rejoin,
    "max_lag_bound": test_max_lag_bound,
    "onpolicy_over_dds": test_onpolicy_over_dds,
    "crawler_equivalence": test_crawler_equivalence,
    "crawler_spread_equivalence": test_crawler_spread_equivalence,
    "crawler_launch_spread": test_crawler_launch_spread,
    "checkpoint_refusals": test_checkpoint_refusals,
    "monitor_read_only": test_monitor_read_only,
    "silent_actor_rejoin": test_silent_actor_rejoin,
}

if __name__ == "__main__":
    sys.exit(main(TESTS))
