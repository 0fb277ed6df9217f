"""A small grid world in plain Python, served to C++ chorus learners with chorus.serve_actor.

The agent walks a SIZE x SIZE grid (actions N E S W; a wall keeps it in place). Two tasks
share the stream: "corner" pays 1 for stepping onto the far corner, "centre" for stepping
onto the middle cell; either goal sends the agent to a uniformly random cell. It never
terminates (chorus tasks are continuing).

    PYTHONPATH=build/python /usr/bin/python3 examples/grid_env.py --domain 0 --steps 100000

serves it on DDS domain 0 (any chorus-actor flag works, e.g. --wait-learners 2); learn it with
``chorus-learner --domain 0 --task corner`` and ``--task centre``.
"""
import random
import sys

import chorus

MOVES = ((-1, 0), (0, 1), (1, 0), (0, -1))  # N E S W


class GridEnv:
    """The grid: observation = the cell's index (row * size + column)."""

    def __init__(self, size=5):
        self.size = size
        self.observation_space = chorus.Discrete(size * size)
        self.action_space = chorus.Discrete(4)
        self.task_names = ["corner", "centre"]
        self.goals = [size * size - 1, (size // 2) * size + size // 2]
        self._rng = random.Random(0)
        self._cell = 0

    def _random_cell(self):
        while True:
            cell = self._rng.randrange(self.size * self.size)
            if cell not in self.goals:
                return cell

    def reset(self, seed=None, options=None):
        if seed is not None:
            self._rng = random.Random(seed)
        self._cell = self._random_cell()
        return self._cell, {}

    def step(self, action):
        row, column = divmod(self._cell, self.size)
        d_row, d_column = MOVES[action]
        row = min(max(row + d_row, 0), self.size - 1)
        column = min(max(column + d_column, 0), self.size - 1)
        self._cell = row * self.size + column
        rewards = [1.0 if self._cell == goal else 0.0 for goal in self.goals]
        if any(rewards):
            self._cell = self._random_cell()
        return self._cell, rewards, False, False, {}


def serve_from_argv(env, argv, script):
    """Serves `env`; `argv` are chorus-actor flags (--domain 0 --steps 100000 ...)."""
    if len(argv) % 2 or not all(a.startswith("--") for a in argv[::2]):
        sys.exit("usage: %s [--FLAG VALUE]... (chorus-actor flags, e.g. --domain 0 --steps 100000)" % script)
    options = {flag[2:].replace("-", "_"): value for flag, value in zip(argv[::2], argv[1::2])}
    chorus.serve_actor(env, **options)


if __name__ == "__main__":
    serve_from_argv(GridEnv(), sys.argv[1:], "grid_env.py")
