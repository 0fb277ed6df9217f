"""chorus.serve_actor: a Python environment as a real actor's over DDS, learned by C++
chorus-learner processes; its failures end the stream cleanly; bad options and spaces raise.

The DDS tests run one after the other on domain CHORUS_TEST_DOMAIN, each waits with deadlines and kills what
it started. Skipped (the run exits 77) when the DDS part of the module or chorus-learner is
missing."""
import csv
import inspect
import json
import math
import os
import signal
import subprocess
import sys
import time

import pytest

import chorus

BIN = os.environ.get("CHORUS_BIN", "")
SOURCE = os.environ.get("CHORUS_SOURCE_DIR", "")
WORK = os.environ.get("CHORUS_TEST_WORK", "/tmp/chorus-python-test")
DOMAIN = int(os.environ.get("CHORUS_TEST_DOMAIN", "232"))
EXAMPLES = os.path.join(SOURCE, "examples")
LEARNER = os.path.join(BIN, "chorus-learner")
TASKS = ["corner", "centre"]

try:
    from chorus import _actor  # noqa: F401  (the DDS part: built with the services)
    HAVE_ACTOR = True
except ImportError:
    HAVE_ACTOR = False
needs_dds = pytest.mark.skipif(not (HAVE_ACTOR and os.access(LEARNER, os.X_OK) and os.path.isdir(EXAMPLES)),
                               reason="chorus._actor, chorus-learner or examples/ missing")


class Processes:
    """Started processes, each logging to WORK/NAME.log; kill() stops and reaps what still runs."""

    def __init__(self, work):
        self.work, self.started = work, []
        os.makedirs(work, exist_ok=True)

    def start(self, name, argv):
        log = open(os.path.join(self.work, name + ".log"), "w")
        p = subprocess.Popen([str(a) for a in argv], stdout=log, stderr=subprocess.STDOUT,
                             env=dict(os.environ, PYTHONUNBUFFERED="1"))
        p.name, p.log_path = name, log.name
        self.started.append(p)
        return p

    def wait(self, p, timeout):
        try:
            return p.wait(timeout)
        except subprocess.TimeoutExpired:
            pytest.fail("%s did not exit within %d s:\n%s" % (p.name, timeout, self.text(p)[-3000:]))

    @staticmethod
    def text(p):
        with open(p.log_path) as f:
            return f.read()

    def kill(self):
        for p in self.started:
            if p.poll() is None:
                p.kill()
                p.wait()


@pytest.fixture
def procs(request):
    p = Processes(os.path.join(WORK, request.node.name))
    yield p
    p.kill()


def learners(procs, domain, *extra, tasks=TASKS):
    return [procs.start(t, [LEARNER, "--task", t, "--domain", domain, "--out", os.path.join(procs.work, t),
                            "--wait-timeout", 60, "--status-period", 0.5, *extra]) for t in tasks]


def actor(procs, domain, code, env="from grid_env import GridEnv"):
    """A Python actor process running `code` after `env` (an import from examples/)."""
    script = "import sys; sys.path.insert(0, %r)\nimport chorus\n%s\n%s" % (EXAMPLES, env, code)
    return procs.start("actor", [sys.executable, "-c", script])


def curve(procs, task):
    with open(os.path.join(procs.work, task, "curves.csv")) as f:
        rows = [r for r in csv.reader(f) if r and r[0] != "method"]
    return rows


def finished(procs, task):
    with open(os.path.join(procs.work, task, "final_params.json")) as f:
        return json.load(f)


def check_learned(procs, ls, a, tasks, steps, window, samples=None, ratio=2.0, floors=None):
    """The actor served `steps` steps and ended; each task's WIS estimate rose clearly: by 6
    standard errors of a mean of `samples` independent rewards in [0, 1] (default: the window's
    steps), and to `ratio` times the first, or (where `floors` names the task) to at least that
    floor instead of the ratio."""
    assert procs.wait(a, 300) == 0, procs.text(a)[-3000:]
    for p in ls:
        assert procs.wait(p, 60) == 0, procs.text(p)[-3000:]
    with open(os.path.join(procs.work, "actor", "actor.json")) as f:
        summary = json.load(f)
    assert summary["completed"] and summary["steps"] == steps and summary["env"] == "python"
    assert summary["environment_error"] is None
    for task in tasks:
        final = finished(procs, task)
        assert final["finished_by"] == "end_of_stream" and final["steps"] == steps, final
        assert final["metric"] == "wis_avg_reward", final
        rows = [r for r in curve(procs, task) if r[3] == task]
        assert {r[4] for r in rows} == {"wis_avg_reward"}
        values = [float(r[5]) for r in rows if int(r[2]) >= window]  # a full window of stream steps
        first, last = values[0], values[-1]
        # Rewards are in [0, 1]: the first estimate (θ near its start, weights near 1) averages
        # `samples` independent ones, so its standard error is at most sqrt(p (1 - p) / samples)
        # at p = last.
        margin = 6.0 * math.sqrt(last * (1.0 - last) / (samples or window))
        bar = floors[task] if floors and task in floors else ratio * first
        print("%s: wis_avg_reward %.4f -> %.4f (margin %.4f, bar %.4f)" % (task, first, last, margin, bar))
        assert last > first + margin and last > bar, (task, first, last, margin, bar)


