#!/usr/bin/python3
"""tools/compare-runs: pooled means, stratified bootstrap intervals and verdicts held to hand
computations on written curves.csv files, the intervals' coverage, and bad input (exit 2), also
of tools/crawler-seeds, which runs the learners it compares."""
import csv
import json
import os
import random
import shutil
import unittest

from cli_support import load_tool, parse_test_args, run

ARGS = None


def write_run(directory, values, method="switching", metric="avg_reward", steps=(20000, 40000)):
    """A chorus-experiment-like directory whose curves.csv has `values[task]` (one per trial) at each step."""
    os.makedirs(directory, exist_ok=True)
    with open(os.path.join(directory, "curves.csv"), "w", newline="") as handle:
        out = csv.writer(handle)
        out.writerow(["method", "trial", "step", "task", "metric", "value"])
        for step in steps:
            for task, trial_values in values.items():
                for trial, value in enumerate(trial_values):
                    out.writerow([method, trial, step, task, metric, value])
    return directory


def values_at(directory, step):
    """The values of a run's curves.csv at `step` (a string, as in the file)."""
    with open(os.path.join(directory, "curves.csv"), newline="") as handle:
        return [float(r["value"]) for r in csv.DictReader(handle) if r["step"] == step]


class CompareRuns(unittest.TestCase):
    def setUp(self):
        self.tool = os.path.join(ARGS.source, "tools", "compare-runs")
        self.work = os.path.join(ARGS.work, self.id().split(".")[-1])
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)

    def path(self, name):
        return os.path.join(self.work, name)

    def rows(self, *learners, extra=()):
        cmd = [self.tool, "--json", *extra]
        for learner in learners:
            cmd += ["--learner", learner]
        return json.loads(run(*cmd, expect=0).stdout)["rows"]

    def test_means_ratios_and_verdicts_match_hand_computation(self):
        rng = random.Random(5)
        ref = [write_run(self.path(f"ref{s}"), {"fwd": [0.5 + rng.gauss(0, 0.01) for _ in range(10)]}) for s in (1, 2)]
        high = [write_run(self.path(f"high{s}"), {"fwd": [1.0 + rng.gauss(0, 0.01) for _ in range(10)]}) for s in (1, 2)]
        low = [write_run(self.path(f"low{s}"), {"fwd": [0.4 + rng.gauss(0, 0.01) for _ in range(10)]}) for s in (1, 2)]
        rows = self.rows("ref=" + ",".join(ref), "high=" + ",".join(high), "low=" + ",".join(low),
                         "same=" + ",".join(ref))
        by = {(r["learner"], r["step"]): r for r in rows}
        self.assertEqual(len(rows), 6)  # three learners against the reference, two steps each
        values = lambda dirs: [v for d in dirs for v in values_at(d, "20000")]
        for label, dirs, verdict in (("high", high, "ahead"), ("low", low, "behind"), ("same", ref, "level")):
            r = by[(label, 20000)]
            mine, theirs = values(dirs), values(ref)
            self.assertAlmostEqual(r["mean"], sum(mine) / len(mine), places=12)
            self.assertAlmostEqual(r["reference_mean"], sum(theirs) / len(theirs), places=12)
            self.assertAlmostEqual(r["ratio"], r["mean"] / r["reference_mean"], places=12)
            self.assertEqual((r["trials"], r["reference_trials"]), (20, 20))
            self.assertEqual(r["verdict"], verdict)
            self.assertLessEqual(r["mean_interval"][0], r["mean"])
            self.assertGreaterEqual(r["mean_interval"][1], r["mean"])
            self.assertTrue(min(mine) <= r["mean_interval"][0] and r["mean_interval"][1] <= max(mine))
        self.assertEqual(by[("high", 20000)]["reference_interval"], by[("low", 20000)]["reference_interval"])
        self.assertLess(by[("same", 20000)]["difference_interval"][0], 0)  # the negative control holds 0
        self.assertGreater(by[("same", 20000)]["difference_interval"][1], 0)
        subject = self.rows("ref=" + ",".join(ref), "high=" + ",".join(high), "low=" + ",".join(low),
                            extra=["--subject", "high"])
        self.assertEqual([(r["learner"], r["reference"]) for r in subject if r["step"] == 20000],
                         [("high", "ref"), ("high", "low")])
        self.assertEqual([r["verdict"] for r in subject], ["ahead"] * 4)
        same = next(r for r in subject if r["reference"] == "ref" and r["step"] == 20000)
        self.assertEqual(same["mean_interval"], by[("high", 20000)]["mean_interval"])  # same seed, same draws
        png = self.path("compare.png")
        run(self.tool, "--learner", "ref=" + ",".join(ref), "--learner", "high=" + ",".join(high), "--png", png,
            expect=0)
        with open(png, "rb") as handle:
            self.assertEqual(handle.read(8), b"\x89PNG\r\n\x1a\n")
        table = run(self.tool, "--learner", "ref=" + ",".join(ref), "--learner", "high=" + ",".join(high), expect=0).stdout
        self.assertIn("| high | ref | fwd | 20000 |", table)
        self.assertIn("| ahead |", table)

    def test_each_run_is_a_stratum_of_the_bootstrap(self):
        # Runs constant within: every stratified resample has the same pooled mean, 5, so the
        # interval is [5, 5]; resampling the 4 trials as one pool would spread it over [0, 10].
        a = write_run(self.path("a"), {"t": [0.0, 0.0]})
        b = write_run(self.path("b"), {"t": [10.0, 10.0]})
        ref = write_run(self.path("ref"), {"t": [1.0, 2.0, 3.0]})
        (row,) = self.rows("ref=" + ref, "ab=" + a + "," + b, extra=["--steps", "20000"])
        self.assertEqual(row["mean"], 5.0)
        self.assertEqual(row["mean_interval"], [5.0, 5.0])
        self.assertEqual(row["verdict"], "ahead")

    def test_intervals_cover_the_true_mean_at_their_level(self):
        tool = load_tool(ARGS.source, "compare-runs")
        rng = random.Random(11)
        covered, repeats = 0, 300
        for _ in range(repeats):
            strata = [[rng.gauss(2.0, 1.0) for _ in range(10)] for _ in range(3)]
            low, high = tool.interval(tool.resampled_means(strata, rng, 400))
            covered += low <= 2.0 <= high
        # The percentile bootstrap of 30 normal values covers a little below 95 %; binomial
        # spread of 300 repeats is about ±1.3 %, so [0.88, 0.99] fails a 80 % or a 100 % interval.
        self.assertGreaterEqual(covered / repeats, 0.88)
        self.assertLessEqual(covered / repeats, 0.99)

    def test_method_selection_and_bad_input_exit_2(self):
        two = self.path("two")
        write_run(two, {"t": [1.0, 2.0]}, method="switching")
        with open(os.path.join(two, "curves.csv"), "a", newline="") as handle:
            csv.writer(handle).writerows([["onpolicy", 0, 20000, "t", "avg_reward", 0.5],
                                          ["onpolicy", 1, 20000, "t", "avg_reward", 0.7],
                                          ["onpolicy", 0, 40000, "t", "avg_reward", 0.5],
                                          ["onpolicy", 1, 40000, "t", "avg_reward", 0.7]])
        (row, _) = self.rows(f"on={two}:onpolicy", f"sw={two}:switching")
        self.assertAlmostEqual(row["mean"], 1.5)
        self.assertAlmostEqual(row["reference_mean"], 0.6)
        colon = write_run(self.path("run:1"), {"t": [3.0, 5.0]})  # a directory whose name holds ':'
        (row, _) = self.rows(f"on={two}:onpolicy", f"c={colon}")
        self.assertAlmostEqual(row["mean"], 4.0)
        one = write_run(self.path("one"), {"t": [1.0]})
        maze = write_run(self.path("maze"), {"t": [1.0, 2.0]}, metric="goals_per_1000")
        ok = write_run(self.path("ok"), {"t": [1.0, 2.0]})
        other_task = write_run(self.path("other"), {"u": [1.0, 2.0]})
        not_curves = self.path("not_curves.csv")
        with open(not_curves, "w") as handle:
            handle.write("step,value\n20000,1\n")
        bad_value = write_run(self.path("bad_value"), {"t": ["x", 2.0]})
        cases = [
            (["--learner", f"a={two}", "--learner", f"b={ok}"], "pick one with"),
            (["--learner", f"a={two}:fixed", "--learner", f"b={ok}"], "no method 'fixed'"),
            (["--learner", f"a={self.path('missing')}", "--learner", f"b={ok}"], "No such file"),
            (["--learner", f"a={one}", "--learner", f"b={ok}"], "expected >= 2"),
            (["--learner", f"a={ok},{maze}", "--learner", f"b={ok}"], "mix metrics"),
            (["--learner", f"a={ok}", "--learner", f"b={maze}"], "mix metrics"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--steps", "30000"], "no evaluation at step 30000"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--steps", "2e4"], "--steps '2e4'"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--against", "c"], "--against 'c'"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--subject", "c"], "--subject 'c'"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--subject", "a", "--against", "b"], "not allowed with"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--resamples", "10"], "--resamples 10"),
            (["--learner", f"a={ok}", "--learner", f"a={ok}"], "given twice"),
            (["--learner", f"a={ok}"], "at least two"),
            (["--learner", f"a={ok}", "--learner", f"b={ok}", "--png", "out.svg"], "--png 'out.svg'"),
            (["--learner", "a", "--learner", f"b={ok}"], "is not LABEL=RUN"),
            (["--learner", f"a={ok},", "--learner", f"b={ok}"], "is not LABEL=RUN"),
            (["--learner", f"a={ok}", "--learner", f"b={other_task}"], "no task 't'"),
            (["--learner", f"a={not_curves}", "--learner", f"b={ok}"], "has no column method, trial, task, metric"),
            (["--learner", f"a={bad_value}", "--learner", f"b={ok}"], "is not a number"),
            ([], "--learner"),
        ]
        for flags, needle in cases:
            with self.subTest(flags=flags):
                self.assertIn(needle, run(self.tool, *flags, expect=2).stderr)


    def test_crawler_seeds_refuses_bad_flags(self):
        script = os.path.join(ARGS.source, "tools", "crawler-seeds")
        for flags, needle in ((["--seeds", "1,x"], "--seeds '1,x'"), (["--bogus"], "unknown flag '--bogus'"),
                              (["--seeds"], "--seeds needs a list"), (["--against", "x"], "unknown flag '--against'")):
            with self.subTest(flags=flags):
                self.assertIn(needle, run(script, self.path("out"), *flags, expect=2).stderr)
        self.assertFalse(os.path.exists(self.path("out")))  # refused before any run


if __name__ == "__main__":
    ARGS, argv = parse_test_args("--source", "--work")
    unittest.main(argv=argv, verbosity=2)
