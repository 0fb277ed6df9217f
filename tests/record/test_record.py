"""Process-level tests of chorus-record over real DDS (one domain per test): an actor's
stream recorded to MCAP, checked with chorus's reader (chorus-mcap-info) and with an
independent one (npm's @mcap/core, tests/record/mcap-check). Exit 77 when node or @mcap/core
is missing. Run by ctest: test_record.py TEST --bin DIR --work DIR --domain N --source DIR."""
import glob
import json
import os
import shutil
import signal
import subprocess
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "integration"))
from chorus_processes import TestFailure, check, expect_exit, main, wait_for_log  # noqa: E402

EXIT_TIMEOUT = 120
SKIP = 77


def checker_dir(h):
    return os.path.join(h.source, "tests", "record", "mcap-check")


def require_independent_reader(h):
    """Exits 77 (skipped) when node or the pinned @mcap/core is not installed (tools/bootstrap)."""
    if shutil.which("node") is None or not os.path.isdir(os.path.join(checker_dir(h), "node_modules", "@mcap", "core")):
        print("SKIP: node or @mcap/core missing (run tools/bootstrap, which runs npm ci in tests/record/mcap-check)")
        sys.exit(SKIP)


def recorder(h, name, out, *args):
    """Starts chorus-record into `out`, emptied first (the recorder never overwrites a file)."""
    shutil.rmtree(out, ignore_errors=True)
    return h.start(name, "chorus-record", "--out", out, "--status-period", "0.5", *args)


def actor(h, *args):
    return h.start("actor", "chorus-actor", "--out", h.out("actor"), "--status-period", "0.25", *args)


def learner(h, task, *args):
    return h.start(task, "chorus-learner", "--task", task, "--out", h.out(task), "--status-period", "0.5", *args)


def files_of(out):
    files = sorted(glob.glob(os.path.join(out, "*.mcap")))
    check(files, "no .mcap file in " + out)
    return files


def our_reader(h, files):
    """chorus-mcap-info's JSON line per file (exit 0 expected)."""
    run = subprocess.run([os.path.join(h.bin_dir, "chorus-mcap-info")] + files, capture_output=True, text=True,
                         timeout=120)
    check(run.returncode == 0, "chorus-mcap-info exit %d: %s %s" % (run.returncode, run.stdout, run.stderr))
    return [json.loads(line) for line in run.stdout.splitlines()]


def independent_reader(h, files, allow_truncated=False):
    """@mcap/core's JSON line per file (exit 0 expected: CRCs, indexes and counts agree)."""
    argv = ["node", os.path.join(checker_dir(h), "check.mjs")] + (["--allow-truncated"] if allow_truncated else [])
    run = subprocess.run(argv + files, capture_output=True, text=True, timeout=300, cwd=checker_dir(h))
    check(run.returncode == 0, "@mcap/core check exit %d: %s %s" % (run.returncode, run.stdout, run.stderr))
    return [json.loads(line) for line in run.stdout.splitlines()]


def compare_readers(ours, theirs):
    """Same messages per topic in every file, from both readers."""
    for o, t in zip(ours, theirs):
        check(o["topics"] == t["topics"], "%s: chorus reader %s, @mcap/core %s" % (o["file"], o["topics"], t["topics"]))
    return sum(o["topics"].get("chorus/transitions", 0) for o in ours)


def recorded_stream(ours):
    """(steps, first seq, next seq, gaps, end-of-stream total) over the files of a recording in order."""
    steps = sum(o["steps"] for o in ours)
    totals = [o["end_of_stream_total_steps"] for o in ours if o["end_of_stream_total_steps"] is not None]
    batches = [o for o in ours if o["steps"] > 0]
    check(batches, "no transitions recorded")
    return steps, batches[0]["first_seq"], batches[-1]["next_seq"], sum(o["gaps"] for o in ours), totals


