# maze-4tasks with chorus-record: the actor's streams go to MCAP files in ${out}/recording
# (docs/recording.md), so a task learner started later can learn everything the robot did
# (chorus-learner --history ${out}/recording [--offline]). The actor waits for 5 readers of its
# transitions (the 4 learners and the recorder), so the recording starts at step 0.
# Run: build/bin/chorus-launch deploy/launch/maze-4tasks-recorded.yaml [--set steps=N]
# Variables: as maze-4tasks.yaml (system included), plus compression (zstd | lz4 | none) and flush_every (s).
name: maze-4tasks-recorded
vars:
  steps: "300000"
  seed: "1"
  flow: lossless
  behavior: switching
  mode: offpolicy
  preset: recommended
  rate: "0"
  max_lag: "300"
  eval_every: "1000"
  publish_every: "100"
  compression: zstd
  flush_every: "1"
  log_level: info
stop_timeout: 15
processes:
  - name: recorder
    command: chorus-record
    args: [--domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --out, "${out}/recording", --until-end,
           --compression, "${compression}", --flush-every, "${flush_every}"]
  - name: "${task}"
    for_each: {task: [goal0, goal1, goal2, goal3]}
    command: chorus-learner
    args: [--task, "${task}", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --eval-every, "${eval_every}",
           --mode, "${mode}", --preset, "${preset}", --publish-every, "${publish_every}", --out, "${out}/${task}",
           --log-level, "${log_level}"]
  - name: actor
    command: chorus-actor
    args: [--preset, "${preset}", --env, maze, --behavior, "${behavior}", --flow, "${flow}", --steps, "${steps}", --seed, "${seed}",
           --rate, "${rate}", --max-lag, "${max_lag}", --wait-learners, "5", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}",
           --out, "${out}/actor", --log-level, "${log_level}"]
