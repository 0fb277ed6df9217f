"""Smoke test of chorus-bench's distributed cases (transport, latency, replay) with tiny sizes: the run
exits 0 and its JSON holds the documented keys with positive, finite values. No timing checks."""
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
    args = parser.parse_args()
    os.makedirs(args.work, exist_ok=True)
    out = os.path.join(args.work, "bench.json")
    problems = []

    # Bad flags: exit 2, naming the value.
    for flags, named in ((["--cases", "transport,warp"], "warp"),
                         (["--transport-learners", "1,x"], "x"),
                         (["--transport-batches", "0"], "0")):
        run = subprocess.run([args.bench] + flags, capture_output=True, text=True, timeout=60)
        if run.returncode != 2 or named not in run.stderr:
            problems.append("%s: exit %d (expected 2), stderr %r" % (flags, run.returncode, run.stderr[-300:]))

    argv = [args.bench, "--cases", "transport,latency,replay", "--steps", "100000", "--transport-learners", "1,2",
            "--transport-batches", "16",
            "--warmup", "0.5", "--seconds", "1", "--latency-samples", "40", "--latency-interval-ms", "5",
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
        for row, learners in zip(rows, (1, 2)):
            if row.get("learners") != learners or row.get("batch") != 16:
                problems.append("transport row %r: wrong learners/batch" % row)
            for key in ("transitions_per_s_per_learner", "inproc_transitions_per_s", "ratio",
                        "actor_cpu_ns_per_transition"):
                if not positive(row.get(key)):
                    problems.append("transport N=%d: %s = %r is not a positive finite number" %
                                    (learners, key, row.get(key)))
    for key in ("replay_file_steps_per_s", "replay_memory_steps_per_s", "replay_bytes_per_step"):
        if not positive(result.get(key)):
            problems.append("replay: %s = %r is not a positive finite number" % (key, result.get(key)))
    if result.get("replay_same_theta") is not True:
        problems.append("replay: learning from the file and from memory ended with different theta")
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

    for p in problems:
        print("FAIL: " + p)
    if not problems:
        print("PASS: chorus-bench transport + latency JSON")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
