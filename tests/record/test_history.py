"""Process-level tests of chorus-learner --history over real DDS and real MCAP files (one
domain per test): a learner that learns a recording offline equals, bit for bit, the learner
that was fed the same stream live; a learner that joins a running system with --history learns
every step from 0 exactly once; truncated, corrupt and foreign recordings are reported.
Run by ctest: test_history.py TEST --bin DIR --work DIR --domain N --source DIR."""
import os
import shutil
import signal
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "integration"))
from chorus_processes import check, expect_exit, load_json, main, read_curves, wait_for_log, wait_for_step  # noqa: E402
from test_record import actor, files_of, learner, our_reader, recorder  # noqa: E402

EXIT_TIMEOUT = 120


def record_run(h, name, steps, *actor_args, task="goal0", recorder_args=("--chunk-size", 64)):
    """Recorder (--until-end, files split at 1 MB, `recorder_args`) + a fixed-behavior lossless
    actor of `steps` + one live learner of `task` that releases it; returns (recording
    directory, the live learner's output)."""
    out = h.out(name)
    rec = recorder(h, name, out, "--until-end", "--split-size", 1, *recorder_args)
    a = actor(h, "--behavior", "fixed", "--flow", "lossless", "--batch", 256, "--steps", steps, "--wait-learners", 1,
              *actor_args)
    wait_for_log(rec, r"matched the actor's transition writer", 30, "recorder matched the transitions")
    lrn = h.start(name + "-" + task, "chorus-learner", "--task", task, "--out", h.out(name + "-" + task),
                  "--status-period", 0.5)
    for p in (a, lrn, rec):
        expect_exit(p, 0, EXIT_TIMEOUT)
    return out, h.out(name + "-" + task)


def live_recording(h, steps, behavior, *first_learner_args):
    """Recorder (--until-end, chunks closed every 0.2 s) + a lossless actor of `steps` at 50 000
    steps/s with `behavior` + goal0's learner (`first_learner_args`) that releases it; returns
    (recording directory, recorder, actor, goal0's learner)."""
    out = h.out("record")
    rec = recorder(h, "record", out, "--until-end", "--flush-every", 0.2)
    a = actor(h, "--behavior", behavior, "--flow", "lossless", "--batch", 100, "--steps", steps, "--rate", 50000,
              "--wait-learners", 1)
    wait_for_log(rec, r"matched the actor's transition writer", 30, "recorder matched the transitions")
    return out, rec, a, learner(h, "goal0", *first_learner_args)


def offline(h, name, task, *history, code=0, preset="paper"):
    """chorus-learner --offline on `history` (no --domain: it joins none); returns (process, out)."""
    out = h.out(name)
    p = h.start(name, "chorus-learner", "--task", task, "--preset", preset, "--offline", "--history", *history,
                "--out", out, dds=False)
    expect_exit(p, code, EXIT_TIMEOUT)
    return p, out


def same_learning(a_dir, b_dir):
    """θ and every curve row equal (bit for bit: the same decimal text)."""
    a, b = load_json(os.path.join(a_dir, "final_params.json")), load_json(os.path.join(b_dir, "final_params.json"))
    return a["theta"] == b["theta"] and read_curves(os.path.join(a_dir, "curves.csv")) == read_curves(
        os.path.join(b_dir, "curves.csv"))