@needs_dds
def test_grid_env_is_learned_by_cpp_learners_over_dds(procs):
    window = 5000
    ls = learners(procs, DOMAIN, "--eval-every", 5000, "--eval-steps", window)
    a = actor(procs, DOMAIN, "chorus.serve_actor(GridEnv(), domain=%d, behavior='switching', steps=120000, "
                             "wait_learners=2, seed=3, out=%r)" % (DOMAIN, os.path.join(procs.work, "actor")))
    check_learned(procs, ls, a, TASKS, 120000, window)


def hand_written_average_reward(env, policy, task, steps=100000):
    """The average reward of task (an index into env.task_names) under policy(observation) over
    `steps` steps of env, started at seed 1 and reset after a truncation (as the actor does)."""
    observation, _ = env.reset(seed=1)
    total = 0.0
    for _ in range(steps):
        observation, rewards, _, truncated, _ = env.step(policy(observation))
        total += rewards[task]
        if truncated:
            observation, _ = env.reset()
    return total / steps


@needs_dds
def test_a_box_observation_is_learned_with_the_linear_softmax_policy(procs):
    """examples/point_mass_env.py: a continuous state (Box(2)) with discrete pushes. The first
    estimate is taken after 5000 steps of learning already, and "right" is near its optimum
    (always push right: about 0.058) at twice that, so the bar is a share of what a hand-written
    policy earns, not twice the first: 80 % of always-right for "right", half of push-towards-0
    for "centre"."""
    sys.path.insert(0, EXAMPLES)
    from point_mass_env import PointMassEnv
    always_right = hand_written_average_reward(PointMassEnv(), lambda o: 2, 0)
    towards_zero = hand_written_average_reward(PointMassEnv(), lambda o: 2 if o[0] < 0 else 0, 1)
    floors = {"right": 0.8 * always_right, "centre": 0.5 * towards_zero}
    window, tasks = 5000, ["right", "centre"]
    ls = learners(procs, DOMAIN, "--eval-every", 5000, "--eval-steps", window, tasks=tasks)
    a = actor(procs, DOMAIN, "chorus.serve_actor(PointMassEnv(), domain=%d, behavior='switching', steps=120000, "
                             "wait_learners=2, seed=3, out=%r)" % (DOMAIN, os.path.join(procs.work, "actor")),
              env="from point_mass_env import PointMassEnv")
    check_learned(procs, ls, a, tasks, 120000, window, floors=floors)
    for task in tasks:
        assert len(finished(procs, task)["theta"]) == 3 * (2 + 1)  # 3 actions x (x, v, bias)


class Failing:
    """GridEnv whose step fails at step `at` the way `how` says."""

    def __init__(self, env, at, how):
        self.env, self.at, self.how, self.steps = env, at, how, 0
        self.observation_space, self.action_space, self.task_names = (env.observation_space, env.action_space,
                                                                      env.task_names)

    def reset(self, seed=None, options=None):
        return self.env.reset(seed=seed)

    def step(self, action):
        self.steps += 1
        obs, rewards, terminated, truncated, info = self.env.step(action)
        if self.steps == self.at:
            if self.how == "raise":
                raise ZeroDivisionError("the model diverged")
            if self.how == "rewards":
                rewards = rewards[:1]
            if self.how == "observation":
                obs = 3.5
        return obs, rewards, terminated, truncated, info


FAILING = inspect.getsource(Failing)  # for the actor processes


