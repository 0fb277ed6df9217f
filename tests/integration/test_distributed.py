"""Process-level tests of the distributed actor and learners over real DDS (one domain per
test). Run by ctest: test_distributed.py TEST --bin DIR --work DIR --domain N."""
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from chorus_processes import (TestFailure, check, expect_exit, load_json, main, read_curves, wait_for_count,
                              wait_for_log, wait_for_step)

EXIT_TIMEOUT = 90


def learner(h, task, *extra):
    """Starts a chorus-learner for `task` writing to out/TASK."""
    return h.start(task, "chorus-learner", "--task", task, "--out", h.out(task), "--status-period", "0.5", *extra)


def actor(h, *args):
    """Starts a chorus-actor writing actor.json to out/actor."""
    return h.start("actor", "chorus-actor", "--out", h.out("actor"), "--status-period", "0.25", *args)


def udp_only(h):
    """--profiles of the UDP-only profile, for tests that restart a process on this host while
    others keep running: on shared memory, Fast DDS 2.9 can lose the restarted process's traffic
    for good when it takes over the killed one's port (eProsima/Fast-DDS#4728; docs/reliability.md)."""
    return ["--profiles", os.path.join(h.source, "deploy", "qos", "chorus-udp.xml")]


def learned(h, task, factor=2.0):
    """Checks that task's final exact goal rate is well above the initial (random) policy's."""
    rows = [r for r in read_curves(os.path.join(h.out(task), "curves.csv")) if r[3] == task]
    check(len(rows) >= 2, task + ": fewer than two evaluations")
    first, last = float(rows[0][5]), float(rows[-1][5])
    check(rows[0][4] == "exact_goal_rate", task + ": unexpected metric " + rows[0][4])
    check(last >= factor * first and last >= first + 10.0,
          "%s did not learn: goal rate %.2f at step %s -> %.2f at step %s" % (task, first, rows[0][2], last, rows[-1][2]))
    return first, last


def test_learn(h):
    """Actor (switching) + 2 learners: both goal rates rise well above the random policy's."""
    tasks = ["goal0", "goal2"]
    learners = [learner(h, t) for t in tasks]
    a = actor(h, "--behavior", "switching", "--steps", 100000, "--wait-learners", 2, "--seed", 5)
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == 100000, "actor did not complete 100000 steps")
    for t in tasks:
        final = load_json(os.path.join(h.out(t), "final_params.json"))
        check(final["finished_by"] == "end_of_stream", t + " finished by " + final["finished_by"])
        check(final["steps"] == 100000 and final["counters"]["gaps"] == 0,
              "%s: %s steps, %s gaps (lossless)" % (t, final["steps"], final["counters"]["gaps"]))
        check(summary["steps_by_policy"].get(t, 0) > 0, "the actor never followed " + t)
        first, last = learned(h, t)
        print("%s: exact goal rate %.2f -> %.2f per 1000 steps" % (t, first, last))


def test_equivalence(h):
    """fixed + lossless: each learner's final θ and curve equal chorus-experiment's bit for bit
    (the transition stream through Fast DDS data sharing, the bounded type)."""
    check_equivalence(h, [], "auto")


def test_equivalence_recommended(h):
    """The same with the critic estimator (--preset recommended): its one-step-delayed update too
    (and the transition stream without data sharing, the unbounded type), with two tasks' own
    settings (--task-setting): every learner is given all of them and applies its task's only."""
    own = {"goal1": ("alpha", 0.03), "goal3": ("critic-lambda", 0.4)}
    flags = ["--preset", "recommended", "--task-setting"] + ["%s:%s=%s" % (t, *v) for t, v in own.items()]
    check_equivalence(h, flags, "off")
    common = load_json(os.path.join(h.out("goal0"), "final_params.json"))["learner_settings"]
    for t, (name, value) in own.items():
        settings = load_json(os.path.join(h.out(t), "final_params.json"))["learner_settings"]
        check(settings[name] == value and common[name] != value,
              "%s: %s %s (expected its own %s; goal0's %s)" % (t, name, settings[name], value, common[name]))


def check_equivalence(h, learner_flags, data_sharing):
    """Runs 3 learners with `learner_flags` over DDS and chorus-experiment in process; compares.
    Every process runs with --data-sharing `data_sharing` and must log the type it chose."""
    system = start_fixed_system(h, "", 11, learner_flags, "--data-sharing", data_sharing)
    finish_and_compare(h, [system], learner_flags)
    stream = "transition stream: " + ("bounded type, Fast DDS data sharing" if data_sharing == "auto"
                                      else "unbounded type, transports only")
    for p in system["learners"] + [system["actor"]]:
        check(stream in p.text(), "%s did not log '%s'" % (p.name, stream))


EQUIVALENCE_TASKS = ["goal0", "goal1", "goal3"]
EQUIVALENCE_STEPS = 30000


def start_fixed_system(h, prefix, seed, learner_flags, *common, actor=True):
    """Starts one system of the equivalence runs: 3 learners and (unless not `actor`: then
    start_fixed_actor later) a fixed-behavior lossless actor; process names and outputs are
    PREFIX + name, `common` flags go to every process. Returns a dict the comparison reads."""
    # A batch size that does not divide --eval-every, so evaluations fall inside batches.
    learners = [h.start(prefix + t, "chorus-learner", "--task", t, "--out", h.out(prefix + t), "--status-period", "0.5",
                        "--eval-every", 1000, *learner_flags, *common) for t in EQUIVALENCE_TASKS]
    system = {"prefix": prefix, "seed": seed, "learners": learners, "common": common}
    if actor:
        start_fixed_actor(h, system)
    return system


def start_fixed_actor(h, system, *extra):
    """Starts the actor of a system of start_fixed_system (`extra`: more actor flags)."""
    prefix = system["prefix"]
    # --max-lag below the learners' --publish-every: the actor must not wait for θ it cannot get.
    system["actor"] = h.start(prefix + "actor", "chorus-actor", "--out", h.out(prefix + "actor"), "--status-period",
                              "0.25", "--behavior", "fixed", "--flow", "lossless", "--batch", 64, "--steps",
                              EQUIVALENCE_STEPS, "--seed", system["seed"], "--wait-learners", len(EQUIVALENCE_TASKS),
                              "--max-lag", 300, *system["common"], *extra)