def test_history_offline(h):
    """Offline learning of a recording equals the live learner of that stream, bit for bit;
    a prefix of the recording (negative control) does not."""
    steps = 200000
    rec, live = record_run(h, "record", steps, task="goal1", recorder_args=())  # 4 MB chunks: split files
    files = files_of(rec)
    check(len(files) >= 2, "expected --split-size 1 to split the recording, got %d file(s)" % len(files))
    _, full = offline(h, "offline", "goal1", rec)
    summary = load_json(os.path.join(full, "final_params.json"))
    counters = summary["counters"]
    check(summary["finished_by"] == "end_of_stream" and counters["steps_trained"] == steps and counters["gaps"] == 0,
          "offline: %s, counters %s" % (summary["finished_by"], counters))
    check(summary["history"]["files"] == len(files), "offline read %s" % summary["history"])
    check(same_learning(live, full), "offline θ or curves differ from the live learner's")
    _, prefix = offline(h, "offline-prefix", "goal1", files[0])
    part = load_json(os.path.join(prefix, "final_params.json"))
    check(part["finished_by"] == "end_of_history" and part["steps"] < steps, "prefix: %s at %d" %
          (part["finished_by"], part["steps"]))
    check(not same_learning(live, prefix), "negative control: a prefix of the recording learned the same θ")
    print("offline = live bit for bit over %d steps in %d files; the first file alone ends at step %d"
          % (steps, len(files), part["steps"]))


def test_history_join(h):
    """A learner that joins a running system with --history learns every step 0..N-1 exactly
    once (then live), equal bit for bit to learning the whole recording; a learner that joins
    at the same moment without history (control) starts where it joined."""
    steps, join_at = 300000, 100000
    out, rec, a, first = live_recording(h, steps, "fixed")
    wait_for_step(a, join_at, 60)
    joined = learner(h, "goal1", "--history", out)
    fresh = h.start("goal1-fresh", "chorus-learner", "--task", "goal1", "--out", h.out("goal1-fresh"),
                    "--status-period", 0.5)
    for p in (a, first, joined, fresh, rec):
        expect_exit(p, 0, EXIT_TIMEOUT)
    wait_for_log(joined, r"history reached the live stream \(first live step (\d+)", 1, "history reaching live")
    summary = load_json(os.path.join(h.out("goal1"), "final_params.json"))
    c, hist = summary["counters"], summary["history"]
    check(c["steps_trained"] == steps and c["transitions_seen"] == steps and c["gaps"] == 0 and c["trace_resets"] == 0,
          "joined learner counters %s" % c)
    check(hist["live_from"] >= join_at, "joined at live step %d, expected >= %d" % (hist["live_from"], join_at))
    curve_steps = [int(row[2]) for row in read_curves(os.path.join(h.out("goal1"), "curves.csv"))]
    check(curve_steps == list(range(0, steps + 1, 1000)), "curve steps %s..." % curve_steps[:5])
    _, whole = offline(h, "offline", "goal1", out)
    check(same_learning(h.out("goal1"), whole), "--history + live differs from learning the whole recording")
    control = load_json(os.path.join(h.out("goal1-fresh"), "final_params.json"))
    control_first = int(read_curves(os.path.join(h.out("goal1-fresh"), "curves.csv"))[0][2])
    check(control["counters"]["steps_trained"] < steps and control_first >= join_at,
          "control without history trained %d steps from %d" % (control["counters"]["steps_trained"], control_first))
    print("joined at live step %d: %d steps trained (history + live), 0 gaps; without history: %d from step %d"
          % (hist["live_from"], c["steps_trained"], control["counters"]["steps_trained"], control_first))


def test_history_launch(h):
    """deploy/launch/maze-4tasks-recorded.yaml: actor (switching behavior, lossless), 4 learners
    and the recorder from step 0; each task learned offline from the recording equals, bit for
    bit, its learner in the launched system (the switching stream depends on the learners, and
    the recording holds exactly the stream they were fed)."""
    steps = 60000
    out = h.out("maze")
    shutil.rmtree(out, ignore_errors=True)  # the recorder never overwrites: no file of an earlier run
    launch = h.start("launch", "chorus-launch", os.path.join(h.source, "deploy", "launch", "maze-4tasks-recorded.yaml"),
                     "--domain", h.domain, "--out", out, "--set", "steps=%d" % steps, dds=False)
    expect_exit(launch, 0, EXIT_TIMEOUT)
    check("[recorder" in launch.text(), "no log lines of the recorder")
    recording = os.path.join(out, "recording")
    for task in ("goal0", "goal1", "goal2", "goal3"):
        _, learned = offline(h, "offline-" + task, task, recording, preset="recommended")  # the launch file's
        check(load_json(os.path.join(learned, "final_params.json"))["steps"] == steps, task + ": not every step learned")
        check(same_learning(os.path.join(out, task), learned), task + ": offline θ differs from the launched learner's")
    _, other = offline(h, "offline-goal1-paper", "goal1", recording)
    check(not same_learning(os.path.join(out, "goal1"), other), "negative control: the paper preset learned the same θ")
    print("4 tasks: offline from the launched system's recording = its learners, bit for bit (%d steps)" % steps)


