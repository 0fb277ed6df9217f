#!/usr/bin/python3
"""Smoke and bad-input tests of chorus-experiment, tools/plot-curves, tools/curves-table, tools/policy-overlap,
tools/plot-stream and tools/plot-tradeoff."""
import csv
import json
import math
import os
import random
import shutil
import unittest

import cli_support

ARGS = None


def run(*cmd, expect=None):
    return cli_support.run(*cmd, expect=expect, timeout=240)


class ExperimentCli(unittest.TestCase):
    def setUp(self):
        self.exe = os.path.join(ARGS.bin, "chorus-experiment")
        self.work = os.path.join(ARGS.work, self.id().split(".")[-1])
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)

    def experiment(self, out, *extra, expect=0):
        return run(self.exe, "--steps", 2000, "--trials", 2, "--eval-every", 500, "--seed", 7, "--out", out, *extra,
                   expect=expect)

    def test_outputs_have_the_documented_format(self):
        out = os.path.join(self.work, "run")
        proc = self.experiment(out)
        self.assertIn("steps", proc.stderr)  # the progress line
        with open(os.path.join(out, "curves.csv"), newline="") as handle:
            rows = list(csv.reader(handle))
        self.assertEqual(rows[0], ["method", "trial", "step", "task", "metric", "value"])
        body = rows[1:]
        # 3 methods x 2 trials x (2000/500 + 1 evaluations) x 4 tasks
        self.assertEqual(len(body), 3 * 2 * 5 * 4)
        self.assertEqual({r[0] for r in body}, {"switching", "fixed", "onpolicy"})
        self.assertEqual({r[3] for r in body}, {"goal0", "goal1", "goal2", "goal3"})
        self.assertEqual({r[4] for r in body}, {"exact_goal_rate"})
        self.assertEqual(sorted({int(r[2]) for r in body}), [0, 500, 1000, 1500, 2000])
        with open(os.path.join(out, "summary.json")) as handle:
            summary = json.load(handle)
        self.assertEqual(summary["config"]["steps"], 2000)
        self.assertEqual(summary["config"]["alpha"], 0.01)
        self.assertEqual(len(summary["results"]), 3 * 5 * 4)
        first = [r for r in summary["results"] if r["method"] == "fixed" and r["task"] == "goal2" and r["step"] == 2000][0]
        values = [float(r[5]) for r in body if r[0] == "fixed" and r[3] == "goal2" and r[2] == "2000"]
        self.assertAlmostEqual(first["mean"], sum(values) / len(values), places=9)
        self.assertEqual(first["trials"], 2)
        with open(os.path.join(out, "final_params.json")) as handle:
            params = json.load(handle)
        self.assertEqual(len(params["switching"]["1"][0]["theta"]), 96)

    def test_stream_csv_holds_every_step_of_the_named_trials(self):
        out = os.path.join(self.work, "stream")
        proc = self.experiment(out, "--methods", "switching,onpolicy", "--stream-csv", "1", "--switch-every", 300)
        self.assertIn("stream_METHOD_trialK.csv for trials 1", proc.stderr)
        self.assertEqual(sorted(f for f in os.listdir(out) if f.startswith("stream_")),
                         ["stream_onpolicy_trial1.csv", "stream_switching_trial1.csv"])
        with open(os.path.join(out, "stream_switching_trial1.csv"), newline="") as handle:
            rows = list(csv.reader(handle))
        self.assertEqual(rows[0], ["step", "followed", "obs0", "action0", "behavior_prob", "reward_goal0",
                                   "reward_goal1", "reward_goal2", "reward_goal3"])
        body = rows[1:]
        self.assertEqual([int(r[0]) for r in body], list(range(2000)))
        # the switching behavior follows goal0, goal1, ... for 300 steps each
        self.assertEqual([r[1] for r in body[::300]], ["goal0", "goal1", "goal2", "goal3", "goal0", "goal1", "goal2"])
        for r in body:
            self.assertTrue(0 < float(r[4]) <= 1, r)  # a softmax's probability of the action taken
            self.assertIn(int(r[3]), range(4))
        # the reward columns are the stream's: every goal reached shows as a 1 in its task's column
        self.assertGreater(sum(float(r[5]) + float(r[6]) + float(r[7]) + float(r[8]) for r in body), 0)
        # tools/plot-stream: a row per window (2000 steps, 300 each: 7 windows), a picture, bad input
        tool = os.path.join(ARGS.source, "tools", "plot-stream")
        stream = os.path.join(out, "stream_switching_trial1.csv")
        table = run(tool, stream, "--table", expect=0).stdout.splitlines()
        self.assertEqual(table[0].split(" | ")[:3], ["| first step", "steps", "followed"])
        self.assertEqual([line.split(" | ")[1:3] for line in table[2:]],
                         [["300", "goal0"], ["300", "goal1"], ["300", "goal2"], ["300", "goal3"], ["300", "goal0"],
                          ["300", "goal1"], ["200", "goal2"]])
        window = [r for r in body if 300 <= int(r[0]) < 600]
        self.assertIn("%.4f" % (sum(float(r[6]) for r in window) / 300), table[3].split(" | ")[4])
        self.assertEqual(len(run(tool, stream, "--table", "--from", 600, "--to", 900, expect=0).stdout.splitlines()), 3)
        png = os.path.join(self.work, "stream.png")
        run(tool, stream, png, "--from", 0, "--to", 1200, expect=0)
        with open(png, "rb") as handle:
            self.assertEqual(handle.read(8), b"\x89PNG\r\n\x1a\n")
        self.assertIn("give a PNG", run(tool, stream, expect=2).stderr)
        self.assertIn("expected 0 <= from < to", run(tool, stream, "--table", "--from", 900, "--to", 600, expect=2).stderr)
        self.assertIn("expected step,followed", run(tool, os.path.join(out, "curves.csv"), "--table", expect=2).stderr)
        # trial 0 is not written, and the trial's curves are the same as without the stream
        plain = os.path.join(self.work, "plain")
        self.experiment(plain, "--methods", "switching,onpolicy", "--switch-every", 300)
        read = lambda d: open(os.path.join(d, "curves.csv")).read()
        self.assertEqual(read(out), read(plain))

    def test_same_seed_same_numbers_whatever_the_threads(self):
        a, b = os.path.join(self.work, "a"), os.path.join(self.work, "b")
        self.experiment(a)
        self.experiment(b, "--jobs", 2)
        read = lambda d: sorted(open(os.path.join(d, "curves.csv")).read().splitlines())
        self.assertEqual(read(a), read(b))
        c = os.path.join(self.work, "c")
        run(self.exe, "--steps", 2000, "--trials", 2, "--eval-every", 500, "--seed", 8, "--out", c, expect=0)
        self.assertNotEqual(read(a), read(c))

    def test_bad_input_exits_2_with_a_clear_message(self):
        out = os.path.join(self.work, "bad")
        cases = [
            (["--no-such-flag"], "no-such-flag"),
            (["--gamma", "1.5"], "1.5"),
            (["--alpha", "-3"], "alpha"),
            (["--methods", "switching,bogus"], "bogus"),
            (["--steps", "0"], "steps"),
            (["--step", "sideways"], "sideways"),
            (["--baseline", "median"], "median"),
            (["--env", "moon"], "moon"),
            (["--maze", os.path.join(self.work, "missing.maze")], "missing.maze"),
            (["--lag-weight", "1.5"], "--lag-weight 1.5 is out of range [0, 1]"),
            (["--lag-signal", "mood"], "expected reward or policy"),
            (["--behavior-widen", "0.5"], "--behavior-widen 0.5 is out of range [1, 10]"),
            (["--behavior-widen", "11"], "--behavior-widen 11 is out of range [1, 10]"),
            (["--behavior-widen-from", "-5"], "--behavior-widen-from"),
            (["--behavior-sigma-floor", "0.6"], "--behavior-sigma-floor 0.6 is out of range [0, 0.5]"),
            (["--behavior-sigma-floor", "-0.1"], "--behavior-sigma-floor -0.1 is out of range [0, 0.5]"),
            (["--behavior-explore-share", "0", "--behavior-sigma-floor", "0.05"],
             "--behavior-explore-share 0 is out of range (0, 1]"),
            (["--behavior-explore-share", "1.5", "--behavior-sigma-floor", "0.05"],
             "--behavior-explore-share 1.5 is out of range (0, 1]"),
            (["--behavior-explore-share", "0.1"], "--behavior-explore-share 0.1 needs a widened behavior to mix in"),
            (["--methods", "onpolicy-wide"], "onpolicy-widened"),
            (["--stream-csv", "2"], "--stream-csv '2' is not a trial index (expected 0 to 1)"),
            (["--stream-csv", "0,01"], "--stream-csv '01' is not a trial index"),
            (["--stream-csv", "-1"], "--stream-csv '-1' is not a trial index"),
        ]
        for extra, needle in cases:
            with self.subTest(extra=extra):
                proc = self.experiment(out, *extra, expect=2)
                self.assertIn(needle, proc.stderr)
        broken = os.path.join(self.work, "broken.maze")
        with open(os.path.join(ARGS.source, "deploy", "envs", "kimura24.maze")) as handle:
            lines = handle.read().splitlines()
        lines[3] = lines[3] + "  "  # trailing spaces are fine ...
        lines[5] = lines[5][:-2]    # ... a short line is not
        with open(broken, "w") as handle:
            handle.write("\n".join(lines) + "\n")
        proc = self.experiment(out, "--maze", broken, expect=2)
        self.assertIn(f"{broken}:6:", proc.stderr)
        blocker = os.path.join(self.work, "file")
        open(blocker, "w").close()
        proc = self.experiment(os.path.join(blocker, "sub"), expect=2)
        self.assertIn("cannot create the output directory", proc.stderr)

    def test_dump_config_prints_json(self):
        proc = run(self.exe, "--dump-config", "--truncate", "2", "--baseline", "average", expect=0)
        config = json.loads(proc.stdout)
        self.assertEqual(config["truncate"], 2)
        self.assertEqual(config["baseline"], "average")
        self.assertIn("truncate=2", config["variant"])
        proc = run(self.exe, "--dump-config", "--lag-weight", "0.8", "--lag-signal", "policy", expect=0)
        config = json.loads(proc.stdout)
        self.assertEqual((config["lag_weight"], config["lag_signal"]), (0.8, "policy"))
        config = json.loads(run(self.exe, "--dump-config", "--behavior-widen", "2.5", "--behavior-widen-from", "20000",
                                "--behavior-sigma-floor", "0.05", "--behavior-explore-share", "0.1", expect=0).stdout)
        self.assertEqual((config["behavior_widen"], config["behavior_widen_from"], config["behavior_sigma_floor"],
                          config["behavior_explore_share"]), (2.5, 20000, 0.05, 0.1))

    def test_plot_and_table_tools(self):
        out = os.path.join(self.work, "run")
        self.experiment(out)
        png = os.path.join(self.work, "curves.png")
        run(os.path.join(ARGS.source, "tools", "plot-curves"), os.path.join(out, "curves.csv"), png, expect=0)
        with open(png, "rb") as handle:
            plain = handle.read()
        self.assertEqual(plain[:8], b"\x89PNG\r\n\x1a\n")
        run(os.path.join(ARGS.source, "tools", "plot-curves"), os.path.join(out, "curves.csv"), png, "--trials",
            expect=0)
        with open(png, "rb") as handle:
            with_trials = handle.read()
        self.assertEqual(with_trials[:8], b"\x89PNG\r\n\x1a\n")
        self.assertNotEqual(with_trials, plain)  # each trial's own line is drawn
        bad = os.path.join(self.work, "bad.csv")
        with open(bad, "w") as handle:
            handle.write("a,b\n1,2\n")
        proc = run(os.path.join(ARGS.source, "tools", "plot-curves"), bad, png, expect=2)
        self.assertIn("header", proc.stderr)
        table = run(os.path.join(ARGS.source, "tools", "curves-table"), os.path.join(out, "summary.json"),
                    "--steps", "500,2000", expect=0).stdout
        self.assertIn("| switching | 2000 |", table)
        self.assertIn("(best ", table)  # the maze knows its optimal goal rates

    def test_plot_tradeoff_points_are_the_summaries_means(self):
        runs = {}
        for alpha in ("0.01", "0.03"):
            runs[alpha] = os.path.join(self.work, "alpha" + alpha)
            self.experiment(runs[alpha], "--alpha", alpha)
        tool = os.path.join(ARGS.source, "tools", "plot-tradeoff")
        series = "switching=%s:switching,%s:switching" % (runs["0.01"], runs["0.03"])
        table = run(tool, "--table", "--annotate", "alpha", "--steps", "500,2000", "--task", "goal1", "--series",
                    series, expect=0).stdout
        rows = [line for line in table.splitlines() if line.startswith("| switching |")]
        self.assertEqual(len(rows), 2)
        for row, alpha in zip(rows, ("0.01", "0.03")):
            with open(os.path.join(runs[alpha], "summary.json")) as handle:
                results = json.load(handle)["results"]
            want = [r for r in results if r["method"] == "switching" and r["task"] == "goal1"]
            for step in (500, 2000):
                r = [x for x in want if x["step"] == step][0]
                self.assertIn("%.4f ± %.4f" % (r["mean"], r["std"] / math.sqrt(r["trials"])), row)
            self.assertIn("alpha " + alpha, row)
        png = os.path.join(self.work, "tradeoff.png")
        run(tool, png, "--steps", "500,2000", "--series", series, "--series", "on=%s:onpolicy" % runs["0.01"],
            expect=0)
        with open(png, "rb") as handle:
            self.assertEqual(handle.read(8), b"\x89PNG\r\n\x1a\n")
        bad = [
            (["--table", "--steps", "2000,500", "--series", series], "--steps '2000,500' is not A,B"),
            (["--table", "--series", "nolabel"], "--series 'nolabel' is not LABEL=DIR"),
            (["--table", "--series", "s=" + runs["0.01"]], "name one as"),  # three methods in one run
            (["--table", "--steps", "500,2000", "--task", "goal9", "--series", series], "--task 'goal9'"),
            (["--table", "--steps", "500,2000", "--annotate", "beta", "--series", series], "no learner setting 'beta'"),
            (["--table", "--steps", "500,3000", "--series", series], "at step 3000"),
            (["--table", "--series", "s=/nonexistent"], "cannot read /nonexistent/summary.json"),
            (["--series", series], "give a PNG to write, --table, or both"),
        ]
        for args, needle in bad:
            proc = run(tool, *args, expect=2)
            self.assertIn(needle, proc.stderr, args)

    def test_crawler_experiment_and_rollouts(self):
        if not ARGS.with_crawler:
            self.skipTest("built without the Bullet crawler")
        out = os.path.join(self.work, "crawler")
        run(self.exe, "--env", "crawler", "--features", "grid", "--steps", 300, "--trials", 2, "--eval-every", 150,
            "--eval-steps", 20, "--record-steps", 30, "--out", out, expect=0)
        with open(os.path.join(out, "curves.csv"), newline="") as handle:
            body = list(csv.reader(handle))[1:]
        self.assertEqual({r[3] for r in body}, {"forward", "backward"})
        self.assertEqual({r[4] for r in body}, {"avg_reward"})
        self.assertEqual(len(body), 3 * 2 * 3 * 2)
        with open(os.path.join(out, "summary.json")) as handle:
            summary = json.load(handle)
        self.assertEqual(summary["config"]["alpha"], 0.02)  # the paper's crawler default
        self.assertEqual(len(summary["final_rollouts"]), 3 * 2 * 2)
        poses = os.path.join(out, "poses_switching_trial0_forward.csv")
        self.assertGreater(os.path.getsize(poses), 1000)
        png = os.path.join(self.work, "film.png")
        run(os.path.join(ARGS.source, "tools", "render-crawler"), poses, "-o", png, expect=0)
        with open(png, "rb") as handle:
            self.assertEqual(handle.read(8), b"\x89PNG\r\n\x1a\n")
        overlap = run(os.path.join(ARGS.source, "tools", "policy-overlap"), os.path.join(out, "final_params.json"),
                      expect=0).stdout
        rows = [line.split("|") for line in overlap.splitlines()[2:]]
        self.assertEqual(len(rows), 3 * 2)  # every method's two trials
        for row in rows:
            self.assertTrue(0.0 <= float(row[5]) <= 1.0, row)
        self.assertIn("Usage: policy-overlap", run(os.path.join(ARGS.source, "tools", "policy-overlap"), "--help",
                                                   expect=0).stdout)
        for extra, needle in ((["--env", "crawler", "--features", "fine"], "fine"),
                              (["--env", "maze", "--record-steps", "5"], "record-steps")):
            with self.subTest(extra=extra):
                args = ["--steps", 10, "--trials", 1, "--eval-every", 10, "--eval-steps", 5, "--out", out] + extra
                proc = run(self.exe, *args, expect=2)
                self.assertIn(needle, proc.stderr)