def record_until_end(h, flow, steps, extra_actor=()):
    """Recorder (--until-end, split by 1 MB) + actor + one learner; returns (files, ours, theirs, log)."""
    require_independent_reader(h)
    out = h.out("record")
    rec = recorder(h, "record", out, "--until-end", "--compression", "zstd", "--split-size", 1)
    a = actor(h, "--behavior", "fixed", "--flow", flow, "--batch", 256, "--steps", steps, "--wait-learners", 1,
              *extra_actor)
    # The learner (which releases the actor) starts once the recorder holds the transition stream.
    wait_for_log(rec, r"matched the actor's transition writer", 30, "recorder matched the transitions")
    lrn = learner(h, "goal0")
    expect_exit(a, 0, EXIT_TIMEOUT)
    expect_exit(lrn, 0, EXIT_TIMEOUT)
    expect_exit(rec, 0, EXIT_TIMEOUT)
    files = files_of(out)
    ours = our_reader(h, files)
    theirs = independent_reader(h, files)
    for o in ours:
        check(o["complete"] and not o["truncated"], o["file"] + ": not complete: " + json.dumps(o))
        check(o["topics"].get("chorus/env_spec", 0) >= 1, o["file"] + ": no EnvSpec (every split file repeats it)")
    for t in theirs:
        check([s[1] for s in t["schemas"]] == ["omgidl"] * len(t["schemas"]) and t["encodings"] == ["cdr"],
              t["file"] + ": schemas/encodings " + json.dumps(t))
    return files, ours, theirs, rec.text()


