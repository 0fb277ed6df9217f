"""chorus: one behavior stream, many task learners (Kimura & Kobayashi's importance-sampling
policy gradient for continuing tasks, and an off-policy actor-critic), from Python.

- ``chorus.make("maze")`` / ``chorus.make("crawler", features="grid")``: the built-in
  environments with a Gymnasium-style API (``reset``, ``step``, spaces, ``task_names``).
- ``chorus.experiment(...)``: the in-process runner of ``chorus-experiment`` with every option
  and preset; NumPy curves plus the summary, equal to the command's numbers for the same seed.
- ``chorus.Learner(task, ...)``: a task learner you feed batches as arrays.
- ``chorus.serve_actor(env, domain=..., behavior=..., steps=...)``: your own environment (an
  object with Gymnasium-style ``reset``/``step`` and spaces) as the environment of a real
  chorus actor publishing over DDS; C++ ``chorus-learner`` processes learn from it.
- ``chorus.presets()`` and ``chorus.settings()``: the learner presets and settings.
"""
import json
import os
import sys
import tempfile

import numpy as np

from . import _core

__all__ = ["make", "experiment", "Learner", "serve_actor", "EnvironmentFailure", "Env", "Discrete", "Box", "presets", "settings", "InputError"]

InputError = _core.InputError


class Discrete:
    """A finite set of actions or states {0, ..., n - 1} (the Gymnasium ``Discrete`` idea)."""

    def __init__(self, n):
        self.n = int(n)
        self.shape = ()
        self.dtype = np.int64

    def contains(self, x):
        """True when ``x`` is an integer in [0, n)."""
        return isinstance(x, (int, np.integer)) and 0 <= int(x) < self.n

    def __repr__(self):
        return f"Discrete({self.n})"


class Box:
    """A box of real vectors, ``low <= x <= high`` element-wise (the Gymnasium ``Box`` idea)."""

    def __init__(self, low, high, shape):
        self.low = np.full(shape, low, dtype=np.float64)
        self.high = np.full(shape, high, dtype=np.float64)
        self.shape = tuple(shape)
        self.dtype = np.float64

    def contains(self, x):
        """True when ``x`` has this shape and lies inside the box."""
        x = np.asarray(x, dtype=np.float64)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape})"


def _env_options(env, maze=None, features="broad", crawler_config=None):
    options = _core.EnvOptions()
    options.env = env
    options.maze_file = os.fspath(maze) if maze is not None else ""
    options.features = features
    options.crawler_file = os.fspath(crawler_config) if crawler_config is not None else ""
    return options


class Env:
    """A chorus environment with a Gymnasium-style API: continuing (never terminated), one
    reward per task.

    ``obs, info = env.reset(seed=0)``; ``obs, rewards, terminated, truncated, info =
    env.step(action)`` where ``rewards[k]`` is task ``env.task_names[k]``'s reward. The maze's
    observation and action are integers (state, direction N E S W); the crawler's are arrays
    (joint angles and touch in [0, 1]; two commanded angles in [0, 1]).
    """

    metadata = {"render_modes": []}

    def __init__(self, env, maze=None, features="broad", crawler_config=None, seed=0):
        self.name = env
        self._config_text = _core.load_env_config(_env_options(env, maze, features, crawler_config))
        self._core = _core.Environment(env, self._config_text, int(seed))
        shape = self._core.shape
        self.task_names = list(shape.reward_names)
        self._discrete = shape.num_actions > 0
        if shape.num_states > 0:
            self.observation_space = Discrete(shape.num_states)
        else:
            self.observation_space = Box(0.0, 1.0, (shape.observation_dim,))
        if self._discrete:
            self.action_space = Discrete(shape.num_actions)
        else:
            self.action_space = Box(0.0, 1.0, (shape.action_dim,))

    @property
    def config_text(self):
        """The configuration text (the maze file), enough to build a copy."""
        return self._config_text

    def _observation(self):
        obs = self._core.observation()
        return int(obs[0]) if isinstance(self.observation_space, Discrete) else obs

    def reset(self, seed=None, options=None):
        """Starts again (from ``seed`` when given); returns ``(observation, info)``."""
        if seed is not None:
            self._core.reset(int(seed))
        return self._observation(), {}

    def step(self, action):
        """Performs ``action``; returns ``(obs, rewards, False, False, info)``."""
        if self._discrete and not self.action_space.contains(action):
            raise ValueError(f"action {action!r} is not in {self.action_space}")
        rewards = self._core.step(np.atleast_1d(np.asarray(action, dtype=np.float64)))
        return self._observation(), rewards, False, False, {}

    def __repr__(self):
        return f"<chorus.Env {self.name}: tasks {self.task_names}>"