def finish_and_compare(h, systems, learner_flags):
    """Waits for every system to finish and holds each learner's final θ and curve to what
    chorus-experiment learns alone from the system's seed, bit for bit."""
    for system in systems:
        expect_exit(system["actor"], 0, EXIT_TIMEOUT)
        for p in system["learners"]:
            expect_exit(p, 0, EXIT_TIMEOUT)
    for seed in sorted({system["seed"] for system in systems}):
        reference = h.start("experiment-%d" % seed, "chorus-experiment", "--env", "maze", "--methods", "fixed",
                            "--trials", 1, "--seed", seed, "--steps", EQUIVALENCE_STEPS, "--eval-every", 1000,
                            "--out", h.out("experiment-%d" % seed), "--quiet", *learner_flags, dds=False)
        expect_exit(reference, 0, EXIT_TIMEOUT)
    for system in systems:
        reference = h.out("experiment-%d" % system["seed"])
        expected = load_json(os.path.join(reference, "final_params.json"))["fixed"]["0"]
        expected_rows = read_curves(os.path.join(reference, "curves.csv"))
        for t in EQUIVALENCE_TASKS:
            name = system["prefix"] + t
            index = int(t[len("goal"):])
            final = load_json(os.path.join(h.out(name), "final_params.json"))
            want = [e for e in expected if e["task"] == index]
            check(len(want) == 1, "chorus-experiment has no final θ for task %d" % index)
            got_theta, want_theta = final["theta"], want[0]["theta"]
            check(len(got_theta) == len(want_theta), name + ": θ length differs")
            differing = [i for i, (x, y) in enumerate(zip(got_theta, want_theta)) if x.hex() != y.hex()]
            check(not differing, "%s: %d of %d parameters differ, first at %d: %r vs %r" % (
                name, len(differing), len(got_theta), differing[0] if differing else -1,
                got_theta[differing[0]] if differing else 0, want_theta[differing[0]] if differing else 0))
            rows = read_curves(os.path.join(h.out(name), "curves.csv"))
            want_rows = [r for r in expected_rows if r[3] == t]
            check(rows == want_rows, "%s: curves differ from chorus-experiment's (%d vs %d rows)" % (
                name, len(rows), len(want_rows)))
            print("%s (seed %d): %d parameters and %d curve rows identical" % (name, system["seed"], len(got_theta),
                                                                              len(rows)))


MULTI_TASKS = ["goal0", "goal1", "goal2", "goal3"]


