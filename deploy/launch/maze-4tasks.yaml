# The distributed maze (paper §4.1): one actor with the switching behavior, one learner per
# goal task. Run: build/bin/chorus-launch deploy/launch/maze-4tasks.yaml [--set steps=N] [--progress 2]
# Variables (override with --set NAME=VALUE): domain, system (chorus-launch --system), profiles, out, steps, seed, flow, rate,
# behavior, mode, preset, eval_every, publish_every, log_level; built in: bin, source, name.
name: maze-4tasks
vars:
  steps: "300000"
  seed: "1"
  flow: lossless
  behavior: switching
  mode: offpolicy
  preset: recommended   # learner preset (chorus-learner --preset): paper | recommended
  rate: "0"
  max_lag: "300"   # lossless: behavior parameters at most this many steps old (0 = off)
  eval_every: "1000"
  publish_every: "100"   # fresher behavior parameters (any cadence keeps fixed + lossless bit-for-bit)
  log_level: info
stop_timeout: 15
processes:
  - name: "${task}"          # one learner per goal task
    for_each: {task: [goal0, goal1, goal2, goal3]}
    command: chorus-learner
    args: [--task, "${task}", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --eval-every, "${eval_every}",
           --mode, "${mode}", --preset, "${preset}", --publish-every, "${publish_every}", --out, "${out}/${task}",
           --log-level, "${log_level}"]
  - name: actor
    command: chorus-actor
    args: [--preset, "${preset}", --env, maze, --behavior, "${behavior}", --flow, "${flow}", --steps, "${steps}", --seed, "${seed}",
           --rate, "${rate}", --max-lag, "${max_lag}", --wait-learners, "4", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}",
           --out, "${out}/actor", --log-level, "${log_level}"]
