"""A point mass on a table in plain Python, pushed by a continuous force: a Box observation
and a Box action, served to C++ chorus learners with chorus.serve_actor.

The mass sits at p = (x, y) in [-1, 1]^2; each step the agent applies a force a in [-1, 1]^2
(the action: chorus clips the policy's sample into the box before step() sees it), and
p <- clip(p + STEP * a + noise, -1, 1). Two tasks share the stream, each paying 1 for every
step that ends inside its region: "east", the box x > 0.8, |y| < 0.3 at the east edge, and
"centre", the disc |p| < 0.2.
Every EPISODE steps the episode is truncated and reset() puts the mass at a uniformly random
place outside both regions. The observation is p; the learners learn it with the
linear-Gaussian policy (the mean of each force component low + (high - low) sigmoid(theta_i .
(x, y, 1)), a learned spread). Both need the position: "east" pushes x to +1 and y towards 0,
"centre" both towards 0, then holds still (a small spread). chorus tasks are continuing: the
actor resets it after a truncation and goes on.

    PYTHONPATH=build/python /usr/bin/python3 examples/push_env.py --domain 0 --steps 300000

serves it on DDS domain 0 (any chorus-actor flag works, e.g. --wait-learners 2); learn it with
``chorus-learner --domain 0 --task east --preset recommended`` and ``--task centre``
(the same settings).
"""
import math
import random
import sys

import chorus

STEP, NOISE, EAST, EAST_HALF_HEIGHT, CENTRE, EPISODE = 0.1, 0.01, 0.8, 0.3, 0.2, 50


class PushEnv:
    """The table: observation = the position (x, y); action = the force (f_x, f_y); rewards =
    (in the east band, in the centre disc) after the step."""

    def __init__(self):
        self.observation_space = chorus.Box(-1.0, 1.0, (2,))
        self.action_space = chorus.Box(-1.0, 1.0, (2,))
        self.task_names = ["east", "centre"]
        self._rng = random.Random(0)
        self._p, self._t = [0.0, 0.0], 0

    @staticmethod
    def _goals(p):
        east = p[0] > EAST and abs(p[1]) < EAST_HALF_HEIGHT
        return [1.0 if east else 0.0, 1.0 if math.hypot(p[0], p[1]) < CENTRE else 0.0]

    def _restart(self):
        self._t = 0
        while True:
            p = [self._rng.uniform(-1.0, 1.0), self._rng.uniform(-1.0, 1.0)]
            if not any(self._goals(p)):
                self._p = p
                return

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = random.Random(seed)
        self._restart()
        return list(self._p), {}

    def step(self, action):
        force = [min(max(float(a), -1.0), 1.0) for a in action]  # chorus sends it clipped already
        self._p = [min(max(p + STEP * f + self._rng.gauss(0.0, NOISE), -1.0), 1.0) for p, f in zip(self._p, force)]
        self._t += 1
        return list(self._p), self._goals(self._p), False, self._t == EPISODE, {}


if __name__ == "__main__":
    from grid_env import serve_from_argv  # the same command line as the grid's

    serve_from_argv(PushEnv(), sys.argv[1:], "push_env.py")
