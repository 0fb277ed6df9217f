"""chorus-fleet-sim (docs/fleet.md): bad input exits 2 naming the value; a small run prints a T90
row per fleet size whose steps per actor are its total steps / K; --mixed says so.

Run as: test_fleet_sim_cli.py --bin DIR"""
import argparse
import os
import re
import subprocess
import sys


def run(binary, args, timeout=120):
    return subprocess.run([binary] + args, capture_output=True, text=True, timeout=timeout)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bin", required=True)
    binary = os.path.join(parser.parse_args().bin, "chorus-fleet-sim")
    failures = []
    for args, expected in [(["--actors", "0"], "--actors '0'"), (["--actors", "1,x"], "--actors 'x'"),
                           (["--batch", "0"], "--batch"), (["--trials", "0"], "--trials"),
                           (["--preset", "nope"], "unknown preset 'nope'")]:
        done = run(binary, args)
        if done.returncode != 2 or expected not in done.stderr:
            failures.append("%s: exit %d, stderr %r (expected exit 2 naming %r)" % (args, done.returncode, done.stderr, expected))
    if run(binary, ["--version"]).returncode != 0:
        failures.append("--version did not exit 0")
    for mixed in ([], ["--mixed"]):
        done = run(binary, ["--preset", "recommended", "--actors", "1,3", "--steps", "20000", "--trials", "2"] + mixed)
        if done.returncode != 0:
            failures.append("run %s exited %d: %s" % (mixed, done.returncode, done.stderr))
            continue
        header = done.stdout.splitlines()[0]
        if ("mixed (one trace set)" in header) != bool(mixed):
            failures.append("header %r for %s" % (header, mixed))
        rows = {int(line.split()[0]): line.split(None, 1)[1] for line in done.stdout.splitlines() if re.match(r"\d+ ", line)}
        if sorted(rows) != [1, 3]:
            failures.append("rows for K = %s, expected 1 and 3:\n%s" % (sorted(rows), done.stdout))
            continue
        reached = 0
        for k, cells in rows.items():
            found = re.findall(r"(\d+) / (\d+)|never", cells)
            if len(found) != 4:
                failures.append("K %d: %r has not 4 cells" % (k, cells))
            for total, per_actor in found:
                if total:
                    reached += 1
                    if int(per_actor) != int(total) // k:
                        failures.append("K %d: %s / %s is not total / K" % (k, total, per_actor))
        if reached == 0:
            failures.append("no task reached 90 %% of its optimum:\n" + done.stdout)
        print(done.stdout)
    for f in failures:
        print("FAIL " + f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
