"""A point mass on a rail in plain Python: a continuous state (a Box observation) with discrete
pushes, served to C++ chorus learners with chorus.serve_actor.

The mass sits at x in [-1, 1] with velocity v; each step the agent pushes left, not at all, or
right (actions 0, 1, 2), v <- clip(0.7 v + 0.03 (action - 1) + noise, -0.1, 0.1), x <- x + v (the
ends of the rail stop it). Two tasks share the stream: "right" pays 1 for reaching x > 0.6,
"centre" for reaching |x| < 0.1; either goal sends the mass to a uniformly random place away
from both, at rest. The observation is (x, v / 0.1), both in [-1, 1]; the learners learn it with
the linear softmax policy over (x, v / 0.1, 1). "right" needs only the bias (push right);
"centre" needs the position (push towards 0). It never terminates (chorus tasks are continuing).

    PYTHONPATH=build/python /usr/bin/python3 examples/point_mass_env.py --domain 0 --steps 100000

serves it on DDS domain 0 (any chorus-actor flag works, e.g. --wait-learners 2); learn it with
``chorus-learner --domain 0 --task right`` and ``--task centre``.
"""
import random
import sys

import chorus

PUSH, DAMPING, MAX_SPEED, NOISE = 0.03, 0.7, 0.1, 0.005


class PointMassEnv:
    """The rail: observation = (position, velocity / MAX_SPEED)."""

    def __init__(self):
        self.observation_space = chorus.Box(-1.0, 1.0, (2,))
        self.action_space = chorus.Discrete(3)
        self.task_names = ["right", "centre"]
        self._rng = random.Random(0)
        self._x, self._v = 0.0, 0.0

    @staticmethod
    def _goals(x):
        return [1.0 if x > 0.6 else 0.0, 1.0 if abs(x) < 0.1 else 0.0]

    def _restart(self):
        while True:
            x = self._rng.uniform(-1.0, 1.0)
            if not any(self._goals(x)):
                self._x, self._v = x, 0.0
                return

    def _observation(self):
        return [self._x, self._v / MAX_SPEED]

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = random.Random(seed)
        self._restart()
        return self._observation(), {}

    def step(self, action):
        v = DAMPING * self._v + PUSH * (int(action) - 1) + self._rng.gauss(0.0, NOISE)
        self._v = min(max(v, -MAX_SPEED), MAX_SPEED)
        self._x += self._v
        if abs(self._x) > 1.0:
            self._x, self._v = max(-1.0, min(1.0, self._x)), 0.0
        rewards = self._goals(self._x)
        if any(rewards):
            self._restart()
        return self._observation(), rewards, False, False, {}


if __name__ == "__main__":
    from grid_env import serve_from_argv  # the same command line as the grid's

    serve_from_argv(PointMassEnv(), sys.argv[1:], "point_mass_env.py")
