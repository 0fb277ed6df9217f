"""The Python module chorus: environments, learner, experiment runner, help, bad input."""
import csv
import json
import math
import os
import pydoc
import subprocess

import numpy as np
import pytest

import chorus

BIN = os.environ.get("CHORUS_BIN", "")
WORK = os.environ.get("CHORUS_TEST_WORK", "/tmp/chorus-python-test")
WITH_BULLET = os.environ.get("CHORUS_WITH_BULLET", "1") in ("1", "ON", "TRUE", "true")


def test_maze_has_the_gymnasium_shape_of_api():
    env = chorus.make("maze")
    assert env.task_names == ["goal0", "goal1", "goal2", "goal3"]
    assert env.observation_space.n == 24 and env.action_space.n == 4
    obs, info = env.reset(seed=3)
    assert env.observation_space.contains(obs) and info == {}
    total = np.zeros(4)
    rng = np.random.default_rng(1)
    for action in rng.integers(0, 4, 20000):
        obs, rewards, terminated, truncated, info = env.step(int(action))
        assert rewards.shape == (4,) and not terminated and not truncated
        assert env.observation_space.contains(obs)
        total += rewards
    assert set(np.unique(total % 100)) == {0.0} and total.sum() > 0  # goal events give 100 to one task


def test_reset_with_a_seed_repeats_the_trajectory_and_another_seed_does_not():
    env = chorus.make("maze")
    def run(seed):
        obs, _ = env.reset(seed=seed)
        out = [obs]
        for t in range(200):
            obs, *_ = env.step((t * 7) % 4)
            out.append(obs)
        return out
    assert run(5) == run(5)
    assert run(5) != run(6)


def test_bad_actions_and_environments_raise_with_the_value():
    env = chorus.make("maze")
    with pytest.raises(ValueError, match="7"):
        env.step(7)
    with pytest.raises(ValueError, match="nosuch"):
        chorus.make("nosuch")
    with pytest.raises(ValueError, match="cannot read"):
        chorus.make("maze", maze="/nonexistent.maze")


@pytest.mark.skipif(not WITH_BULLET, reason="built without Bullet")
def test_crawler_steps_with_array_actions():
    env = chorus.make("crawler", features="grid")
    assert env.task_names == ["forward", "backward"]
    assert env.action_space.shape == (2,) and env.observation_space.shape == (3,)
    obs, _ = env.reset(seed=1)
    obs, rewards, *_ = env.step(np.array([0.9, 0.1]))
    assert obs.shape == (3,) and rewards[0] == pytest.approx(-rewards[1])


def softmax_row(theta, s):
    row = theta[4 * s:4 * s + 4]
    e = np.exp(row - row.max())
    return e / e.sum()


def test_learner_fed_arrays_equals_a_dense_plain_step_reference():
    # Plain step, gamma 0.9, the paper's traces, written densely here (Figure 1).
    rng = np.random.default_rng(0)
    steps = 3000
    obs = rng.integers(0, 24, steps).astype(float)
    actions = rng.integers(0, 4, steps).astype(float)
    pb = np.full(steps, 0.25)
    rewards = np.zeros((steps, 4))
    rewards[rng.random(steps) < 0.05, 1] = 100.0
    learner = chorus.Learner("goal1", preset="paper", step="plain", alpha=1e-4)
    learner.consume(obs[:1000], actions[:1000], pb[:1000], rewards[:1000])
    learner.consume(obs[1000:], actions[1000:], pb[1000:], rewards[1000:])
    theta, trace, dbar, L = np.zeros(96), np.zeros(96), np.zeros(96), 0.0
    for t in range(steps):
        s, a = int(obs[t]), int(actions[t])
        p = softmax_row(theta, s)
        rho = p[a] / pb[t]
        L = (1 + 0.9 * L) * rho
        e = np.zeros(96)
        e[4 * s:4 * s + 4] = -p
        e[4 * s + a] += 1
        trace = L * e + 0.9 * rho * trace
        dbar = rewards[t, 1] * trace + 0.9 * dbar
        theta = theta + 1e-4 * dbar
    assert np.max(np.abs(learner.theta - theta)) < 1e-9
    assert learner.counters["steps_trained"] == steps
    assert learner.probability(3, 2) == pytest.approx(softmax_row(learner.theta, 3)[2])