def load_tool(name):
    return cli_support.load_tool(ARGS.source, name)


class PolicyOverlap(unittest.TestCase):
    def test_closed_form_overlap_equals_a_numeric_integral(self):
        tool = load_tool("policy-overlap")
        rng = random.Random(3)
        for _ in range(60):
            m1, m2 = rng.random(), rng.random()
            s1 = 10 ** rng.uniform(-2.5, 0)
            s2 = s1 if rng.random() < 0.2 else 10 ** rng.uniform(-2.5, 0)
            lo, hi = min(m1 - 12 * s1, m2 - 12 * s2), max(m1 + 12 * s1, m2 + 12 * s2)
            n = 40000
            h = (hi - lo) / n
            density = lambda x, m, s: math.exp(-0.5 * ((x - m) / s) ** 2) / (s * math.sqrt(2 * math.pi))
            numeric = sum(min(density(lo + (k + 0.5) * h, m1, s1), density(lo + (k + 0.5) * h, m2, s2))
                          for k in range(n)) * h
            self.assertAlmostEqual(tool.gaussian_overlap(m1, s1, m2, s2), numeric, delta=1e-4,
                                   msg=f"{m1} {s1} {m2} {s2}")
        self.assertAlmostEqual(tool.gaussian_overlap(0.3, 0.1, 0.3, 0.1), 1.0, places=12)
        self.assertLess(tool.gaussian_overlap(0.1, 0.01, 0.9, 0.01), 1e-12)  # the negative control

    def test_identical_policies_overlap_fully_and_bad_input_exits_2(self):
        work = os.path.join(ARGS.work, "policy_overlap")
        os.makedirs(work, exist_ok=True)
        theta = [0.0] * 258
        theta[5], theta[128 + 5], theta[256], theta[257] = 1.0, -1.0, -2.0, -3.0
        path = os.path.join(work, "final_params.json")
        with open(path, "w") as handle:
            json.dump({"chorus_version": "x", "onpolicy": {"0": [{"task": 0, "theta": theta},
                                                                 {"task": 1, "theta": theta}]}}, handle)
        table = run(os.path.join(ARGS.source, "tools", "policy-overlap"), path, expect=0).stdout
        self.assertIn("| onpolicy | 0 | 0.119 / 0.047 | 0.119 / 0.047 | 1.0000 | 1 |", table)
        tool = os.path.join(ARGS.source, "tools", "policy-overlap")
        same = run(tool, path, "--widen", "1", expect=0).stdout
        self.assertIn("| 1.0000 | 1 | 1.0000 / 1.0000 | 1.0000 / 1.0000 |", same)
        # widened by 2 in both dimensions: ∫ min(N(0, 1), N(0, 2²)) = 0.6773 per dimension, squared
        wide = run(tool, path, "--widen", "2", expect=0).stdout
        self.assertIn("| 1.0000 | 1 | 0.4588 / 0.4588 | 0.4588 / 0.4588 |", wide)
        for bad in ("0.5", "many"):
            self.assertIn("[1, 10]", run(tool, path, "--widen", bad, expect=2).stderr)
        # a floor of 0.1 raises σ1 = 0.047 only (σ0 = 0.119 is above it): the own-window weight is
        # ∫ min(N(0, s1²), N(0, s2²)) for the second dimension, whose densities cross at ±x0
        s1, s2 = 1 / (1 + math.exp(3.0)), 0.1
        x0 = math.sqrt(2 * math.log(s2 / s1) * s1 ** 2 * s2 ** 2 / (s2 ** 2 - s1 ** 2))
        expected = math.erf(x0 / (s2 * math.sqrt(2))) + 1 - math.erf(x0 / (s1 * math.sqrt(2)))
        floored = run(tool, path, "--floor", "0.1", expect=0).stdout
        self.assertIn(f"| 1.0000 | 1 | {expected:.4f} / {expected:.4f} | {expected:.4f} / {expected:.4f} |", floored)
        self.assertNotIn("| 1.0000 / 1.0000 |", floored)  # the negative control: the floor moved the weight
        both = run(tool, path, "--widen", "2", "--floor", "0.5", expect=0).stdout  # the floor above 2 σ wins
        self.assertNotIn(wide.splitlines()[2], both)
        for bad in (["--floor", "0.6"], ["--floor", "x"]):
            self.assertIn("[0, 0.5]", run(tool, path, *bad, expect=2).stderr)
        for bad in (["--widen"], ["--floor", "0.1", "--floor", "0.2"], ["--spread", "1"]):
            self.assertIn("usage: policy-overlap", run(tool, path, *bad, expect=2).stderr)
        with open(path, "w") as handle:  # broad features: 14 parameters
            json.dump({"onpolicy": {"0": [{"task": 0, "theta": [0.0] * 14}, {"task": 1, "theta": [0.0] * 14}]}}, handle)
        proc = run(os.path.join(ARGS.source, "tools", "policy-overlap"), path, expect=2)
        self.assertIn("14 parameters", proc.stderr)


if __name__ == "__main__":
    ARGS, argv = cli_support.parse_test_args("--bin", "--source", "--work", switches=["--with-crawler"])
    unittest.main(argv=argv, verbosity=2)
