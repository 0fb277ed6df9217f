# The distributed crawler (paper §4.2): one actor stepping the Bullet crawling arm, learners for
# the two tasks "forward" and "backward". Needs a build with CHORUS_WITH_BULLET=ON.
# Run: build/bin/chorus-launch deploy/launch/crawler-2tasks.yaml [--set steps=N] [--progress 2]
name: crawler-2tasks
vars:
  steps: "200000"
  seed: "1"
  features: grid     # grid: the features with which both tasks learn (docs/learning.md)
  preset: recommended   # preset of the learners and the actor's behavior spread (--preset): paper | recommended
  flow: lossless
  behavior: switching
  rate: "0"
  max_lag: "300"   # lossless: behavior parameters at most this many steps old (0 = off)
  eval_every: "5000"
  publish_every: "100"
  eval_steps: "2000"
  log_level: info
stop_timeout: 15
processes:
  - name: "${task}"          # one learner per task
    for_each: {task: [forward, backward]}
    command: chorus-learner
    args: [--task, "${task}", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --eval-every, "${eval_every}",
           --eval-steps, "${eval_steps}", --preset, "${preset}", --publish-every, "${publish_every}", --out, "${out}/${task}", --log-level, "${log_level}"]
  - name: actor
    command: chorus-actor
    args: [--env, crawler, --features, "${features}", --behavior, "${behavior}", --flow, "${flow}",
           --steps, "${steps}", --seed, "${seed}", --rate, "${rate}", --max-lag, "${max_lag}", --wait-learners, "2",
           --preset, "${preset}",
           --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --out, "${out}/actor", --log-level, "${log_level}"]
