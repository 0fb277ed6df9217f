#!/usr/bin/python3
"""Presets through chorus-experiment, chorus-learner and chorus-actor: the preset is recorded with
its resolved settings (the learners' and the actor's behavior spread), flags override it, bad presets and conflicting or out-of-range flags
exit 2 naming the flag and the accepted range; and on a fixed seed the `recommended` preset
is ahead of `paper` on the maze by more than the trial spread allows by chance."""
import json
import math
import os
import shutil
import unittest

from cli_support import parse_test_args, run

ARGS = None


class Presets(unittest.TestCase):
    def setUp(self):
        self.exe = os.path.join(ARGS.bin, "chorus-experiment")
        self.learner = os.path.join(ARGS.bin, "chorus-learner")
        self.work = os.path.join(ARGS.work, self.id().split(".")[-1])
        shutil.rmtree(self.work, ignore_errors=True)
        os.makedirs(self.work)

    def dump(self, *flags, exe=None):
        return json.loads(run(exe or self.exe, "--dump-config", *flags, expect=0).stdout)

    def test_paper_is_the_default_and_recommended_is_recorded_with_its_settings(self):
        default = self.dump()
        self.assertEqual(default["preset"], "paper")
        self.assertEqual(default["learner_settings"]["estimator"], "reinforce")
        self.assertEqual(default["learner_settings"]["step"], "normalized")
        self.assertEqual(default, self.dump("--preset", "paper"))
        rec = self.dump("--preset", "recommended")
        self.assertEqual(rec["preset"], "recommended")
        self.assertEqual(rec["learner_settings"]["estimator"], "critic")
        self.assertNotIn("step", rec["learner_settings"])  # a reinforce-only setting
        self.assertIn("estimator=critic", rec["variant"])
        over = self.dump("--preset", "recommended", "--alpha", "0.5", "--critic-lambda", "0.25")
        self.assertEqual(over["learner_settings"]["alpha"], 0.5)
        self.assertEqual(over["learner_settings"]["critic-lambda"], 0.25)
        self.assertEqual(over["preset"], "recommended")
        expected = self.dump("--preset", "recommended", "--estimator", "expected", "--sigma-alpha-scale", "0.2")
        self.assertEqual(expected["learner_settings"]["estimator"], "expected")
        self.assertEqual(expected["learner_settings"]["sigma-alpha-scale"], 0.2)
        self.assertEqual(expected["learner_settings"]["critic-lambda"], 0.8)  # the preset's: Q's Retrace(λ)
        for unused in ("actor-lambda", "other-policy-scale", "step"):
            self.assertNotIn(unused, expected["learner_settings"])  # settings of the other estimators
        self.assertIn("estimator=expected", expected["variant"])
        self.assertNotIn("actor_lambda", expected["variant"])

    def test_the_crawler_preset_carries_the_actor_behavior_spread(self):
        # recommended's values for the crawler's grid features: the expected-gradient learner and a
        # behavior spread in a tenth of the steps, taken by chorus-experiment and chorus-actor
        # alike; the flags given override each spread value; the maze's spread and the broad
        # features' stay the plain one (there recommended is critic).
        probe = run(self.exe, "--dump-config", "--env", "crawler")
        if probe.returncode != 0 and "unknown environment 'crawler'" in probe.stderr:
            self.skipTest("built without the Bullet crawler")
        actor = os.path.join(ARGS.bin, "chorus-actor")
        spread = lambda config: {k: config[k] for k in config if k.startswith("behavior_") and k != "behavior"}
        plain = {"behavior_widen": 1.0, "behavior_sigma_floor": 0.0, "behavior_explore_share": 1.0,
                 "behavior_widen_from": 0}
        for exe in [self.exe] + ([actor] if os.path.exists(actor) else []):
            with self.subTest(exe=os.path.basename(exe)):
                rec = self.dump("--env", "crawler", "--features", "grid", "--preset", "recommended", exe=exe)
                self.assertEqual(spread(rec), dict(plain, behavior_sigma_floor=0.01, behavior_explore_share=0.1))
                over = self.dump("--env", "crawler", "--features", "grid", "--preset", "recommended",
                                 "--behavior-explore-share", "1", exe=exe)
                self.assertEqual(spread(over), dict(plain, behavior_sigma_floor=0.01))
                self.assertEqual(spread(self.dump("--env", "crawler", "--features", "grid", exe=exe)), plain)
                self.assertEqual(spread(self.dump("--preset", "recommended", exe=exe)), plain)  # the maze
                broad = self.dump("--env", "crawler", "--features", "broad", "--preset", "recommended", exe=exe)
                self.assertEqual(spread(broad), plain)  # the grid's values only
                proc = run(exe, "--dump-config", "--env", "crawler", "--features", "grid", "--preset", "recommended",
                           "--behavior-sigma-floor", "0")
                self.assertEqual(proc.returncode, 2, proc.stderr)
                self.assertIn("needs a widened behavior to mix in", proc.stderr)
                self.assertIn("preset 'recommended' sets --behavior-explore-share 0.1 for crawler/grid", proc.stderr)
        rec = self.dump("--env", "crawler", "--features", "grid", "--preset", "recommended")
        self.assertEqual(rec["learner_settings"]["estimator"], "expected")
        self.assertEqual(rec["learner_settings"]["critic-lambda"], 0.35)
        self.assertEqual(rec["learner_settings"]["sigma-alpha-scale"], 0.05)
        broad = self.dump("--env", "crawler", "--features", "broad", "--preset", "recommended")
        critic = self.dump("--env", "crawler", "--features", "broad", "--preset", "critic")
        self.assertEqual(broad["learner_settings"], dict(critic["learner_settings"], preset="recommended"))
        if os.path.exists(actor):
            self.assertEqual(self.dump("--env", "crawler", "--preset", "recommended", exe=actor)["preset"], "recommended")
            proc = run(actor, "--dump-config", "--preset", "best")
            self.assertEqual(proc.returncode, 2, proc.stderr)
            self.assertIn("unknown preset 'best' (expected one of: paper, recommended, critic)", proc.stderr)

    def test_bad_presets_and_flags_exit_2_naming_the_flag(self):
        cases = [
            (["--preset", "best"], ["unknown preset 'best'", "paper", "recommended"]),
            (["--preset", "recommended", "--step", "plain"], ["--step", "critic"]),
            (["--preset", "recommended", "--baseline", "average"], ["--baseline"]),
            (["--critic-step", "0.3"], ["--critic-step", "reinforce"]),
            (["--preset", "recommended", "--critic-step", "0"], ["--critic-step 0 is out of range (0, 1]"]),
            (["--preset", "recommended", "--critic-step", "1.5"], ["--critic-step 1.5 is out of range (0, 1]"]),
            (["--preset", "recommended", "--critic-lambda", "-0.1"], ["--critic-lambda -0.1 is out of range [0, 1]"]),
            (["--preset", "recommended", "--actor-lambda", "2"], ["--actor-lambda 2 is out of range [0, 1]"]),
            (["--preset", "recommended", "--rate-ratio", "0"], ["--rate-ratio 0 is out of range (0, 1]"]),
            (["--preset", "recommended", "--alpha-decay", "-5"], ["--alpha-decay -5 is out of range [0, inf)"]),
            (["--alpha-decay", "20000"], ["--alpha-decay", "reinforce"]),
            (["--preset", "recommended", "--sigma-alpha-scale", "0"], ["--sigma-alpha-scale 0 is out of range (0, 1]"]),
            (["--preset", "recommended", "--sigma-rms-eps", "-1"], ["--sigma-rms-eps -1 is out of range [0, inf)"]),
            (["--sigma-alpha-scale", "0.5"], ["--sigma-alpha-scale", "reinforce"]),
            (["--preset", "recommended", "--other-step-from", "-5"], ["--other-step-from -5 is out of range [0, inf)"]),
            (["--other-step-from", "20000"], ["--other-step-from", "reinforce"]),
            (["--preset", "recommended", "--sigma-lift-to", "0"], ["--sigma-lift-to 0 is out of range (0, 0.5]"]),
            (["--preset", "recommended", "--sigma-lift-to", "0.6"], ["--sigma-lift-to 0.6 is out of range (0, 0.5]"]),
            (["--preset", "recommended", "--sigma-lift-at", "-1"], ["--sigma-lift-at -1 is out of range [0, inf)"]),
            (["--preset", "recommended", "--sigma-lift-at", "2000.5"], ["--sigma-lift-at 2000.5", "whole stream step"]),
            (["--preset", "recommended", "--alpha", "fast"], ["--alpha", "not a number"]),
            (["--estimator", "sarsa"], ["sarsa", "reinforce, critic or expected"]),
            (["--preset", "recommended", "--estimator", "expected", "--actor-lambda", "0.5"],
             ["--actor-lambda is a setting of --estimator critic,", "uses --estimator expected"]),
            (["--preset", "recommended", "--estimator", "expected", "--other-policy-scale", "0.5"],
             ["--other-policy-scale"]),
            (["--critic-step", "0.3"], ["--critic-step is a setting of --estimator critic or expected"]),
            (["--preset", "recommended", "--actor-rms-moment", "square"], ["--actor-rms-moment", "plain or weighted"]),
            (["--preset", "recommended", "--actor-rms", "0.9", "--truncate", "20", "--actor-rms-moment", "weighted"],
             ["--actor-rms-moment", "(1 - actor-rms) * truncate <= 1"]),
        ]
        for flags, needles in cases:
            for exe in (self.exe, self.learner):
                if not os.path.exists(exe):
                    continue
                extra = ["--task", "goal0"] if exe == self.learner else []
                proc = run(exe, "--dump-config", *extra, *flags)
                with self.subTest(exe=os.path.basename(exe), flags=flags):
                    self.assertEqual(proc.returncode, 2, proc.stderr)
                    for needle in needles:
                        self.assertIn(needle, proc.stderr)

    def test_task_settings_apply_to_their_task_only(self):
        both = self.dump("--preset", "recommended", "--alpha", "0.02",
                         "--task-setting", "goal1:alpha=0.05", "goal1:critic-lambda=0.3", "--task-setting", "goal3:truncate=2")
        own = both["task_learner_settings"]
        self.assertEqual(sorted(own), ["goal1", "goal3"])  # only the tasks whose options differ
        self.assertEqual(both["learner_settings"]["alpha"], 0.02)
        self.assertEqual(own["goal1"]["alpha"], 0.05)
        self.assertEqual(own["goal1"]["critic-lambda"], 0.3)
        self.assertEqual(own["goal3"]["alpha"], 0.02)  # the flag for every task, under its own truncate
        self.assertEqual(own["goal3"]["truncate"], 2.0)
        self.assertNotIn("task_learner_settings", self.dump("--task-setting", "goal0:alpha=0.01"))  # the default

    def test_task_settings_equal_to_the_common_flags_learn_the_same(self):
        # Four tasks each given alpha 0.03 as its own setting learn exactly what --alpha 0.03 does;
        # the control, one task given it, learns something else.
        def curves(name, *flags):
            out = os.path.join(self.work, name)
            run(self.exe, "--methods", "switching", "--steps", 4000, "--trials", 2, "--eval-every", 2000,
                "--seed", 5, "--quiet", "--preset", "recommended", *flags, "--out", out, expect=0)
            with open(os.path.join(out, "curves.csv")) as handle:
                return handle.read()
        common = curves("common", "--alpha", "0.03")
        each = curves("each", "--task-setting", *["goal%d:alpha=0.03" % k for k in range(4)])
        one = curves("one", "--task-setting", "goal0:alpha=0.03")
        self.assertEqual(common, each)
        self.assertNotEqual(common, one)

    def test_bad_task_settings_exit_2(self):
        cases = [
            (["--task-setting", "goal0"], ["--task-setting 'goal0'", "TASK:NAME=VALUE"]),
            (["--task-setting", "goal0:speed=1"], ["--task-setting 'goal0:speed=1'", "unknown learner setting 'speed'"]),
            (["--preset", "recommended", "--task-setting", "goal0:critic-lambda=2"], ["--critic-lambda 2 is out of range [0, 1]"]),
            (["--preset", "recommended", "--task-setting", "goal0:step=plain"], ["--step", "critic"]),
            (["--task-setting", "goal9:alpha=1"], ["task 'goal9'", "goal0,goal1,goal2,goal3"]),
        ]
        for flags, needles in cases:
            proc = run(self.exe, "--dump-config", *flags)
            with self.subTest(flags=flags):
                self.assertEqual(proc.returncode, 2, proc.stderr)
                for needle in needles:
                    self.assertIn(needle, proc.stderr)
        if os.path.exists(self.learner):  # it reads the environment from the stream: the form is checked at once
            proc = run(self.learner, "--dump-config", "--task", "goal0", "--task-setting", "goal0:alpha")
            self.assertEqual(proc.returncode, 2, proc.stderr)
            self.assertIn("TASK:NAME=VALUE", proc.stderr)

    def test_learner_records_the_preset_it_was_given(self):
        if not os.path.exists(self.learner):
            self.skipTest("chorus-learner not built (no DDS)")
        config = self.dump("--task", "goal1", "--preset", "recommended", "--alpha", "0.03", exe=self.learner)
        self.assertEqual(config["learner"]["preset"], "recommended")
        self.assertEqual(config["learner"]["alpha"], "0.03")

    def test_recommended_is_ahead_of_paper_on_a_fixed_seed(self):
        # 6 trials x 20k steps each (a few seconds). At 20k steps the recommended preset must
        # beat the paper's learner on every task by more than 4 standard errors of the
        # difference of the two means.
        means = {}
        for preset in ("paper", "recommended"):
            out = os.path.join(self.work, preset)
            run(self.exe, "--methods", "switching", "--steps", 20000, "--trials", 6, "--eval-every", 20000,
                "--seed", 11, "--quiet", "--preset", preset, "--out", out, expect=0)
            with open(os.path.join(out, "summary.json")) as handle:
                rows = json.load(handle)["results"]
            means[preset] = {r["task"]: (r["mean"], r["std"], r["trials"]) for r in rows if r["step"] == 20000}
        for task in ("goal0", "goal1", "goal2", "goal3"):
            (mp, sp, n), (mr, sr, _) = means["paper"][task], means["recommended"][task]
            margin = 4 * math.sqrt(sp * sp / n + sr * sr / n)
            with self.subTest(task=task, paper=mp, recommended=mr, margin=margin):
                self.assertGreater(mr - mp, margin)


if __name__ == "__main__":
    ARGS, argv = parse_test_args("--bin", "--work")
    unittest.main(argv=argv, verbosity=2)
