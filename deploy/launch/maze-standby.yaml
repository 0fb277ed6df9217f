# A hot-standby learner (docs/distributed.md "Systems on one domain, and hot standby"): task goal0
# has a primary (ownership strength 2, checkpointed) and a standby (strength 1) that learns from
# the same stream (from when it joined: the actor waits for 2 tasks, not for the standby) and acts
# only while the primary is gone; goal1 has one learner.
# Run: build/bin/chorus-launch deploy/launch/maze-standby.yaml [--set steps=N] [--system NAME]
# Variables (override with --set NAME=VALUE): domain, system, profiles, out, steps, seed, rate,
# log_level; built in: bin, source, name.
name: maze-standby
vars:
  steps: "300000"
  seed: "1"
  rate: "0"
  log_level: info
stop_timeout: 15
processes:
  - name: goal0
    command: chorus-learner
    args: [--task, goal0, --ownership-strength, "2", --checkpoint, "${out}/goal0.ckpt", --domain, "${domain}",
           --system, "${system}", --profiles, "${profiles}", --publish-every, "100", --out, "${out}/goal0",
           --log-level, "${log_level}"]
  - name: goal0-standby
    command: chorus-learner
    args: [--task, goal0, --ownership-strength, "1", --domain, "${domain}", --system, "${system}",
           --profiles, "${profiles}", --publish-every, "100", --out, "${out}/goal0-standby", --log-level, "${log_level}"]
  - name: goal1
    command: chorus-learner
    args: [--task, goal1, --domain, "${domain}", --system, "${system}", --profiles, "${profiles}",
           --publish-every, "100", --out, "${out}/goal1", --log-level, "${log_level}"]
  - name: actor
    command: chorus-actor
    args: [--env, maze, --behavior, switching, --steps, "${steps}", --seed, "${seed}", --rate, "${rate}",
           --max-lag, "300", --wait-learners, "2", --domain, "${domain}", --system, "${system}",
           --profiles, "${profiles}", --out, "${out}/actor", --log-level, "${log_level}"]