def monitor_status(h, domain):
    """chorus-monitor status --once --json on `domain`, parsed (None when it fails)."""
    run = subprocess.run([os.path.join(h.bin_dir, "chorus-monitor"), "status", "--once", "--json", "--duration", "2.5",
                          "--domain", str(domain)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         timeout=60)
    return json.loads(run.stdout) if run.returncode == 0 else None


def test_multi_task(h):
    """One learner process with 4 tasks (--tasks-from) behind one transition reader + a fixed
    lossless actor on this domain; 4 single-task learners + an actor of the same seed on the next
    domain. Every task's θ and curve are bit for bit the single learner's; chorus-monitor status
    lists the 4 tasks of the one process; each task has its own checkpoint and --out/TASK/."""
    tasks_file = os.path.join(h.work, "tasks.txt")
    with open(tasks_file, "w") as f:
        f.write("# the maze's four tasks\ngoal0\ngoal1  # a comment after a name\n\ngoal2\ngoal3\n")
    ckpt = os.path.join(h.work, "ckpt")
    shutil.rmtree(ckpt, ignore_errors=True)  # an earlier run's checkpoints would be resumed from
    os.makedirs(ckpt)
    common = ["--status-period", "0.5", "--eval-every", 1000]
    multi = h.start("multi", "chorus-learner", "--tasks-from", tasks_file, "--out", h.out("multi"),
                    "--checkpoint", os.path.join(ckpt, "{task}.ckpt"), *common)
    singles = [h.start(t, "chorus-learner", "--task", t, "--out", h.out(t), "--domain", h.domain + 1, *common,
                       dds=False) for t in MULTI_TASKS]
    fixed = ["--status-period", "0.25", "--behavior", "fixed", "--flow", "lossless", "--batch", 64, "--steps",
             EQUIVALENCE_STEPS, "--seed", 11, "--max-lag", 300]
    # Paced so that the monitor sees the multi-task learner at work; the fixed stream is the same at any pace.
    a = h.start("actor", "chorus-actor", "--out", h.out("actor"), "--wait-learners", 1, "--rate", 2500, *fixed)
    b = h.start("actor-singles", "chorus-actor", "--out", h.out("actor-singles"), "--wait-learners", 4,
                "--domain", h.domain + 1, *fixed, dds=False)

    def four_learners():
        status = monitor_status(h, h.domain)
        rows = [r for r in (status or {}).get("learners", []) if r.get("state") == "alive"]
        ok = (sorted(r["task"] for r in rows) == MULTI_TASKS and len({r["learner_id"] for r in rows}) == 1
              and all(r["participant"].startswith("chorus-learner-goal0+3") for r in rows))
        return rows if ok else None
    wait_for_log(a, r"learners matched after", 60, "the actor stepping")
    listing = monitor_list(h)
    readers = {t["name"]: t["reader_count"] for t in listing["topics"]}.get("chorus/transitions")
    check(readers == 1, "the 4-task learner has %r transition readers (expected 1)" % readers)
    deadline = time.monotonic() + 60
    rows = None
    while rows is None and time.monotonic() < deadline and a.poll() is None:
        rows = four_learners()
    check(rows is not None, "chorus-monitor status never listed the 4 tasks of the one learner process")
    for p in [a, b, multi] + singles:
        expect_exit(p, 0, EXIT_TIMEOUT)
    for t in MULTI_TASKS:
        got = load_json(os.path.join(h.out("multi"), t, "final_params.json"))
        want = load_json(os.path.join(h.out(t), "final_params.json"))
        check(got["task"] == t and got["finished_by"] == "end_of_stream" and got["steps"] == EQUIVALENCE_STEPS,
              "multi %s: task %s, finished by %s at %s steps" % (t, got["task"], got["finished_by"], got["steps"]))
        differing = [i for i, (x, y) in enumerate(zip(got["theta"], want["theta"])) if x.hex() != y.hex()]
        check(len(got["theta"]) == len(want["theta"]) and not differing,
              "multi %s: %d of %d parameters differ from the single learner's" % (t, len(differing), len(got["theta"])))
        rows_multi = read_curves(os.path.join(h.out("multi"), t, "curves.csv"))
        check(rows_multi == read_curves(os.path.join(h.out(t), "curves.csv")) and len(rows_multi) > 2,
              "multi %s: curves differ from the single learner's" % t)
        saved = read_checkpoint(os.path.join(ckpt, t + ".ckpt"))
        check(saved["task"] == t and saved["next_seq"] == EQUIVALENCE_STEPS,
              "checkpoint of %s: task %s at step %s" % (t, saved["task"], saved["next_seq"]))
        print("%s: %d parameters and %d curve rows identical to the single learner's" % (
            t, len(got["theta"]), len(rows_multi)))
    # A task the actor lacks among several: exit 2 naming it, listing the actor's tasks.
    idle = h.start("idle-actor", "chorus-actor", "--steps", 0, "--rate", 1000, "--status-period", "0.25")
    wrong = h.start("wrong", "chorus-learner", "--task", "goal0,goal9", "--wait-timeout", 30)
    expect_exit(wrong, 2, 40)
    check("goal9" in wrong.text() and "goal0, goal1, goal2, goal3" in wrong.text(),
          "unknown task among several: message does not name it:\n" + wrong.text()[-1000:])
    idle.signal(signal.SIGINT)
    expect_exit(idle, 0, 30)
    print("monitor: 4 tasks of one process (%s), 1 transition reader; unknown task among several exits 2" %
          rows[0]["participant"])


def test_two_systems_unnamed(h):
    """Two complete unnamed systems on one domain, each learner bound to its actor (--actor-id):
    each learns bit for bit what it learns alone, and each actor ignores the other's learners."""
    systems = [start_fixed_system(h, "s%d-" % k, seed, [], "--actor-id", actor_id, actor=False)
               for k, (seed, actor_id) in enumerate([(11, 101), (12, 102)])]
    # Paced (2 s each; the fixed stream is the same at any pace) so that the two streams overlap:
    # at full speed one actor could finish before the other writes, and nothing would be shown.
    for system in systems:
        start_fixed_actor(h, system, "--rate", 15000)
    finish_and_compare(h, systems, [])
    for system in systems:
        summary = load_json(os.path.join(h.out(system["prefix"] + "actor"), "actor.json"))
        # Both systems share the default partition: each actor saw the other's 3 learners and ignored them.
        check(summary["params_foreign"] > 0, "%sactor never saw the other system's learners: the test proves "
              "nothing" % system["prefix"])
        logged = system["actor"].text().count("ignoring parameters")
        check(1 <= logged <= 3, "%sactor logged %d foreign learners, expected 1 to 3 (once per learner)" % (
            system["prefix"], logged))
        foreign_batches = [load_json(os.path.join(h.out(system["prefix"] + t), "final_params.json"))["foreign_batches"]
                           for t in EQUIVALENCE_TASKS]
        check(all(n > 0 for n in foreign_batches), "%s learners read %s batches of the other actor: they never "
              "shared a partition, the test proves nothing" % (system["prefix"], foreign_batches))
        check(summary["params_rejected"] == 0 and summary["params_switches"] == 0,
              "%sactor: %s rejected, %s switches" % (system["prefix"], summary["params_rejected"],
                                                     summary["params_switches"]))
        print("%sactor ignored %d samples of the other system's learners (%d logged)" % (
            system["prefix"], summary["params_foreign"], logged))


def test_two_systems_named(h):
    """Two complete systems on one domain with --system alpha / bravo: they never match (no
    foreign sample, no foreign batch), each learns bit for bit what it learns alone, and
    chorus-monitor lists both systems and filters by name."""
    # The learners wait for their actors meanwhile: the listing sees both systems alive.
    systems = [start_fixed_system(h, name + "-", seed, [], "--system", name, actor=False)
               for name, seed in [("alpha", 11), ("bravo", 12)]]
    listing = monitor_list(h)
    names = sorted(s["name"] for s in listing["systems"])
    check(names == ["alpha", "bravo"], "chorus-monitor list shows systems %s, expected alpha and bravo" % names)
    only = monitor_list(h, "--system", "alpha")
    check([s["name"] for s in only["systems"]] == ["alpha"] and
          all(p["system"] == "alpha" for p in only["participants"]) and len(only["participants"]) >= 3,
          "chorus-monitor list --system alpha: %s" % only["systems"])
    for system in systems:
        start_fixed_actor(h, system)
    finish_and_compare(h, systems, [])
    for system in systems:
        summary = load_json(os.path.join(h.out(system["prefix"] + "actor"), "actor.json"))
        check(summary["params_foreign"] == 0, "%sactor saw %d samples of the other system" % (
            system["prefix"], summary["params_foreign"]))
        for t in EQUIVALENCE_TASKS:
            final = load_json(os.path.join(h.out(system["prefix"] + t), "final_params.json"))
            check(final["foreign_batches"] == 0, "%s%s read %d batches of the other system" % (
                system["prefix"], t, final["foreign_batches"]))
    print("monitor: systems %s; --system alpha: %d participants; 0 foreign samples and batches" % (
        names, len(only["participants"])))


def monitor_list(h, *args):
    """chorus-monitor list --json on the test's domain, parsed."""
    run = subprocess.run([os.path.join(h.bin_dir, "chorus-monitor"), "list", "--json", "--duration", "3",
                          "--domain", str(h.domain), *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True, timeout=60)
    check(run.returncode == 0, "chorus-monitor list failed (%d): %s" % (run.returncode, run.stderr[-2000:]))
    return json.loads(run.stdout)


def test_hot_standby(h):
    """Two learners of goal0 at ownership strengths 2 and 1 both learn; the actor follows only the
    stronger. kill -9 of the primary: the standby takes over without the task leaving the
    schedule, logged once; the primary restarted from its checkpoint takes over again."""
    udp = udp_only(h)
    checkpoint = os.path.join(h.work, "primary.ckpt")
    # The primary checkpoints often, so that its restart resumes a trained θ.
    primary_flags = ["--ownership-strength", 2, "--checkpoint", checkpoint, "--checkpoint-every", 0.5]

    def goal0_learner(name, *flags):
        p = h.start(name, "chorus-learner", "--task", "goal0", "--out", h.out(name), "--status-period", "0.5",
                    "--publish-every", 200, *flags, *udp)
        return p, wait_for_log(p, r"learner ([0-9a-f]{16}) config", 30, name + "'s learner id").group(1)

    switch = r"task goal0: now following learner ([0-9a-f]{16}) \(was ([0-9a-f]{16})(, gone)?\)"
    primary, primary_id = goal0_learner("primary", *primary_flags)
    # --max-lag: the actor waits for fresh θ, so a standby that blocked the primary's samples would stall it.
    a = actor(h, "--behavior", "switching", "--steps", 0, "--rate", 20000, "--wait-learners", 1, "--seed", 6,
              "--max-lag", 1000, *udp)
    joined = wait_for_log(a, r"task goal0 joined the schedule at step \d+ \(learner ([0-9a-f]{16})", 60, "goal0 joining")
    check(joined.group(1) == primary_id, "goal0 joined with learner %s, not the primary %s" % (joined.group(1),
                                                                                         primary_id))
    standby, standby_id = goal0_learner("standby", "--ownership-strength", 1)
    wait_for_log(standby, r"learning task goal0", 30, "the standby learning")
    # Both live: the standby learns from the stream, its parameters never act (no switch, no flapping).
    live_from = wait_for_step(a, 0, 10)
    wait_for_step(a, live_from + 40000, 60)
    check(not re.search(switch, a.text()), "the actor switched while both learners lived:\n" + a.text()[-2000:])
    check(os.path.exists(checkpoint), "the primary wrote no checkpoint")
    primary.signal(signal.SIGKILL)
    killed = time.monotonic()
    check(primary.wait(10) == -signal.SIGKILL, "the primary was not killed")
    took_over = wait_for_log(a, switch, 20, "the standby taking over")
    handover_seconds = time.monotonic() - killed
    check(took_over.group(1) == standby_id and took_over.group(2) == primary_id and took_over.group(3),
          "switch after the kill: %s" % took_over.group(0))
    restarted, restarted_id = goal0_learner("restarted", *primary_flags)
    resumed = wait_for_log(restarted, r"resumed from \S+: parameter version (\d+)", 30, "the primary's resume")
    switches = wait_for_count(a, switch, 2, 30, "the restarted primary taking over")
    check(len(switches) == 2 and switches[1].group(1) == restarted_id and switches[1].group(2) == standby_id,
          "second switch: %s" % [m.group(0) for m in switches])
    after = wait_for_step(a, 0, 10)
    wait_for_step(a, after + 40000, 60)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    for p in [standby, restarted]:
        expect_exit(p, 0, 30)
    switches = list(re.finditer(switch, a.text()))
    check(len(switches) == 2, "%d switches logged, expected 2 (no flapping): %s" % (
        len(switches), [m.group(0) for m in switches]))
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    left = [e for e in summary["schedule_events"] if e["event"] == "left"]
    check(not left and summary["params_switches"] == 2, "schedule events %s, %s switches" % (
        summary["schedule_events"], summary["params_switches"]))
    standby_final = load_json(os.path.join(h.out("standby"), "final_params.json"))
    restarted_final = load_json(os.path.join(h.out("restarted"), "final_params.json"))
    check(standby_final["counters"]["steps_trained"] > 40000 and restarted_final["counters"]["steps_trained"] > 0,
          "steps trained: standby %d, restarted primary %d" % (standby_final["counters"]["steps_trained"],
                                                              restarted_final["counters"]["steps_trained"]))
    check(int(resumed.group(1)) > 1, "the restarted primary resumed version %s" % resumed.group(1))
    print("primary %s followed, standby %s learned %d steps meanwhile; kill -9: standby took over %.1f s later "
          "(task never left the schedule); restarted primary %s (resumed version %s) took over again; 2 switches" % (
              primary_id, standby_id, standby_final["counters"]["steps_trained"], handover_seconds, restarted_id,
              resumed.group(1)))


def test_join_at_runtime(h):
    """A learner started while the actor runs learns from the live stream and enters the schedule."""
    first = [learner(h, t, "--publish-every", 100) for t in ["goal0", "goal1"]]
    a = actor(h, "--behavior", "switching", "--steps", 200000, "--rate", 25000, "--wait-learners", 2, "--seed", 3,
              "--max-lag", 1000)
    joined_after = wait_for_step(a, 30000, 60)
    late = learner(h, "goal2", "--publish-every", 100)
    wait_for_log(a, r"task goal2 joined the schedule at step (\d+)", 30, "goal2 joining the schedule")
    # A learner that stops cleanly (Ctrl-C) writes its outputs and leaves the schedule.
    first[1].signal(signal.SIGINT)
    expect_exit(first[1], 0, 30)
    wait_for_log(a, r"task goal1 left the schedule", 30, "goal1 leaving the schedule")
    check(a.poll() is None, "the actor finished before goal1 left; the test proves nothing")
    stopped = load_json(os.path.join(h.out("goal1"), "final_params.json"))
    check(stopped["finished_by"] == "stopped" and 0 < stopped["steps"] < 200000, "goal1 after Ctrl-C: %s at step %s" % (
        stopped["finished_by"], stopped["steps"]))
    expect_exit(a, 0, EXIT_TIMEOUT)
    for p in [first[0], late]:
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    joins = [e for e in summary["schedule_events"] if e["event"] == "joined" and e["task"] == "goal2"]
    check(len(joins) == 1 and joins[0]["step"] >= joined_after, "goal2 join not recorded after step %d: %s" % (
        joined_after, summary["schedule_events"]))
    check(summary["steps_by_policy"].get("goal2", 0) > 0, "the actor never followed goal2: %s" % summary["steps_by_policy"])
    final = load_json(os.path.join(h.out("goal2"), "final_params.json"))
    rows = read_curves(os.path.join(h.out("goal2"), "curves.csv"))
    check(int(rows[0][2]) >= joined_after, "goal2's curve starts at step %s, before it joined" % rows[0][2])
    check(final["steps"] == 200000, "goal2 stopped at step %s" % final["steps"])
    first_rate, last_rate = learned(h, "goal2")
    print("goal2 joined at step %d, followed %d steps, goal rate %.2f -> %.2f" % (
        joins[0]["step"], summary["steps_by_policy"]["goal2"], first_rate, last_rate))


def test_learner_killed(h):
    """A learner killed mid-run leaves the actor and the other learners running to the end."""
    tasks = ["goal0", "goal1", "goal2"]
    learners = {t: learner(h, t) for t in tasks}
    a = actor(h, "--behavior", "switching", "--steps", 150000, "--rate", 25000, "--wait-learners", 3, "--seed", 4)
    killed_at = wait_for_step(a, 30000, 60)
    learners["goal1"].signal(signal.SIGKILL)
    check(learners["goal1"].wait(10) == -signal.SIGKILL, "goal1 was not killed")
    wait_for_log(a, r"task goal1 left the schedule", 30, "goal1 leaving the schedule")
    expect_exit(a, 0, EXIT_TIMEOUT)
    for t in ["goal0", "goal2"]:
        expect_exit(learners[t], 0, EXIT_TIMEOUT)
        final = load_json(os.path.join(h.out(t), "final_params.json"))
        check(final["steps"] == 150000 and final["finished_by"] == "end_of_stream",
              "%s: %s steps, finished by %s" % (t, final["steps"], final["finished_by"]))
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    check(summary["completed"], "actor did not complete")
    left = [e for e in summary["schedule_events"] if e["event"] == "left" and e["task"] == "goal1"]
    check(len(left) == 1 and left[0]["step"] >= killed_at, "goal1 departure not recorded: %s" % summary["schedule_events"])
    print("goal1 killed at step ~%d, dropped from the schedule at step %d; actor and 2 learners finished" % (
        killed_at, left[0]["step"]))
    subprocess.run(["fastdds", "shm", "clean"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def test_actor_replaced(h):
    """A learner whose actor is killed follows a replacement actor (same environment) to its end."""
    udp = udp_only(h)
    goal0 = learner(h, "goal0", *udp)
    first = h.start("actor-a", "chorus-actor", "--steps", 0, "--rate", 20000, "--wait-learners", 1, "--seed", 8,
                    "--status-period", 0.25, *udp)
    wait_for_step(first, 20000, 60)
    first.signal(signal.SIGKILL)
    check(first.wait(10) == -signal.SIGKILL, "actor A was not killed")
    second = actor(h, "--steps", 80000, "--rate", 10000, "--wait-learners", 1, "--seed", 9, *udp)
    wait_for_log(goal0, r"following actor ([0-9a-f]{16}) epoch \d+ \(replaces", 30, "the switch to actor B")
    expect_exit(second, 0, EXIT_TIMEOUT)
    expect_exit(goal0, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    final = load_json(os.path.join(h.out("goal0"), "final_params.json"))
    check(final["actor_id"] == summary["actor_id"], "learner ended on actor %s, not the replacement %s" % (
        final["actor_id"], summary["actor_id"]))
    check(final["finished_by"] == "end_of_stream" and final["steps"] == 80000,
          "learner: %s at step %s" % (final["finished_by"], final["steps"]))
    check(final["counters"]["epoch_changes"] == 1, "epoch changes: %s" % final["counters"])
    print("learner switched to the replacement actor and finished its 80000 steps (%d transitions seen)" %
          final["counters"]["transitions_seen"])
    subprocess.run(["fastdds", "shm", "clean"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def test_realtime_pause(h):
    """realtime: a paused (SIGSTOP) learner does not slow the actor; after SIGCONT it reports the gap."""
    rate, steps = 50000, 250000
    paused = learner(h, "goal0")
    other = learner(h, "goal1")
    a = actor(h, "--behavior", "switching", "--flow", "realtime", "--steps", steps, "--rate", rate,
              "--wait-learners", 2, "--seed", 6)
    wait_for_step(a, 50000, 60)
    paused.signal(signal.SIGSTOP)
    stopped_at = time.monotonic()
    wait_for_step(a, 150000, 60)  # the actor goes on while the learner is stopped
    paused_for = time.monotonic() - stopped_at
    paused.signal(signal.SIGCONT)
    wait_for_log(paused, r"sequence gaps \((\d+) steps missed\)", 30, "the gap report after SIGCONT")
    expect_exit(a, 0, EXIT_TIMEOUT)
    expect_exit(paused, 0, EXIT_TIMEOUT)
    expect_exit(other, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    nominal = steps / rate
    check(summary["seconds"] < 1.25 * nominal + 0.5, "actor took %.2f s for a paced %.1f s run" % (summary["seconds"],
                                                                                                  nominal))
    check(summary["max_write_seconds"] < 0.25, "a write blocked for %.3f s" % summary["max_write_seconds"])
    final = load_json(os.path.join(h.out("goal0"), "final_params.json"))
    c = final["counters"]
    check(c["gaps"] >= 1 and c["steps_missed"] > 0 and c["trace_resets"] >= c["gaps"],
          "paused learner counted no gap: %s" % c)
    check(c["transitions_seen"] + c["steps_missed"] <= steps, "counters exceed the stream: %s" % c)
    print("paused %.1f s; actor %.2f s for %.1f s nominal, longest write %.4f s; learner: %d gaps, %d steps missed" % (
        paused_for, summary["seconds"], nominal, summary["max_write_seconds"], c["gaps"], c["steps_missed"]))


def test_malformed_samples(h):
    """The actor refuses malformed parameters and keeps the last good ones; learners refuse malformed batches."""
    profiles = os.path.join(h.source, "deploy", "qos", "chorus-shm-udp.xml")
    goal0 = learner(h, "goal0")
    a = actor(h, "--behavior", "switching", "--steps", 0, "--rate", 5000, "--wait-learners", 1)
    wait_for_step(a, 1000, 60)
    batches = h.start("inject-batches", "chorus_wire_injector", "batches", h.domain, profiles, dds=False)
    expect_exit(batches, 0, 60)
    params = h.start("inject-params", "chorus_wire_injector", "params", h.domain, profiles, dds=False)
    expect_exit(params, 0, 60)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    expect_exit(goal0, 0, 30)
    summary = load_json(os.path.join(h.out("actor"), "actor.json"))
    check(summary["params_rejected"] == 6, "actor refused %s parameter samples, expected 6" % summary["params_rejected"])
    warnings = a.text().count("rejected parameters")
    check(warnings == 6, "%d 'rejected parameters' warnings, expected 6" % warnings)
    check(a.text().count("theta has a non-finite value") == 2, "the NaN and the -Inf θ were not both refused as "
          "non-finite:\n" + a.text()[-2000:])
    check("task 'goal0' version 13" in a.text() and "written in the partition of task 'goal1'" in a.text(),
          "goal0 parameters written in goal1's partition were not refused for the partition:\n" + a.text()[-2000:])
    check(summary["params_foreign"] == 1 and a.text().count("ignoring parameters") == 1,
          "parameters of a learner bound to another actor: %d ignored, %d logged, expected 1 and 1" % (
              summary["params_foreign"], a.text().count("ignoring parameters")))
    joined = [e["task"] for e in summary["schedule_events"] if e["event"] == "joined"]
    check("goal1" in joined, "the good goal1 parameters were not followed: %s" % summary["schedule_events"])
    final = load_json(os.path.join(h.out("goal0"), "final_params.json"))
    c = final["counters"]
    check(c["bad_batches"] == 3, "learner refused %d batches, expected 3: %s" % (c["bad_batches"], c))
    check(c["transitions_seen"] > 0 and all(math.isfinite(x) for x in final["theta"]), "learner state damaged: %s" % c)
    print("actor refused 6 bad parameter samples (NaN and -Inf among them), one in another task's partition (kept the good one), and "
          "ignored 1 of a learner bound to another actor; learner refused 3 bad batches")


def test_switching_statistics(h):
    """switching: distributed curves agree with the in-process runner's within the trial spread."""
    trials, steps = 6, 30000
    table = os.path.join(h.work, "table.json")
    run = subprocess.run([sys.executable, os.path.join(h.source, "tools", "launch", "reproduce-distributed"),
                          "--bin", h.bin_dir, "--out", h.out("repro"), "--trials", str(trials), "--steps", str(steps),
                          "--methods", "switching", "--report-steps", "10000,30000", "--domain", str(h.domain),
                          "--json", table], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=300)
    check(run.returncode == 0, "reproduce-distributed failed:\n" + run.stdout[-3000:])
    worst = 0.0
    for row in load_json(table):
        d, i = row["distributed"], row["in_process"]
        check(len(d) == trials and len(i) == trials, "missing trials in %s" % row)
        md, mi = sum(d) / trials, sum(i) / trials
        sd = math.sqrt(sum((x - md) ** 2 for x in d) / (trials - 1))
        si = math.sqrt(sum((x - mi) ** 2 for x in i) / (trials - 1))
        # Welch's standard error of the difference of the means; 4 of them (or 2 goals) is a loud disagreement.
        tolerance = max(4.0 * math.sqrt((sd * sd + si * si) / trials), 2.0)
        worst = max(worst, abs(md - mi) / tolerance)
        check(abs(md - mi) <= tolerance, "%s at step %d: distributed %.1f ± %.1f vs in process %.1f ± %.1f" % (
            row["task"], row["step"], md, sd, mi, si))
    print("switching, %d trials: every task and step within tolerance (worst %.2f of it)" % (trials, worst))


def test_bad_arguments(h):
    """Bad values exit 2 naming the value; an unknown task exits 2; no actor exits 3."""
    cases = [
        ("chorus-actor", ["--batch", "0"], "--batch 0"),
        ("chorus-actor", ["--flow", "sometimes"], "sometimes"),
        ("chorus-actor", ["--behavior", "zigzag"], "zigzag"),
        ("chorus-actor", ["--domain", "999"], "999"),
        ("chorus-actor", ["--env", "pinball"], "pinball"),
        ("chorus-actor", ["--rate", "-5"], "-5"),
        ("chorus-actor", ["--no-such-flag"], "no-such-flag"),
        ("chorus-actor", ["--behavior-explore-share", "0"], "--behavior-explore-share 0 is out of range (0, 1]"),
        ("chorus-actor", ["--behavior-sigma-floor", "0.7"], "--behavior-sigma-floor 0.7"),
        ("chorus-actor", ["--behavior-explore-share", "0.1"], "needs a widened behavior to mix in"),
        ("chorus-learner", ["--task", "goal0", "--mode", "sideways"], "sideways"),
        ("chorus-learner", ["--task", "goal0", "--gamma", "1.5"], "gamma"),
        ("chorus-learner", ["--task", "goal0", "--eval-every", "0"], "--eval-every 0"),
        ("chorus-learner", ["--task", "goal0", "--profiles", "/nonexistent.xml"], "/nonexistent.xml"),
        ("chorus-learner", [], "--task"),
        ("chorus-learner", ["--task", "goal0,goal1,goal0"], "task 'goal0' is named twice"),
        ("chorus-learner", ["--task", ",,"], "names no task"),
        ("chorus-learner", ["--tasks-from", "/dev/null"], "--tasks-from /dev/null names no task"),
        ("chorus-learner", ["--tasks-from", "/nonexistent.txt"], "/nonexistent.txt"),
        ("chorus-learner", ["--task", "goal0", "--tasks-from", "/dev/null"], "not both"),
        ("chorus-learner", ["--task", "goal0,goal1", "--checkpoint", "/tmp/one.ckpt"], "{task}"),
        ("chorus-learner", ["--task", "new0,new1", "--reward", "state == 3"],
         "--reward 'state == 3': expected TASK=EXPR with TASK one of the tasks (new0, new1)"),
        ("chorus-launch", ["/nonexistent.yaml"], "/nonexistent.yaml"),
    ]
    for i, (exe, args, needle) in enumerate(cases):
        p = h.start("bad%d" % i, exe, *args, dds=False)
        expect_exit(p, 2, 20)
        check(needle in p.text(), "%s %s: message does not name %r:\n%s" % (exe, " ".join(args), needle, p.text()))
    # Launch-file templates: a bad for_each, and one that repeats a name, exit 2 naming the problem.
    bad_templates = [
        ("for_each: {task: []}", "for_each must be a map of one variable to a non-empty list"),
        ("for_each: {task: [a, a]}", "process name 'l-a' used twice"),
    ]
    for i, (loop, needle) in enumerate(bad_templates):
        path = os.path.join(h.work, "template%d.yaml" % i)
        with open(path, "w") as f:
            f.write("processes:\n  - name: l-${task}\n    %s\n    command: /bin/true\n" % loop)
        p = h.start("template%d" % i, "chorus-launch", path, "--dry-run", dds=False)
        expect_exit(p, 2, 20)
        check(needle in p.text(), "launch template %r: message does not say %r:\n%s" % (loop, needle, p.text()))
    good = os.path.join(h.work, "template-good.yaml")
    with open(good, "w") as f:
        f.write("processes:\n  - name: l-${task}\n    for_each: {task: [a, b]}\n    command: /bin/echo\n"
                "    args: [--task, '${task}']\n")
    p = h.start("template-good", "chorus-launch", good, "--dry-run", dds=False)
    expect_exit(p, 0, 20)
    check("l-a: /bin/echo --task a" in p.text() and "l-b: /bin/echo --task b" in p.text(),
          "launch template not expanded:\n" + p.text())
    # An unknown task of a live actor: exit 2, listing the actor's tasks.
    a = actor(h, "--steps", 0, "--rate", 1000)
    wrong = learner(h, "goal9", "--wait-timeout", 30)
    expect_exit(wrong, 2, 40)
    check("goal0, goal1, goal2, goal3" in wrong.text(), "unknown-task message lists no tasks:\n" + wrong.text())
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    # No actor at all (another domain): exit 3 after the wait timeout.
    lonely = h.start("lonely", "chorus-learner", "--task", "goal0", "--wait-timeout", 1.5, "--domain", h.domain + 1,
                     dds=False)
    expect_exit(lonely, 3, 30)
    check("no actor" in lonely.text(), "no-actor message missing:\n" + lonely.text())
    print("%d bad argument cases exit 2; unknown task exits 2; no actor exits 3" % len(cases))


def test_launch(h):
    """chorus-launch (with --system) starts actor + 4 learners, interleaves logs, shows their
    progress, and all exit 0 with outputs."""
    report = os.path.join(h.work, "report.json")
    launch = h.start("launch", "chorus-launch", os.path.join(h.source, "deploy", "launch", "maze-4tasks.yaml"),
                     "--domain", h.domain, "--out", h.out("maze"), "--set", "steps=60000", "--set", "rate=30000",
                     "--report", report, "--progress", 0.5, "--system", "launched", dds=False)
    # (rate 30000: the run lasts about 2 s, several progress ticks after every learner's first
    # status; unpaced, 60000 steps could end within one tick, before goal0's row was shown)
    expect_exit(launch, 0, EXIT_TIMEOUT)
    text = launch.text()
    # --system reaches every process, and the progress table reads that system's statuses.
    check(text.count('"system":"launched"') == 5, "not every process (actor, 4 learners) ran in system 'launched'")
    check(re.search(r"(?m)^goal0 +\d+", text), "the progress table has no goal0 row:\n" + text[-3000:])
    for name in ["actor", "goal0", "goal1", "goal2", "goal3"]:
        check("[%-6s]" % name in text, "no prefixed log lines of " + name)
    check("---- progress" in text, "no progress table")
    entries = load_json(report)
    check(len(entries) == 5 and all(e["exit_code"] == 0 for e in entries), "exit report: %s" % entries)
    for t in ["goal0", "goal1", "goal2", "goal3"]:
        final = load_json(os.path.join(h.out("maze"), t, "final_params.json"))
        check(final["steps"] == 60000, "%s: %s steps" % (t, final["steps"]))
    # The hot-standby launch file: primary and standby of goal0 both learn the whole stream, and
    # the actor (--max-lag 300) is never starved of the owner's parameters.
    standby = h.start("standby", "chorus-launch", os.path.join(h.source, "deploy", "launch", "maze-standby.yaml"),
                      "--domain", h.domain, "--out", h.out("standby"), "--set", "steps=30000", dds=False)
    expect_exit(standby, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(h.out("standby"), "actor", "actor.json"))
    check(summary["completed"] and summary["params_accepted"] > 100, "maze-standby: actor completed %s, %d "
          "parameters accepted" % (summary["completed"], summary["params_accepted"]))
    for name in ["goal0", "goal0-standby", "goal1"]:
        final = load_json(os.path.join(h.out("standby"), name, "final_params.json"))
        check(final["finished_by"] == "end_of_stream" and final["counters"]["steps_trained"] > 20000,
              "maze-standby %s: %s, %d steps trained" % (name, final["finished_by"], final["counters"]["steps_trained"]))


def test_launch_interrupt(h):
    """SIGINT to chorus-launch reaches every process; each stops cleanly and writes its outputs."""
    report = os.path.join(h.work, "report.json")
    launch = h.start("launch", "chorus-launch", os.path.join(h.source, "deploy", "launch", "maze-4tasks.yaml"),
                     "--domain", h.domain, "--out", h.out("maze"), "--set", "steps=0", "--set", "rate=20000",
                     "--report", report, dds=False)
    wait_for_log(launch, r"\[actor *\] .*actor: step [1-9]\d{4,} ", 60, "the actor stepping")
    launch.signal(signal.SIGINT)
    expect_exit(launch, 0, 40)
    entries = load_json(report)
    check(len(entries) == 5 and all(e["exit_code"] == 0 and e["signal"] == 0 for e in entries), "exit report: %s" % entries)
    actor_summary = load_json(os.path.join(h.out("maze"), "actor", "actor.json"))
    for t in ["goal0", "goal1", "goal2", "goal3"]:
        final = load_json(os.path.join(h.out("maze"), t, "final_params.json"))
        check(final["steps"] > 0 and len(final["theta"]) == 96, "%s: no final parameters" % t)
    print("stopped at step %d; 5 processes exited 0 and wrote their outputs" % actor_summary["steps"])


def test_launch_respawn(h):
    """chorus-launch respawns a crashing process up to max_respawns, SIGKILLs one that ignores
    SIGINT after stop_timeout, and reports each exit."""
    launch_file = os.path.join(h.work, "respawn.yaml")
    marker = os.path.join(h.work, "stubborn-started")
    with open(launch_file, "w") as f:
        f.write("""name: respawn
stop_timeout: 1
processes:
  - name: crasher
    command: /bin/sh
    args: [-c, "echo crashing; exit 3"]
    respawn: true
    max_respawns: 2
    respawn_delay: 0.1
  - name: stubborn
    command: /bin/sh
    args: [-c, "trap '' INT; touch ${marker}; while true; do sleep 1; done"]
vars:
  marker: %s
""" % marker)
    report = os.path.join(h.work, "report.json")
    launch = h.start("launch", "chorus-launch", launch_file, "--report", report, dds=False)
    wait_for_log(launch, r"crasher exited with code 3(.|\n)*crasher exited with code 3(.|\n)*crasher exited with code 3",
                 30, "three crasher exits")
    deadline = time.monotonic() + 20
    while not os.path.exists(marker) and time.monotonic() < deadline:
        time.sleep(0.05)
    check(os.path.exists(marker), "stubborn process did not start")
    launch.signal(signal.SIGINT)
    expect_exit(launch, 1, 30)
    entries = {e["name"]: e for e in load_json(report)}
    check(entries["crasher"]["respawns"] == 2 and entries["crasher"]["exit_code"] == 3, "crasher: %s" % entries)
    check(entries["stubborn"]["signal"] == signal.SIGKILL, "stubborn was not SIGKILLed: %s" % entries)
    check(len(re.findall(r"\[crasher *\] crashing", launch.text())) == 3, "crasher output not prefixed 3 times")
    print("crasher respawned 2 times then reported exit 3; stubborn SIGKILLed after stop_timeout")


def client_profile(h, port):
    """deploy/qos/chorus-discovery-client.xml pointed at a server on 127.0.0.1:`port`: a CLIENT
    participant discovers only through the server (no multicast, no initial peers)."""
    with open(os.path.join(h.source, "deploy", "qos", "chorus-discovery-client.xml")) as f:
        text = f.read()
    check("<port>11811</port>" in text, "chorus-discovery-client.xml has no server port 11811")
    path = os.path.join(h.work, "discovery-client.xml")
    with open(path, "w") as f:
        f.write(text.replace("<port>11811</port>", "<port>%d</port>" % port))
    return path


def test_launch_discovery_server(h):
    """deploy/launch/maze-discovery.yaml: chorus-launch starts the discovery server first, waits
    until it listens, runs actor + 2 learners as its clients (they learn) and stops it last. A
    server that cannot take its port (held by another socket) starts nothing else (exit 1)."""
    port = 24000 + h.domain
    launch_file = os.path.join(h.source, "deploy", "launch", "maze-discovery.yaml")
    report = os.path.join(h.work, "report.json")
    launch = h.start("launch", "chorus-launch", launch_file, "--domain", h.domain, "--out", h.out("ds"), "--set",
                     "ds_port=%d" % port, "--set", "profiles=" + client_profile(h, port), "--set", "steps=40000",
                     "--report", report, dds=False)
    expect_exit(launch, 0, EXIT_TIMEOUT)
    text = launch.text()
    entries = load_json(report)
    check([e["name"] for e in entries] == ["discovery", "goal0", "goal2", "actor"] and
          all(e["exit_code"] == 0 and e["signal"] == 0 for e in entries), "exit report: %s" % entries)
    listening = text.find("discovery server discovery listening on UDP port %d" % port)
    check(listening >= 0, "no 'listening' line:\n" + text[-3000:])
    check("ROS_DISCOVERY_SERVER=127.0.0.1:%d" % port in text, "the clients' environment is not announced")
    started = [text.find("[%-9s] started pid" % name) for name in ("goal0", "goal2", "actor")]
    check(all(listening < i for i in started), "a process started before the server listened: %s" % started)
    exits = [text.find("%s exited with code 0" % name) for name in ("goal0", "goal2", "actor")]
    server_stop = text.find("SIGINT to the discovery server")
    check(all(0 <= i < server_stop for i in exits), "the server was stopped before the others exited: %s, %d" % (
        exits, server_stop))
    rates = {}
    for t in ("goal0", "goal2"):
        rows = [r for r in read_curves(os.path.join(h.out("ds"), t, "curves.csv")) if r[3] == t]
        check(len(rows) >= 2, t + ": fewer than two evaluations")
        first, last = float(rows[0][5]), float(rows[-1][5])
        check(last >= 2.0 * first and last >= first + 10.0, "%s did not learn: %.2f -> %.2f" % (t, first, last))
        rates[t] = (first, last)
    # The port already taken: the server exits before listening, nothing else starts.
    import socket
    holder = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        holder.bind(("127.0.0.1", port))
        blocked = h.start("launch-blocked", "chorus-launch", launch_file, "--domain", h.domain, "--out",
                          h.out("blocked"), "--set", "ds_port=%d" % port, dds=False)
        expect_exit(blocked, 1, 60)
    finally:
        holder.close()
    check("starting nothing else" in blocked.text() and "[actor" not in blocked.text(),
          "a blocked server still started the processes:\n" + blocked.text()[-2000:])
    print("discovery server on port %d listened before the 3 clients started and stopped after them; goal rate "
          "goal0 %.1f -> %.1f, goal2 %.1f -> %.1f; with the port taken: exit 1, nothing started" % (
              port, rates["goal0"][0], rates["goal0"][1], rates["goal2"][0], rates["goal2"][1]))


def read_checkpoint(path):
    """The JSON body of a learner checkpoint (after its format and checksum lines)."""
    with open(path) as f:
        f.readline()
        f.readline()
        return json.loads(f.read())


def test_checkpoint_restart(h):
    """kill -9 a learner, restart it from its checkpoint: version and policy quality continue."""
    ckpt = os.path.join(h.work, "goal0.ckpt")
    if os.path.exists(ckpt):
        os.remove(ckpt)  # from an earlier run of this test
    udp = udp_only(h)
    first = learner(h, "goal0", "--checkpoint", ckpt, "--checkpoint-every", 0.3, "--eval-every", 2000, *udp)
    a = actor(h, "--behavior", "fixed", "--steps", 0, "--rate", 5000, "--wait-learners", 1, "--seed", 6, *udp)
    wait_for_step(a, 40000, 60)
    before = [r for r in read_curves(os.path.join(h.out("goal0"), "curves.csv"))]
    check(len(before) >= 10, "too few evaluations before the kill")
    initial, last_before = float(before[0][5]), float(before[-1][5])
    first.signal(signal.SIGKILL)
    check(first.wait(10) == -signal.SIGKILL, "learner was not killed")
    saved = read_checkpoint(ckpt)
    check(saved["task"] == "goal0" and saved["next_seq"] > 30000, "checkpoint at step %s" % saved["next_seq"])
    second = h.start("goal0-b", "chorus-learner", "--task", "goal0", "--out", h.out("goal0-b"), "--status-period",
                     "0.5", "--checkpoint", ckpt, "--checkpoint-every", 0.3, "--eval-every", 2000, *udp)
    wait_for_log(second, r"resumed from .*parameter version (\d+)", 30, "the resume")
    wait_for_step(a, saved["next_seq"] + 20000, 60)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, EXIT_TIMEOUT)
    expect_exit(second, 0, EXIT_TIMEOUT)
    after = read_curves(os.path.join(h.out("goal0-b"), "curves.csv"))
    first_after = float(after[0][5])
    final = load_json(os.path.join(h.out("goal0-b"), "final_params.json"))
    check(final["version"] > saved["param_version"], "version %s did not continue past %s" % (
        final["version"], saved["param_version"]))
    check(final["counters"]["steps_trained"] > saved["counters"]["steps_trained"], "no training after the resume")
    check(final["counters"]["gaps"] >= 1, "the steps missed while down were not seen as a gap: %s" % final["counters"])
    # Quality kept: the first evaluation after the restart is near the last one before the kill
    # (at most 0.3 s of learning lost), far above the random policy's.
    check(first_after > 0.8 * last_before and first_after > 3 * initial,
          "goal rate %.2f after the restart vs %.2f before (random %.2f)" % (first_after, last_before, initial))
    print("checkpoint at step %d (version %d); goal rate %.2f before the kill, %.2f right after the restart; "
          "final version %d, %d gaps" % (saved["next_seq"], saved["param_version"], last_before, first_after,
                                          final["version"], final["counters"]["gaps"]))
    # A corrupted checkpoint is refused at start (exit 2, named), never half-loaded.
    with open(ckpt, "rb") as f:
        data = bytearray(f.read())
    data[-5] ^= 0x01
    with open(ckpt, "wb") as f:
        f.write(bytes(data))
    third = h.start("goal0-c", "chorus-learner", "--task", "goal0", "--checkpoint", ckpt, "--wait-timeout", 30)
    expect_exit(third, 2, 20)
    check("checksum mismatch" in third.text(), "corrupt checkpoint not named: " + third.text()[-500:])
    subprocess.run(["fastdds", "shm", "clean"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def version_changes(echo):
    """(batch first_seq, [positions inside the batch where param_version changes]) for each
    sample that `chorus-monitor echo transitions --json --full` printed."""
    rows = []
    for line in echo.text().splitlines():
        if line.startswith("{"):
            data = json.loads(line)["data"]
            v = data["param_version"]
            rows.append((data["first_seq"], [i for i in range(1, len(v)) if v[i] != v[i - 1]], v[0]))
    return rows


def test_params_every(h):
    """--params-every 16 at batch 256: the behavior takes new parameters inside a batch, at
    steps that are multiples of 16 only (each step's param_version shows it); control: without
    it every step of a batch acts with the batch's first version."""
    found = {}
    for name, extra in [("every16", ["--params-every", 16]), ("control", [])]:
        lrn = h.start("learner-" + name, "chorus-learner", "--task", "goal0", "--out", h.out("learner-" + name),
                      "--publish-every", 16)
        echo = h.start("echo-" + name, "chorus-monitor", "echo", "transitions", "--json", "--full", "--count", 40)
        a = h.start("actor-" + name, "chorus-actor", "--out", h.out("actor-" + name), "--behavior", "task:goal0",
                    "--batch", 256, "--steps", 153600, "--rate", 20000, "--wait-learners", 1, *extra)
        for p in (a, lrn, echo):
            expect_exit(p, 0, EXIT_TIMEOUT)
        rows = version_changes(echo)
        check(len(rows) == 40, "%s: %d batches echoed, expected 40" % (name, len(rows)))
        found[name] = rows
    inside = [(seq, c) for seq, c, _ in found["every16"] if c]
    check(inside and all(i % 16 == 0 for _, c in inside for i in c),
          "--params-every 16: version changes inside batches at %s" % inside[:5])
    control_inside = [(seq, c) for seq, c, _ in found["control"] if c]
    versions = {first for _, _, first in found["control"]}
    check(not control_inside and len(versions) > 1, "control: changes inside batches %s, batch versions %s" % (
        control_inside[:5], sorted(versions)[:10]))
    lag = {n: load_json(os.path.join(h.out("actor-" + n), "actor.json"))["mean_behavior_lag_steps"] for n in found}
    print("--params-every 16: %d of 40 batches took new parameters inside, always at a multiple of 16; control: "
          "none of 40 (%d versions between batches); mean behavior lag %.0f against %.0f steps" % (
              len(inside), len(versions), lag["every16"], lag["control"]))


TESTS = {
    "learn": test_learn,
    "equivalence": test_equivalence,
    "equivalence_recommended": test_equivalence_recommended,
    "join_at_runtime": test_join_at_runtime,
    "learner_killed": test_learner_killed,
    "realtime_pause": test_realtime_pause,
    "actor_replaced": test_actor_replaced,
    "switching_statistics": test_switching_statistics,
    "bad_arguments": test_bad_arguments,
    "malformed_samples": test_malformed_samples,
    "launch": test_launch,
    "launch_interrupt": test_launch_interrupt,
    "launch_respawn": test_launch_respawn,
    "launch_discovery_server": test_launch_discovery_server,
    "checkpoint_restart": test_checkpoint_restart,
    "two_systems_unnamed": test_two_systems_unnamed,
    "multi_task": test_multi_task,
    "two_systems_named": test_two_systems_named,
    "hot_standby": test_hot_standby,
    "params_every": test_params_every,
}

if __name__ == "__main__":
    sys.exit(main(TESTS))