def test_learner_rejects_bad_settings_and_tasks():
    with pytest.raises(ValueError, match="--critic-step"):
        chorus.Learner("goal0", preset="recommended", critic_step=5)
    with pytest.raises(ValueError, match="unknown preset"):
        chorus.Learner("goal0", preset="fastest")
    with pytest.raises(TypeError, match="unknown learner setting"):
        chorus.Learner("goal0", speed=3)
    with pytest.raises(ValueError, match="goal9"):
        chorus.Learner("goal9")
    with pytest.raises(ValueError, match="must be > 0"):
        chorus.Learner("goal0").consume([1.0], [0.0], [0.0], [[0, 0, 0, 0]])


def read_rows(path):
    with open(path, newline="") as handle:
        return list(csv.reader(handle))[1:]


def test_experiment_equals_the_command_bit_for_bit(tmp_path):
    flags = dict(methods="switching,onpolicy", steps=4000, trials=2, eval_every=1000, seed=9, preset="recommended")
    result = chorus.experiment(**flags, critic_lambda=0.5, task_settings={"goal1": {"alpha": 0.03}},
                               out=tmp_path / "py", progress=False)
    assert result["curves"]["switching"]["goal2"].shape == (2, 5)
    assert list(result["steps"]) == [0, 1000, 2000, 3000, 4000]
    assert result["summary"]["config"]["preset"] == "recommended"
    assert result["summary"]["config"]["learner_settings"]["critic-lambda"] == 0.5
    assert list(result["summary"]["config"]["task_learner_settings"]) == ["goal1"]
    assert result["summary"]["config"]["task_learner_settings"]["goal1"]["alpha"] == 0.03
    cmd = [os.path.join(BIN, "chorus-experiment"), "--out", str(tmp_path / "cli"), "--quiet", "--critic-lambda", "0.5",
           "--task-setting", "goal1:alpha=0.03"]
    for key, value in flags.items():
        cmd += ["--" + key.replace("_", "-"), str(value)]
    subprocess.run(cmd, check=True, capture_output=True)
    cli_rows = read_rows(tmp_path / "cli" / "curves.csv")
    assert len(cli_rows) == 2 * 2 * 5 * 4
    for method, trial, step, task, _metric, value in cli_rows:
        column = list(result["steps"]).index(int(step))
        got = result["curves"][method][task][int(trial), column]
        assert float(value).hex() == float(got).hex(), (method, trial, step, task)


def test_experiment_refuses_bad_input():
    with pytest.raises(ValueError, match="unknown method"):
        chorus.experiment(methods="greedy", steps=10, progress=False)
    with pytest.raises(ValueError, match="--step"):
        chorus.experiment(preset="recommended", step="plain", steps=10, progress=False)
    with pytest.raises(ValueError, match="--steps 'ten' is not a whole number"):
        chorus.experiment(steps="ten", progress=False)
    with pytest.raises(ValueError, match=r"--lag-weight 1.5 is out of range \[0, 1\]"):
        chorus.experiment(lag_weight=1.5, steps=10, progress=False)
    with pytest.raises(TypeError, match="unknown option 'stepz': neither a chorus-experiment option"):
        chorus.experiment(stepz=10, progress=False)
    with pytest.raises(ValueError, match="task 'goal9' is not one of the environment's tasks"):
        chorus.experiment(task_settings={"goal9": {"alpha": 0.1}}, steps=10, progress=False)
    with pytest.raises(TypeError, match="unknown learner setting 'speed'"):
        chorus.experiment(task_settings={"goal0": {"speed": 1}}, steps=10, progress=False)


def test_experiment_takes_every_command_option(tmp_path):
    """The keyword arguments are the command's options, listed once: the ones the module once
    missed (lag_weight, lag_signal) reach summary.json, and help() lists every option."""
    result = chorus.experiment(methods=["switching"], steps=1000, trials=1, eval_every=500, lag_weight=0.5,
                               lag_signal="policy", out=tmp_path, progress=False)
    config = result["summary"]["config"]
    assert (config["lag_weight"], config["lag_signal"], config["methods"]) == (0.5, "policy", ["switching"])
    text = pydoc.render_doc(chorus.experiment, renderer=pydoc.plaintext)
    for key in ("eval_every", "lag_signal", "record_steps", "crawler_config"):
        assert "``%s``" % key in text


def test_help_works_and_documents_the_api():
    text = pydoc.render_doc(chorus, renderer=pydoc.plaintext)
    for name in ("make", "experiment", "Learner", "presets"):
        assert name in text
    assert "Gymnasium" in pydoc.render_doc(chorus.Env, renderer=pydoc.plaintext)
    assert set(chorus.presets()) >= {"paper", "recommended"}
    assert "critic-step" in chorus.settings()