def test_record_lossless(h):
    """Lossless: every step 0..N-1 once, the end of stream, split files, both readers agree."""
    steps = 200000
    files, ours, theirs, log = record_until_end(h, "lossless", steps)
    recorded, first, nxt, gaps, totals = recorded_stream(ours)
    transitions = compare_readers(ours, theirs)
    check(recorded == steps and first == 0 and nxt == steps and gaps == 0,
          "recorded %d steps, seq %d..%d, %d gaps; expected 0..%d" % (recorded, first, nxt, gaps, steps))
    check(totals == [steps], "end of stream totals %s" % totals)
    check(len(files) >= 2, "expected --split-size 1 to split %d steps into several files, got %d" % (steps, len(files)))
    check(transitions == steps // 256 + (1 if steps % 256 else 0), "%d transition batches" % transitions)
    size = sum(os.path.getsize(f) for f in files)
    print("recorded %d steps in %d files, %d bytes, %.2f bytes/step; %d batches read by both readers"
          % (recorded, len(files), size, size / recorded, transitions))
    print(log.strip().splitlines()[-len(files) - 1])


def test_record_realtime(h):
    """Realtime: the recorder never holds the actor; what it got is readable and counted."""
    steps = 100000
    files, ours, theirs, _ = record_until_end(h, "realtime", steps, ["--rate", 50000])
    recorded, first, nxt, gaps, totals = recorded_stream(ours)
    compare_readers(ours, theirs)
    check(totals == [steps], "end of stream totals %s" % totals)
    check(0 < recorded <= steps and nxt <= steps, "recorded %d steps, next seq %d of %d" % (recorded, nxt, steps))
    print("realtime: recorded %d of %d steps, %d gaps, %d files" % (recorded, steps, gaps, len(files)))


def check_recorders_in_monitor(h, outs):
    """`chorus-monitor status --json` lists each running recorder (outs: its --out -> compression) with
    what it has written: files, bytes, messages per channel, transitions recorded and their rate."""
    run = subprocess.run([os.path.join(h.bin_dir, "chorus-monitor"), "status", "--once", "--json", "--duration", "3",
                          "--domain", str(h.domain)], capture_output=True, text=True, timeout=60)
    check(run.returncode == 0, "chorus-monitor status exit %d: %s" % (run.returncode, run.stderr))
    rows = {os.path.dirname(r["file"]): r for r in json.loads(run.stdout)["recorders"]}
    check(sorted(rows) == sorted(outs), "recorders in chorus-monitor status: %s, expected %s" % (sorted(rows), sorted(outs)))
    for out, compression in outs.items():
        r = rows[out]
        per_channel = dict(zip(r["channel_names"], r["channel_messages"]))
        check(r["state"] == "alive" and r["recorder_state"] == "recording" and r["compression"] == compression,
              "recorder of %s: %s" % (out, json.dumps(r)))
        check(r["files"] >= 1 and r["bytes_written"] > 0 and r["steps"] >= 10000 and r["steps_per_second"] > 0 and
              r["next_seq"] >= r["steps"] and r["actor_id"] != "0000000000000000",
              "recorder of %s: figures %s" % (out, json.dumps(r)))
        check(per_channel["chorus/env_spec"] >= 1 and per_channel["chorus/transitions"] >= 10000 // 256 and
              sum(r["channel_messages"]) == r["messages"], "recorder of %s: messages per channel %s of %d"
              % (out, per_channel, r["messages"]))
    print("chorus-monitor status: %s" % "; ".join("%s %d steps %.0f steps/s %d B compression %.1fx lag %d" % (
        r["compression"], r["steps"], r["steps_per_second"], r["bytes_written"], r["compression_ratio"], r["lag_steps"])
        for r in rows.values()))


def test_record_signals(h):
    """SIGINT finishes a complete file; kill -9 leaves one readable up to its last chunk; while
    they record, chorus-monitor status lists both recorders."""
    require_independent_reader(h)
    clean_out, killed_out = h.out("record-sigint"), h.out("record-kill9")
    clean = recorder(h, "record-sigint", clean_out, "--compression", "lz4", "--flush-every", 0.2)
    killed = recorder(h, "record-kill9", killed_out, "--compression", "zstd", "--flush-every", 0.2, "--chunk-size", 64)
    a = actor(h, "--behavior", "fixed", "--flow", "realtime", "--batch", 256, "--steps", 0, "--rate", 20000)
    for r in (clean, killed):
        wait_for_log(r, r"recorded (\d{5,}) steps", 60, r.name + " recording 10000+ steps")
    check_recorders_in_monitor(h, {clean_out: "lz4", killed_out: "zstd"})
    killed.popen.send_signal(signal.SIGKILL)
    killed.wait(10)
    clean.signal(signal.SIGINT)
    expect_exit(clean, 0, 30)
    a.signal(signal.SIGINT)
    expect_exit(a, 0, 30)
    clean_files = files_of(clean_out)
    ours = our_reader(h, clean_files)
    check(all(o["complete"] for o in ours), "SIGINT: file not complete: %s" % ours)
    compare_readers(ours, independent_reader(h, clean_files))
    killed_files = files_of(killed_out)
    ours = our_reader(h, killed_files)
    check(ours[-1]["truncated"] and not ours[-1]["complete"], "kill -9: expected a truncated file: %s" % ours[-1])
    check(ours[-1]["steps"] >= 10000, "kill -9: only %d steps readable" % ours[-1]["steps"])
    theirs = independent_reader(h, killed_files, allow_truncated=True)
    check(theirs[-1]["truncated"], "@mcap/core read the killed recorder's file as complete")
    compare_readers(ours, theirs)
    print("kill -9: %s" % ours[-1]["truncation"])


def test_record_bad_flags(h):
    """Bad values exit 2 naming the value and the accepted range."""
    cases = [
        (["--split-size", "-1"], "--split-size"),
        (["--compression", "gzip"], "'gzip'"),
        (["--domain", "300"], "--domain 300 is out of range [0, 232]"),
        (["--chunk-size", "0"], "--chunk-size 0 is out of range [1, 1048576] KB"),
        (["--status-period", "0"], "--status-period"),
    ]
    for args, expected in cases:
        p = h.start("bad", "chorus-record", "--out", h.out("bad"), *args, dds=False)
        expect_exit(p, 2, 30)
        check(expected in p.text(), "%s: message lacks %r: %s" % (args, expected, p.text()))


def test_record_disk_full(h):
    """A full disk (a 300 KB tmpfs made here; root needed, else 77): exit 1 naming the file,
    offset and reason; the realtime actor is unaffected."""
    if os.geteuid() != 0 or shutil.which("mount") is None:
        print("SKIP: needs root to mount a small tmpfs")
        sys.exit(SKIP)
    mount = os.path.join(h.work, "small-disk")
    os.makedirs(mount, exist_ok=True)
    subprocess.run(["umount", mount], capture_output=True)
    check(subprocess.run(["mount", "-t", "tmpfs", "-o", "size=300k", "tmpfs", mount]).returncode == 0, "mount failed")
    try:
        rec = recorder(h, "record", os.path.join(mount, "rec"), "--compression", "none", "--until-end")
        a = actor(h, "--behavior", "fixed", "--flow", "realtime", "--batch", 256, "--steps", 100000, "--rate", 50000)
        expect_exit(rec, 1, EXIT_TIMEOUT)
        expect_exit(a, 0, EXIT_TIMEOUT)
        line = wait_for_log(rec, r"recording failed: (\S+\.mcap): write failed at offset \d+ \(No space left on device\)",
                            1, "the disk-full error").group(0)
        with open(os.path.join(h.out("actor"), "actor.json")) as f:
            check(json.load(f)["steps"] == 100000, "the actor did not finish its 100000 steps")
        print(line)
    finally:
        subprocess.run(["umount", mount], capture_output=True)


TESTS = {
    "record_lossless": test_record_lossless,
    "record_realtime": test_record_realtime,
    "record_signals": test_record_signals,
    "record_bad_flags": test_record_bad_flags,
    "record_disk_full": test_record_disk_full,
}

if __name__ == "__main__":
    sys.exit(main(TESTS))
