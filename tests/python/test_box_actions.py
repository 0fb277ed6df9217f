"""Box (continuous) actions from Python: examples/push_env.py (a point mass pushed by a
continuous force) learned over DDS by two C++ chorus-learner processes with the linear-Gaussian
policy; the actor hands step() the clipped sample; chorus.Learner takes the environment object;
bounds that are missing or not finite raise before anything starts.

Domain CHORUS_TEST_DOMAIN (its own); skipped (exit 77) without chorus._actor or chorus-learner."""
import math
import os
import sys

import numpy as np
import pytest

import chorus
from test_serve_actor import (EXAMPLES, HAVE_ACTOR, DOMAIN, actor, check_learned, finished,  # noqa: F401
                              hand_written_average_reward, learners, needs_dds, procs)

sys.path.insert(0, EXAMPLES)


@needs_dds
def test_a_box_action_space_is_learned_with_the_linear_gaussian_policy(procs):
    """examples/push_env.py: Box(2) observation, Box(2) force in [-1, 1]^2, tasks east and centre,
    plain `--preset recommended` (for Python environments: the critic on the policy's features,
    the RMSProp actor step, α 0.006, the σ step at 0.2 α), 150k steps of the switching behavior.
    Each task must end at 60 % or more of what a hand-written controller earns, measured here
    (east: full force east, y steered to 0; centre: force towards 0): about 0.83 and 0.91 per
    step, where θ = 0 earns under 0.01. And each estimate must rise from the first full window by
    6 standard errors: a step's reward depends on the episode's earlier ones (the mass stays where
    it is), so each EPISODE-step episode counts as one sample, and only the half of them the
    task's own policy drove (the switching behavior shares the window between the two tasks)."""
    from push_env import EPISODE, PushEnv
    steer = lambda v: max(-1.0, min(1.0, -5.0 * v))  # noqa: E731
    floors = {"east": 0.6 * hand_written_average_reward(PushEnv(), lambda p: [1.0, steer(p[1])], 0),
              "centre": 0.6 * hand_written_average_reward(PushEnv(), lambda p: [steer(p[0]), steer(p[1])], 1)}
    window, tasks, steps = 10000, ["east", "centre"], 150000
    seed = int(os.environ.get("CHORUS_TEST_SEED", "3"))  # the actor's; another seed: another stream
    ls = learners(procs, DOMAIN, "--eval-every", 5000, "--eval-steps", window, "--preset", "recommended", tasks=tasks)
    a = actor(procs, DOMAIN, "chorus.serve_actor(PushEnv(), domain=%d, behavior='switching', steps=%d, "
                             "wait_learners=2, seed=%d, out=%r)" % (DOMAIN, steps, seed, os.path.join(procs.work, "actor")),
              env="from push_env import PushEnv")
    check_learned(procs, ls, a, tasks, steps, window, samples=window // (EPISODE * len(tasks)), floors=floors)
    for task in tasks:
        theta = finished(procs, task)["theta"]
        assert len(theta) == 2 * (2 + 1) + 2  # 2 force components x (x, y, 1), then 2 spreads


class Recorder:
    """PushEnv that keeps the actions step() received."""

    def __init__(self, steps_before_failure):
        from push_env import PushEnv
        self.env, self.actions, self.left = PushEnv(), [], steps_before_failure
        self.observation_space, self.action_space, self.task_names = (self.env.observation_space,
                                                                      self.env.action_space, self.env.task_names)

    def reset(self, seed=None, options=None):
        return self.env.reset(seed=seed)

    def step(self, action):
        self.actions.append(action)
        self.left -= 1
        if self.left == 0:
            raise RuntimeError("enough")
        return self.env.step(action)


@needs_dds
def test_step_receives_the_sample_clipped_into_the_box_as_a_float_array():
    env = Recorder(3000)
    with pytest.raises(chorus.EnvironmentFailure, match=r"step\(\[-?[0-9.e-]+, -?[0-9.e-]+\]\) raised RuntimeError: enough"):
        chorus.serve_actor(env, domain=DOMAIN, steps=5000, log_level="warn")
    actions = np.array(env.actions)
    assert actions.shape == (3000, 2) and all(isinstance(a, np.ndarray) and a.dtype == np.float64 for a in env.actions)
    assert actions.min() >= -1.0 and actions.max() <= 1.0
    # θ = 0 (no learner): each component is N(0, 1) before clipping, so about 31.7 % of them are
    # clipped to ±1 (P(|z| > 1)); binomial standard error over 6000 draws is 0.6 %.
    clipped = float(np.mean(np.abs(actions) == 1.0))
    assert abs(clipped - 0.3173) < 6 * math.sqrt(0.3173 * 0.6827 / 6000), clipped


def test_box_bounds_are_required_and_finite():
    if not HAVE_ACTOR:
        pytest.skip("chorus._actor missing")
    from push_env import PushEnv
    env = PushEnv()
    env.action_space = chorus.Box(-np.inf, 1.0, (2,))
    with pytest.raises(ValueError, match=r"action_space Box\(-inf, 1.0, \(2,\)\): continuous actions need finite "
                                         r"bounds with low < high .* not low \[-inf, -inf\], high \[1.0, 1.0\]"):
        chorus.serve_actor(env, domain=DOMAIN)
    env.action_space = chorus.Box(1.0, 1.0, (2,))
    with pytest.raises(ValueError, match="finite bounds with low < high"):
        chorus.serve_actor(env, domain=DOMAIN)

    class Shapeless:
        shape = (2,)

    env.action_space = Shapeless()
    with pytest.raises(ValueError, match=r"a Box action space needs low and high bounds of its shape \(2,\)"):
        chorus.serve_actor(env, domain=DOMAIN)
    env.action_space = chorus.Box(-1.0, 1.0, (17,))
    with pytest.raises(ValueError, match=r"action_space Box of shape \[17\]: expected a flat vector, shape \(M,\) "
                                         r"with M in \[1, 16\]"):
        chorus.serve_actor(env, domain=DOMAIN)


def test_the_feedable_learner_takes_the_environment_object():
    """chorus.Learner(task, env=PushEnv()): the linear-Gaussian policy. θ = 0 gives N(0, 1) in each
    force component; one rewarded step (γ = 0, plain step) moves θ by α r ∂ ln π / ∂θ, written
    out densely here: with w = 2 and sigmoid(0) = 1/2, ∂/∂θ_ik = (a_i − μ_i) / σ_i² · w / 4 · x_k =
    a_i x_k / 2 and ∂/∂θ_σi = (a_i² − 1) / 2."""
    from push_env import PushEnv
    learner = chorus.Learner("east", env=PushEnv(), step="plain", gamma=0.0, alpha=0.1)
    assert learner.theta.shape == (2 * 3 + 2,) and not learner.theta.any()
    obs, action = np.array([0.3, -0.4]), np.array([0.5, -1.5])
    density = math.exp(-0.5 * float(action @ action)) / (2 * math.pi)
    assert learner.probability(obs, action) == pytest.approx(density, rel=1e-12)
    learner.consume(obs[None, :], action[None, :], [density], [[1.0, 0.0]])
    x = np.append(obs, 1.0)
    eligibility = np.concatenate([action[0] / 2 * x, action[1] / 2 * x, (action ** 2 - 1) / 2])
    np.testing.assert_allclose(learner.theta, 0.1 * eligibility, rtol=1e-12, atol=1e-15)
    assert learner.counters["steps_trained"] == 1
    with pytest.raises(ValueError, match="task 'north' is not a task of python"):
        chorus.Learner("north", env=PushEnv())


def test_the_in_process_study_runs_and_prints_each_task():
    """examples/push_env_in_process.py (docs/python.md's Box-action table) for 1000 steps: a line
    per evaluation with each task's average reward in [0, 1] and two spreads; a bad --set exits 2."""
    import subprocess
    script = os.path.join(EXAMPLES, "push_env_in_process.py")
    run = subprocess.run([sys.executable, script, "--steps", "1000", "--eval-every", "500"], capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    lines = run.stdout.splitlines()
    assert [line.split()[0] for line in lines] == ["500", "1000"], run.stdout
    for line in lines:
        words = line.split()
        for task in ("east", "centre"):
            assert 0.0 <= float(words[words.index(task) + 1]) <= 1.0, line
    bad = subprocess.run([sys.executable, script, "--set", "alpha"], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "expected NAME=VALUE" in bad.stderr, bad.stderr