@needs_dds
def test_an_exception_in_step_ends_the_stream_and_the_learners_finish(procs):
    ls = learners(procs, DOMAIN)
    code = FAILING + (
        "\ntry:\n    chorus.serve_actor(Failing(GridEnv(), 3333, 'raise'), domain=%d, steps=100000, wait_learners=2, "
        "batch=100, out=%r)\nexcept chorus.EnvironmentFailure as e:\n    print('FAILURE:', e)\n    sys.exit(5)\n"
        % (DOMAIN, os.path.join(procs.work, "actor")))
    a = actor(procs, DOMAIN, code)
    assert procs.wait(a, 120) == 5, procs.text(a)[-3000:]
    said = procs.text(a)
    assert "FAILURE: the Python environment's step(" in said and "ZeroDivisionError: the model diverged" in said, said
    for p in ls:
        assert procs.wait(p, 60) == 0, procs.text(p)[-3000:]
    with open(os.path.join(procs.work, "actor", "actor.json")) as f:
        summary = json.load(f)
    assert summary["steps"] == 3332 and not summary["completed"], summary  # the whole steps before the failure
    assert "ZeroDivisionError" in summary["environment_error"]
    for task in TASKS:
        final = finished(procs, task)
        assert final["finished_by"] == "end_of_stream" and final["steps"] == 3332, final


@needs_dds
@pytest.mark.parametrize("how,expected", [
    ("rewards", "returned rewards [0.0]: expected 2 finite numbers, one per task of task_names"),
    ("observation", "returned observation 3.5: expected an integer state in [0, 25)"),
])
def test_a_result_of_the_wrong_shape_or_type_is_named(how, expected):
    sys.path.insert(0, EXAMPLES)
    from grid_env import GridEnv
    start = time.monotonic()
    with pytest.raises(chorus.EnvironmentFailure, match=r"step\(\d\) " + expected.replace("[", r"\[").replace(
            "(", r"\(").replace(")", r"\)")):
        chorus.serve_actor(Failing(GridEnv(), 50, how), domain=DOMAIN, steps=1000, log_level="warn")
    assert time.monotonic() - start < 60


def test_unsupported_spaces_and_bad_options_raise_before_anything_starts():
    class Env:
        observation_space = chorus.Box(0.0, 1.0, (3,))
        action_space = chorus.Discrete(2)

        def reset(self, seed=None):
            return [0.5, 0.5, 0.5], {}

        def step(self, action):
            return [0.5, 0.5, 0.5], [0.0], False, False, {}

    if not HAVE_ACTOR:
        pytest.skip("chorus._actor missing")
    Env.observation_space = chorus.Box(0.0, 1.0, (3, 2))
    with pytest.raises(ValueError, match=r"observation_space Box of shape \[3,2\]: expected a flat vector"):
        chorus.serve_actor(Env(), domain=DOMAIN)
    with pytest.raises(TypeError, match="no reset"):
        chorus.serve_actor(object())
    sys.path.insert(0, EXAMPLES)
    from grid_env import GridEnv
    env = GridEnv()
    with pytest.raises(TypeError, match="unexpected keyword argument 'nosuch'"):
        chorus.serve_actor(env, nosuch=1)
    with pytest.raises(TypeError, match="unexpected keyword argument 'maze'"):
        chorus.serve_actor(env, maze="x.maze")
    with pytest.raises(chorus.InputError, match=r"--batch 0 is out of range \[1, 100000\]"):
        chorus.serve_actor(env, domain=DOMAIN, batch=0)
    with pytest.raises(ValueError, match="--domain 400 is out of range"):
        chorus.serve_actor(env, domain=400)

    class BadReset(GridEnv):
        def reset(self, seed=None, options=None):
            return 7

    with pytest.raises(chorus.EnvironmentFailure, match=r"reset\(seed=\d+\) returned 7: expected \(obs, info\)"):
        chorus.serve_actor(BadReset(), domain=DOMAIN)
    assert "wait_learners" in chorus.actor_options() and "env" not in chorus.actor_options()


@needs_dds
def test_ctrl_c_stops_the_actor_cleanly_and_raises_keyboard_interrupt(procs):
    out = os.path.join(procs.work, "actor")
    a = actor(procs, DOMAIN, "try:\n    chorus.serve_actor(GridEnv(), domain=%d, steps=0, out=%r)\n"
                             "except KeyboardInterrupt:\n    print('KeyboardInterrupt raised')\n" % (DOMAIN, out))
    deadline = time.monotonic() + 60
    while "actor: step" not in procs.text(a) and time.monotonic() < deadline and a.poll() is None:
        time.sleep(0.1)
    assert "actor: step" in procs.text(a), procs.text(a)[-3000:]
    a.send_signal(signal.SIGINT)
    assert procs.wait(a, 60) == 0, procs.text(a)[-3000:]
    said = procs.text(a)
    assert "KeyboardInterrupt raised" in said and "actor: stopped after" in said, said[-3000:]
    with open(os.path.join(out, "actor.json")) as f:
        summary = json.load(f)
    assert summary["steps"] > 0 and not summary["completed"] and summary["environment_error"] is None, summary
