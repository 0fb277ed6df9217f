"""Smoke test of chorus-bench's distributed cases (transport with and without data sharing, latency, replay,
task_scaling with 1 and 4 tasks;
with --with-crawler the crawler and its raw-Bullet reference) with tiny sizes: the run exits 0 and its JSON
holds the documented keys with positive, finite values, and the data-sharing run's learner maps the actor's
data-sharing segment. No timing checks."""
import argparse
import json
import math
import os
import subprocess
import sys


def positive(value):
    """True for a finite number > 0."""
    return isinstance(value, (int, float)) and math.isfinite(value) and value > 0


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bench", required=True, help="path of chorus-bench")
    parser.add_argument("--work", required=True)
    parser.add_argument("--domain-base", type=int, required=True)
    parser.add_argument("--with-crawler", action="store_true", help="this build has Bullet: run the crawler case")
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    out = os.path.join(args.work, "bench.json")
    problems = []

    # Bad flags: exit 2, naming the value.
    for flags, named in ((["--cases", "transport,warp"], "warp"),
                         (["--transport-learners", "1,x"], "x"),
                         (["--transport-batches", "0"], "0"),
                         (["--transport-data-sharing", "off,on"], "on"),
                         (["--cases", "task_scaling", "--task-scaling-tasks", "4,0"], "0"),
                         (["--cases", "task_scaling", "--task-scaling-tasks", "962"], "962"),
                         (["--cases", "fleet", "--fleet-actors", "1,17"], "17")):
        run = subprocess.run([args.bench] + flags, capture_output=True, text=True, timeout=60)
        if run.returncode != 2 or named not in run.stderr:
            problems.append("%s: exit %d (expected 2), stderr %r" % (flags, run.returncode, run.stderr[-300:]))

    cases = "transport,latency,replay,task_scaling" + (",crawler" if args.with_crawler else "")
    # Two transport runs (N = 2, batch 16, data sharing off then auto) and two latency runs: 4 domains.
    argv = [args.bench, "--cases", cases, "--steps", "100000", "--transport-learners", "2",
            "--transport-batches", "16", "--transport-data-sharing", "off,auto", "--crawler-steps", "200",
            "--warmup", "0.5", "--seconds", "1", "--latency-samples", "40", "--latency-interval-ms", "5",
            "--task-scaling-tasks", "1,4", "--task-scaling-steps", "3000",
            "--domain-base", str(args.domain_base), "--work", os.path.join(args.work, "logs"), "--json", out]
    run = subprocess.run(argv, capture_output=True, text=True, timeout=240)
    print(run.stdout)
    if run.returncode != 0:
        print(run.stderr, file=sys.stderr)
        print("FAIL: chorus-bench exited %d" % run.returncode)
        return 1
    with open(out) as f:
        result = json.load(f)

    rows = result.get("transport")
    if not isinstance(rows, list) or len(rows) != 2:
        problems.append("transport: expected a list of 2 rows, got %r" % (rows,))
    else:
        for row, sharing in zip(rows, (False, True)):
            if row.get("learners") != 2 or row.get("batch") != 16 or row.get("data_sharing") is not sharing:
                problems.append("transport row %r: wrong learners/batch/data_sharing" % row)
            for key in ("transitions_per_s_per_learner", "inproc_transitions_per_s", "ratio",
                        "actor_cpu_ns_per_transition"):
                if not positive(row.get(key)):
                    problems.append("transport data sharing %s: %s = %r is not a positive finite number" %
                                    (sharing, key, row.get(key)))
        # With data sharing the learner maps the actor's transition history (64 samples of the
        # bounded type, megabytes); without it at most the small end-of-stream segment.
        off, on = (row.get("learner_shared_bytes", 0) for row in rows)
        if not on - off >= 1 << 20:
            problems.append("transport: the data-sharing learner maps %r bytes of data-sharing segments, the other "
                            "%r: the transition stream did not use data sharing" % (on, off))
    if args.with_crawler:
        for key in ("crawler_env_steps_per_s", "crawler_raw_bullet_steps_per_s", "crawler_raw_bullet_ratio"):
            if not positive(result.get(key)):
                problems.append("crawler: %s = %r is not a positive finite number" % (key, result.get(key)))
    for key in ("replay_file_steps_per_s", "replay_memory_steps_per_s", "replay_bytes_per_step"):
        if not positive(result.get(key)):
            problems.append("replay: %s = %r is not a positive finite number" % (key, result.get(key)))
    if result.get("replay_same_theta") is not True:
        problems.append("replay: learning from the file and from memory ended with different theta")
    scaling = result.get("task_scaling")
    if not isinstance(scaling, list) or [r.get("tasks") for r in scaling] != [1, 4]:
        problems.append("task_scaling: expected rows for 1 and 4 tasks, got %r" % (scaling,))
    else:
        for row in scaling:
            for key in ("updates_per_s_total", "single_learner_updates_per_s", "ratio", "grouped_updates_per_s_total",
                        "grouped_ratio"):
                if not positive(row.get(key)):
                    problems.append("task_scaling T=%s: %s = %r is not a positive finite number" %
                                    (row["tasks"], key, row.get(key)))
            for ratio, total in (("ratio", "updates_per_s_total"), ("grouped_ratio", "grouped_updates_per_s_total")):
                if positive(row.get(ratio)) and abs(row[ratio] - row[total] /
                                                    row["single_learner_updates_per_s"]) > 1e-9 * row[ratio]:
                    problems.append("task_scaling T=%s: %s is not %s / single" % (row["tasks"], ratio, total))
            maze = os.path.join(args.work, "logs", "tasks-%d.maze" % row["tasks"])
            if not os.path.exists(maze) or open(maze).read().count("\ngoal ") != row["tasks"]:
                problems.append("task_scaling: %s missing or without %d goal lines" % (maze, row["tasks"]))
    for key in ("latency_shm_ms", "latency_udp_ms"):
        entry = result.get(key)
        if not isinstance(entry, dict):
            problems.append("%s missing" % key)
            continue
        for field in ("median", "p99"):
            if not positive(entry.get(field)):
                problems.append("%s.%s = %r is not a positive finite number" % (key, field, entry.get(field)))
        if not (isinstance(entry.get("count"), int) and entry["count"] > 0):
            problems.append("%s.count = %r" % (key, entry.get("count")))
        if positive(entry.get("median")) and positive(entry.get("p99")) and entry["p99"] < entry["median"]:
            problems.append("%s: p99 %r below the median %r" % (key, entry["p99"], entry["median"]))

    problems += fleet_case(args)
    for p in problems:
        print("FAIL: " + p)
    if not problems:
        print("PASS: chorus-bench transport + latency JSON")
    return 1 if problems else 0