try:  # Subclass gymnasium.Env only where gymnasium is installed (it is not in Debian).
    import gymnasium as _gymnasium

    Env = type("Env", (Env, _gymnasium.Env), {})
except ImportError:
    pass


def make(env, **kwargs):
    """Builds a chorus environment: ``make("maze", maze=PATH, seed=0)`` or
    ``make("crawler", features="grid", crawler_config=PATH, seed=0)``."""
    return Env(env, **kwargs)


def presets():
    """Every learner preset as ``{name: one-line summary}`` (the first is the default)."""
    return dict(_core.presets())


def settings():
    """Every learner setting as ``{name: help}``; pass them to experiment()/Learner() as
    keyword arguments with ``-`` written ``_`` (``critic_step=0.1``)."""
    return dict(_core.settings())


def _settings_text(kwargs):
    names = {name.replace("-", "_"): name for name in settings()}
    out = {}
    for key, value in kwargs.items():
        if key not in names:
            raise TypeError(f"unknown learner setting {key!r} (expected one of {', '.join(sorted(names))})")
        out[names[key]] = value if isinstance(value, str) else repr(value)
    return out


class Learner:
    """One task learner you feed batches of consecutive steps as arrays.

    ``Learner("goal0", env="maze", preset="recommended", alpha=0.02)``, or ``env=`` your own
    environment's object (its spaces and ``task_names``, as for serve_actor); then
    ``learner.consume(observations, actions, behavior_prob, rewards, behavior_policy)`` with one
    row per step (``rewards`` has one column per task) and read ``learner.theta``.
    """

    def __init__(self, task, env="maze", maze=None, features="broad", preset="paper", **learner_settings):
        if isinstance(env, str):
            text = _core.load_env_config(_env_options(env, maze, features))
        else:  # your own environment's object: its spaces choose the policy, as in serve_actor
            env, text = "python", json.dumps(_describe(env))
        names = list(_core.env_shape(env, text).reward_names)
        if task not in names:
            raise ValueError(f"task {task!r} is not a task of {env} (expected one of {', '.join(names)})")
        self.task = task
        self.options = _core.resolve_learner_options(_core.preset_scope(env, text), preset,
                                                     _settings_text(learner_settings))
        self._core = _core.Learner(env, text, names.index(task), len(names), self.options)

    def consume(self, observations, actions, behavior_prob, rewards, behavior_policy=None):
        """Learns from the steps in order (each row one step; ``behavior_prob`` is the behavior's
        probability of the action, or its density for Box actions; ``behavior_policy`` defaults
        to -1, the initial policy)."""
        behavior_prob = np.asarray(behavior_prob, dtype=np.float64).reshape(-1)
        if behavior_policy is None:
            behavior_policy = np.full(behavior_prob.shape, -1, dtype=np.int32)
        self._core.consume(np.asarray(observations, dtype=np.float64), np.asarray(actions, dtype=np.float64),
                           behavior_prob, np.asarray(rewards, dtype=np.float64),
                           np.asarray(behavior_policy, dtype=np.int32))

    @property
    def theta(self):
        """The parameters θ as a NumPy array (a copy)."""
        return self._core.theta

    @theta.setter
    def theta(self, value):
        self._core.theta = np.asarray(value, dtype=np.float64)

    def probability(self, observation, action):
        """π(action | observation) under the current θ (a density for Box actions)."""
        return self._core.probability(np.atleast_1d(np.asarray(observation, dtype=np.float64)),
                                      np.atleast_1d(np.asarray(action, dtype=np.float64)))

    @property
    def counters(self):
        """Steps seen, trained, skipped, trace resets, non-finite updates."""
        return self._core.counters

    @property
    def variant(self):
        """One-line description of the learner's options."""
        return self._core.variant