def corrupt_copy(src, dst):
    """`src` with 32 bytes in the middle of the file inverted."""
    shutil.copyfile(src, dst)
    size = os.path.getsize(dst)
    with open(dst, "r+b") as f:
        f.seek(size // 2)
        data = f.read(32)
        f.seek(size // 2)
        f.write(bytes(b ^ 0xFF for b in data))


def test_history_faults(h):
    """Truncated (recorder killed -9): learned up to the last chunk, reported. Corrupt chunk:
    exit 1 naming file and offset, nothing after it learned. Another environment or stream:
    exit 2. Bad flags: exit 2."""
    killed_out = h.out("killed")
    killed = recorder(h, "killed", killed_out, "--flush-every", 0.2, "--chunk-size", 64)
    a = actor(h, "--behavior", "fixed", "--flow", "realtime", "--batch", 256, "--steps", 0, "--rate", 20000)
    wait_for_log(killed, r"recorded (\d{5,}) steps", 60, "recording 10000+ steps")
    killed.popen.send_signal(signal.SIGKILL)
    killed.wait(10)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    readable = our_reader(h, files_of(killed_out))[-1]
    check(readable["truncated"], "kill -9 left a complete file: %s" % readable)
    p, out = offline(h, "offline-truncated", "goal0", killed_out)
    summary = load_json(os.path.join(out, "final_params.json"))
    check(summary["steps"] == readable["next_seq"] and summary["history"]["truncations"],
          "truncated: learned to %d, readable to %d, %s" % (summary["steps"], readable["next_seq"], summary["history"]))
    check("a file ends early" in p.text(), "the truncation is not in the log")

    good, _ = record_run(h, "good", 60000)
    bad = os.path.join(h.work, "corrupt.mcap")
    corrupt_copy(files_of(good)[0], bad)
    p, out = offline(h, "offline-corrupt", "goal0", bad, code=1)
    line = wait_for_log(p, r"corrupt\.mcap\S*:? .*offset \d+.*", 1, "the corrupt chunk's file and offset").group(0)
    check(load_json(os.path.join(out, "final_params.json"))["steps"] < 60000, "learned past the corrupt chunk")

    small = os.path.join(h.source, "deploy", "envs", "small16.maze")
    other_env, _ = record_run(h, "other-env", 20000, "--maze", small)
    p, _ = offline(h, "offline-other-env", "goal0", good, other_env, code=2)
    check("another environment" in p.text(), "other environment: %s" % p.text()[-500:])
    other_run, _ = record_run(h, "other-run", 20000)
    p, _ = offline(h, "offline-other-run", "goal0", good, other_run, code=2)
    check("another stream" in p.text(), "other stream: %s" % p.text()[-500:])

    for args, expected in [(["--offline"], "--offline needs --history"),
                           (["--history", os.path.join(h.work, "nothing-here")], "no such file"),
                           (["--history", good, "--history-wait", "-1"], "--history-wait")]:
        p = h.start("bad", "chorus-learner", "--task", "goal0", *args, dds=False)
        expect_exit(p, 2, 30)
        check(expected in p.text(), "%s: message lacks %r: %s" % (args, expected, p.text()[-500:]))
    print("truncated: learned %d steps (%s); corrupt: %s" % (summary["steps"], summary["history"]["truncations"][0],
                                                             line))


TESTS = {
    "history_offline": test_history_offline,
    "history_join": test_history_join,
    "history_faults": test_history_faults,
    "history_launch": test_history_launch,
}

if __name__ == "__main__":
    sys.exit(main(TESTS))