def fleet_case(args):
    """The fleet case alone (after the others: its runs reuse the first domains), K = 1 and 2
    actors x N = 2 learners: its rows, with positive figures and ratio = distributed / in process."""
    out = os.path.join(args.work, "fleet.json")
    argv = [args.bench, "--cases", "fleet", "--fleet-actors", "1,2", "--fleet-learners", "2", "--warmup", "0.5",
            "--seconds", "1", "--domain-base", str(args.domain_base), "--work", os.path.join(args.work, "logs"),
            "--json", out]
    run = subprocess.run(argv, capture_output=True, text=True, timeout=240)
    print(run.stdout)
    if run.returncode != 0:
        return ["chorus-bench --cases fleet exited %d: %s" % (run.returncode, run.stderr[-2000:])]
    with open(out) as f:
        rows = json.load(f).get("fleet")
    if not isinstance(rows, list) or [r.get("actors") for r in rows] != [1, 2]:
        return ["fleet: expected rows for K = 1 and 2, got %r" % (rows,)]
    problems = []
    for row in rows:
        for key in ("transitions_per_s_per_learner", "inproc_transitions_per_s", "ratio", "actor_steps_per_s_total"):
            if not positive(row.get(key)):
                problems.append("fleet K=%s: %s = %r is not a positive finite number" % (row["actors"], key,
                                                                                         row.get(key)))
        if positive(row.get("ratio")) and abs(row["ratio"] - row["transitions_per_s_per_learner"] /
                                              row["inproc_transitions_per_s"]) > 1e-9 * row["ratio"]:
            problems.append("fleet K=%s: ratio is not distributed / in process" % row["actors"])
    return problems


if __name__ == "__main__":
    sys.exit(main())
