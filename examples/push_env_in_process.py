"""Learn examples/push_env.py in one Python process with two chorus.Learner objects: the study
behind the recommended preset's values for Box actions (docs/python.md, "Box actions").

The behavior switches between the two tasks' policies every --switch steps (as chorus-actor's
switching behavior does), draws each force from the followed task's linear-Gaussian policy,
and feeds both learners --batch steps at a time with the density it drew from; the behavior's θ
is taken once per batch. Every --eval-every steps it prints, per task, the average reward of 40
episodes run with the task's own policy, and σ at the centre of the table.

    PYTHONPATH=build/python /usr/bin/python3 examples/push_env_in_process.py --seed 3 --steps 300000
    ... --set alpha=0.002 --set actor_rms=0 --set sigma_alpha_scale=1    (the first setting)

--set NAME=VALUE is any learner setting (chorus.settings()), on top of --preset (recommended).
"""
import argparse
import math
import sys

import numpy as np

import chorus
from push_env import EPISODE, PushEnv


def moments(theta, observation, low=-1.0, width=2.0, features=3):
    """μ and σ of the push policy's two force components (LinearGaussianPolicy's formula: μ_i =
    low + width sigmoid(θ_i · (x, y, 1)), σ_i = width sigmoid(max(θ_σi, -20)))."""
    x = np.append(np.asarray(observation, dtype=float), 1.0)
    activation = np.array([theta[i * features:(i + 1) * features] @ x for i in range(2)])
    spread = np.maximum(theta[2 * features:2 * features + 2], -20.0)
    return low + width / (1.0 + np.exp(-activation)), width / (1.0 + np.exp(-spread))


def evaluate(theta, task, episodes, rng):
    """Average reward of `task` over `episodes` episodes of its own policy θ."""
    env = PushEnv()
    observation, _ = env.reset(seed=int(rng.integers(1 << 30)))
    total = 0.0
    for _ in range(episodes * EPISODE):
        mean, sigma = moments(theta, observation)
        observation, rewards, _, truncated, _ = env.step(np.clip(rng.normal(mean, sigma), -1.0, 1.0))
        total += rewards[task]
        if truncated:
            observation, _ = env.reset()
    return total / (episodes * EPISODE)


def parse(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--steps", type=int, default=300000)
    parser.add_argument("--batch", type=int, default=100, help="steps per learner batch (chorus-actor's default)")
    parser.add_argument("--switch", type=int, default=500, help="steps per task of the switching behavior")
    parser.add_argument("--eval-every", type=int, default=50000)
    parser.add_argument("--preset", default="recommended")
    parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
    args = parser.parse_args(argv)
    for item in args.set:
        if "=" not in item:
            parser.error("--set %r: expected NAME=VALUE" % item)
    return args


def main(argv):
    args = parse(argv)
    settings = dict(item.split("=", 1) for item in args.set)
    rng = np.random.default_rng(args.seed)
    env = PushEnv()
    observation, _ = env.reset(seed=args.seed)
    learners = [chorus.Learner(task, env=PushEnv(), preset=args.preset, **settings) for task in env.task_names]
    follow, batch = 0, []
    for t in range(1, args.steps + 1):
        if not batch:
            behavior = learners[follow].theta
        mean, sigma = moments(behavior, observation)
        action = rng.normal(mean, sigma)
        density = float(np.prod(np.exp(-0.5 * ((action - mean) / sigma) ** 2) / (sigma * math.sqrt(2 * math.pi))))
        next_observation, rewards, _, truncated, _ = env.step(np.clip(action, -1.0, 1.0))
        batch.append((observation, action, density, rewards, follow))
        observation = env.reset()[0] if truncated else next_observation
        if len(batch) == args.batch:
            columns = [np.array(column) for column in zip(*batch)]
            for learner in learners:
                learner.consume(*columns[:4], columns[4].astype(np.int32))
            batch = []
        if t % args.switch == 0:
            follow = 1 - follow
        if t % args.eval_every == 0:
            shown = ["%s %.3f sigma %s" % (learner.task, evaluate(learner.theta, i, 40, rng),
                                           np.round(moments(learner.theta, [0.0, 0.0])[1], 3).tolist())
                     for i, learner in enumerate(learners)]
            print(t, "  ".join(shown), flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
