"""Process helpers of the chorus integration tests: start real processes, wait on their logs
and exits with deadlines (never fixed sleeps), and always reap them."""
import json
import os
import re
import signal
import subprocess
import sys
import time


class TestFailure(Exception):
    """A checked expectation did not hold."""


class Skip(Exception):
    """The test cannot run here (a missing tool): main() exits 77, which ctest shows as skipped."""


def check(condition, message):
    """Raises TestFailure(message) unless condition holds."""
    if not condition:
        raise TestFailure(message)


class Process:
    """One child process whose stdout+stderr go to WORK/NAME.log."""

    def __init__(self, work, name, argv):
        self.name = name
        self.argv = argv
        self.log_path = os.path.join(work, name + ".log")
        self.log = open(self.log_path, "wb")
        self.popen = subprocess.Popen(argv, stdout=self.log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)
        self.code = None

    def text(self):
        """Everything the process printed so far."""
        with open(self.log_path, "r", errors="replace") as f:
            return f.read()

    def poll(self):
        """Exit code, or None while running."""
        if self.code is None:
            self.code = self.popen.poll()
        return self.code

    def signal(self, sig):
        """Sends `sig` if the process still runs."""
        if self.poll() is None:
            self.popen.send_signal(sig)

    def wait(self, timeout):
        """Waits for the exit; TestFailure (after killing it) when it takes longer than timeout s."""
        try:
            self.code = self.popen.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            self.popen.wait()
            raise TestFailure("%s did not exit within %.0f s; log tail:\n%s" % (self.name, timeout, self.text()[-3000:]))
        self.log.close()
        return self.code


class Harness:
    """Owns the processes of one test: starts them, and kills and reaps every one at exit."""

    def __init__(self, bin_dir, work, domain):
        self.bin_dir = bin_dir
        self.work = work
        self.domain = domain
        self.processes = []
        os.makedirs(work, exist_ok=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        for p in self.processes:
            if p.poll() is None:
                p.signal(signal.SIGCONT)
                p.popen.kill()
            p.popen.wait()
        return False

    def start(self, name, executable, *args, dds=True):
        """Starts bin/EXECUTABLE ARGS (plus --domain when dds) as process NAME."""
        argv = [os.path.join(self.bin_dir, executable)] + [str(a) for a in args]
        if dds:
            argv += ["--domain", str(self.domain)]
        p = Process(self.work, name, argv)
        self.processes.append(p)
        return p

    def out(self, name):
        """Output directory WORK/out/NAME."""
        return os.path.join(self.work, "out", name)


def wait_for_log(process, pattern, timeout, what, after=0):
    """Waits until the log of `process` (from character `after` on) matches regex `pattern`;
    returns the last match."""
    deadline = time.monotonic() + timeout
    regex = re.compile(pattern)
    while time.monotonic() < deadline:
        matches = list(regex.finditer(process.text()[after:]))
        if matches:
            return matches[-1]
        if process.poll() is not None:
            matches = list(regex.finditer(process.text()[after:]))
            if matches:
                return matches[-1]
            raise TestFailure("%s exited (%s) before %s; log tail:\n%s" % (process.name, process.code, what,
                                                                         process.text()[-3000:]))
        time.sleep(0.05)
    raise TestFailure("no %s within %.0f s; %s log tail:\n%s" % (what, timeout, process.name, process.text()[-3000:]))


def wait_for_count(process, pattern, count, timeout, what):
    """Waits until the log of `process` matches regex `pattern` at least `count` times; returns the matches."""
    deadline = time.monotonic() + timeout
    regex = re.compile(pattern)
    while True:
        matches = list(regex.finditer(process.text()))
        if len(matches) >= count:
            return matches
        if process.poll() is not None or time.monotonic() >= deadline:
            raise TestFailure("%d of %d %s; %s log tail:\n%s" % (len(matches), count, what, process.name,
                                                               process.text()[-3000:]))
        time.sleep(0.05)


def wait_for_step(actor, step, timeout, who=r"actor"):
    """Waits until the status log of `actor` (or of the process whose log lines say `who`, a
    regex such as r"learner goal0") reports at least `step` steps; returns the step seen."""
    deadline = time.monotonic() + timeout
    regex = re.compile(who + r": step (\d+) ")
    while time.monotonic() < deadline:
        steps = [int(m.group(1)) for m in regex.finditer(actor.text())]
        if steps and steps[-1] >= step:
            return steps[-1]
        if actor.poll() is not None:
            raise TestFailure("%s exited (%s) before step %d; log tail:\n%s" % (actor.name, actor.code, step,
                                                                               actor.text()[-3000:]))
        time.sleep(0.05)
    raise TestFailure("%s did not reach step %d within %.0f s; log tail:\n%s" % (actor.name, step, timeout,
                                                                               actor.text()[-3000:]))


def expect_exit(process, code, timeout):
    """Waits for `process` and checks its exit code."""
    got = process.wait(timeout)
    check(got == code, "%s exited with %s, expected %s; log tail:\n%s" % (process.name, got, code, process.text()[-3000:]))


def load_json(path):
    """Parsed JSON file; TestFailure when missing."""
    check(os.path.isfile(path), "missing output " + path)
    with open(path) as f:
        return json.load(f)


def read_curves(path):
    """Rows of a curves.csv as tuples (method, trial, step, task, metric, value-text)."""
    check(os.path.isfile(path), "missing output " + path)
    with open(path) as f:
        lines = f.read().splitlines()
    check(lines and lines[0] == "method,trial,step,task,metric,value", path + ": bad header")
    return [tuple(line.split(",")) for line in lines[1:]]


def print_log_tails(harness, lines=12):
    """After a failure: the last lines of every process's log (the one that failed is not always the cause)."""
    for p in harness.processes:
        tail = p.text().splitlines()[-lines:]
        print("--- %s (exit %s), last %d lines of %s:" % (p.name, p.code, len(tail), p.log_path))
        print("\n".join(tail))


def main(tests):
    """Runs the test named by argv: TEST --bin DIR --work DIR --domain N."""
    import argparse
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=sorted(tests))
    parser.add_argument("--bin", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--source", default=os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__)))))
    args = parser.parse_args()
    start = time.monotonic()
    try:
        harness = Harness(args.bin, args.work, args.domain)
        with harness:
            harness.source = args.source
            tests[args.test](harness)
    except Skip as e:
        print("SKIP %s: %s" % (args.test, e))
        return 77
    except TestFailure as e:
        print("FAIL %s (%.1f s): %s" % (args.test, time.monotonic() - start, e))
        print_log_tails(harness)
        return 1
    print("PASS %s (%.1f s)" % (args.test, time.monotonic() - start))
    return 0