def _progress_bar(enabled):
    if not enabled:
        return lambda done, total: None
    state = {"last": -1}

    def show(done, total):
        percent = int(100 * done / total) if total else 100
        if percent != state["last"]:
            state["last"] = percent
            bar = "#" * (percent // 4)
            sys.stderr.write(f"\rchorus.experiment [{bar:<25}] {percent:3d}% ({done}/{total} steps)")
            if done >= total:
                sys.stderr.write("\n")
            sys.stderr.flush()

    return show


def _option_text(value):
    """An experiment option's value as the command line spells it."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):
        return ",".join(str(v) for v in value)
    if isinstance(value, float):
        return repr(value)
    return os.fspath(value) if isinstance(value, os.PathLike) else str(value)


def experiment(preset="paper", progress=True, task_settings=None, **options):
    """Runs chorus-experiment in process and returns its results.

    Every chorus-experiment option is a keyword argument (``--eval-every`` is ``eval_every``;
    a list such as ``methods`` may be a list or a comma-separated string), and every learner
    setting too (``critic_step=0.1``). Returns a dict: ``steps`` (evaluation steps),
    ``curves[method][task]`` (an array trials x evaluations), ``metric``, ``summary``
    (summary.json as a dict: config, means, standard deviations and the optimum where known)
    and ``out`` (the directory holding curves.csv, summary.json and final_params.json; a
    temporary one unless ``out`` is given). The numbers equal the command's for the same seed,
    bit for bit. ``task_settings`` gives one task's learner its own settings, as the command's
    ``--task-setting``: ``{"forward": {"alpha": 0.009}}``.
    """
    known = {key for key, _help, _default in _core.experiment_fields()}
    given, learner_settings = [], {}
    for key, value in options.items():
        if key in known:
            if value is not None:
                given.append((key, _option_text(value)))
        else:
            learner_settings[key] = value
    setting_names = {name.replace("-", "_") for name in settings()}
    for key in learner_settings:
        if key not in setting_names:
            raise TypeError(f"unknown option {key!r}: neither a chorus-experiment option ({', '.join(sorted(known))})"
                            f" nor a learner setting ({', '.join(sorted(setting_names))})")
    if "out" not in options or options["out"] is None:
        given.append(("out", tempfile.mkdtemp(prefix="chorus-experiment-")))
    own = {task: _settings_text(values) for task, values in (task_settings or {}).items()}
    rows, config_text = _core.experiment(given, preset, _settings_text(learner_settings), own, _progress_bar(progress))
    config = json.loads(config_text)
    directory = config["out"]
    with open(os.path.join(directory, "summary.json")) as handle:
        summary = json.load(handle)
    eval_steps_list = sorted({r[2] for r in rows})
    index = {s: i for i, s in enumerate(eval_steps_list)}
    curves = {}
    for method, trial, step, task, _metric, value in rows:
        table = curves.setdefault(method, {}).setdefault(task, np.full((config["trials"], len(eval_steps_list)), np.nan))
        table[trial, index[step]] = value
    metric = rows[0][4] if rows else ""
    return {"steps": np.array(eval_steps_list), "curves": curves, "metric": metric, "summary": summary,
            "out": directory}


experiment.__doc__ += "\n    Options (keyword: default — meaning):\n\n" + "\n".join(
    f"    ``{key}``: {default} — {help_text}" for key, help_text, default in _core.experiment_fields())


class EnvironmentFailure(RuntimeError):
    """Raised by serve_actor when the environment failed (an exception in ``reset``/``step``,
    or a result of the wrong type or shape); the actor had ended its stream cleanly first."""


def _box_bounds(space, shape):
    """A Box action space's bounds as two lists (finite, low < high), or a ValueError naming it."""
    try:
        low = np.broadcast_to(np.asarray(space.low, dtype=np.float64), shape).ravel()
        high = np.broadcast_to(np.asarray(space.high, dtype=np.float64), shape).ravel()
    except (AttributeError, TypeError, ValueError):
        raise ValueError(f"action_space {space!r}: a Box action space needs low and high bounds of its shape "
                         f"{tuple(shape)}") from None
    if not (np.all(np.isfinite(low)) and np.all(np.isfinite(high)) and np.all(low < high)):
        raise ValueError(f"action_space {space!r}: continuous actions need finite bounds with low < high in every "
                         f"dimension (the policy's mean stays inside them), not low {low.tolist()}, high {high.tolist()}")
    return low.tolist(), high.tolist()


def _space_description(space, what):
    if space is None:
        raise TypeError(f"the environment has no {what}: give it a Discrete (with .n) or a Box (with .shape)")
    if hasattr(space, "n"):
        if int(getattr(space, "start", 0)) != 0:
            raise ValueError(f"{what} {space!r}: a Discrete space must start at 0")
        return {"discrete": int(space.n)}
    if hasattr(space, "shape"):
        shape = [int(d) for d in space.shape]
        if what != "action_space":
            return {"box": shape}
        low, high = _box_bounds(space, shape)
        return {"box": shape, "low": low, "high": high}
    raise TypeError(f"{what} {space!r} is neither a Discrete (with .n) nor a Box (with .shape)")


def _describe(env):
    for method in ("reset", "step"):
        if not callable(getattr(env, method, None)):
            raise TypeError(f"{type(env).__name__} has no {method}() method (an environment needs reset and step)")
    return {"name": type(env).__name__,
            "observation": _space_description(getattr(env, "observation_space", None), "observation_space"),
            "action": _space_description(getattr(env, "action_space", None), "action_space"),
            "tasks": [str(t) for t in getattr(env, "task_names", ["reward"])]}


def _actor_flags():
    from . import _actor
    return dict(_actor.flags())


_ENV_FLAGS = ("--env", "--maze", "--features", "--crawler-config")  # the object passed is the environment


def serve_actor(env, log_level="info", **options):
    """Runs a chorus actor whose environment is ``env``, in this process, publishing over DDS
    exactly as ``chorus-actor`` does (EnvSpec, TransitionBatch with behavior probabilities,
    ActorStatus, EndOfStream; it follows the learners' PolicyParams). Returns a dict with
    ``exit_code`` once the stream has ended.

    ``env`` is any object with ``reset(seed=...) -> (obs, info)``, ``step(action) -> (obs,
    rewards, terminated, truncated, info)``, ``observation_space`` and ``action_space``, and
    ``task_names`` (one name per reward; default ``["reward"]``). Supported spaces: a Discrete
    observation (a state index) or a flat Box observation (a feature vector), with Discrete
    actions (the learners use a softmax policy) or a flat Box action space with finite bounds
    (a linear-Gaussian policy; ``step`` receives the sample clipped into the box, a float64
    array). Rewards: one number per task. An episode's end resets ``env`` (chorus tasks are
    continuing). Options are chorus-actor's flags as keywords (``--wait-learners 2`` is
    ``wait_learners=2``), see ``chorus.actor_options()``. Raises EnvironmentFailure when ``env``
    fails (after ending the stream), ValueError for bad options or unsupported spaces,
    TypeError for an unknown keyword; Ctrl-C stops the actor cleanly and raises
    KeyboardInterrupt.
    """
    from . import _actor
    flags = _actor_flags()
    args = []
    for key, value in options.items():
        flag = "--" + key.replace("_", "-")
        if flag not in flags or flag in _ENV_FLAGS:
            names = ", ".join(f[2:].replace("-", "_") for f in flags if f not in _ENV_FLAGS)
            raise TypeError(f"serve_actor() got an unexpected keyword argument {key!r} (expected one of: {names})")
        args += [flag, value if isinstance(value, str) else repr(value)]
    description = json.dumps(_describe(env))
    _actor.describe(description)  # unsupported spaces: a ValueError before anything starts
    result = _actor.serve(env, description, args, log_level)
    if result["failure"] is not None:
        raise EnvironmentFailure(result["failure"])
    return result


def actor_options():
    """Every serve_actor option as ``{keyword: help}`` (chorus-actor's flags)."""
    return {f[2:].replace("-", "_"): h for f, h in _actor_flags().items() if f not in _ENV_FLAGS}
