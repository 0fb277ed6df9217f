# A fleet (docs/fleet.md): three maze actors (robots), each its own process with its own actor id,
# seed and schedule, at a robot's pace (--rate), and one learner per goal task, all in one named
# system. Each learner learns every actor of the system, each actor's stream with its own traces
# (FleetLearner, docs/fleet.md), and publishes θ to every actor.
# Run: build/bin/chorus-launch deploy/launch/maze-fleet.yaml [--set steps=N] [--system NAME]
# Variables (override with --set NAME=VALUE): domain, system, profiles, out, steps, seed, rate,
# flow, preset, wait_learners, log_level; built in: bin, source, name.
name: maze-fleet
vars:
  system: fleet
  steps: "200000"   # per actor
  seed: "1"         # actor R uses seed ${seed}${R}
  rate: "2000"      # steps per second per actor: a robot's pace
  flow: realtime    # lossless would make every actor wait for the slowest learner
  preset: recommended
  # Each actor waits for the four learners' first parameters (every learner publishes to every actor).
  wait_learners: "4"
  eval_every: "1000"
  publish_every: "100"
  log_level: info
stop_timeout: 15
processes:
  - name: "${task}"          # one learner per goal task
    for_each: {task: [goal0, goal1, goal2, goal3]}
    command: chorus-learner
    args: [--task, "${task}", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}",
           --eval-every, "${eval_every}", --preset, "${preset}", --publish-every, "${publish_every}",
           --out, "${out}/${task}", --log-level, "${log_level}"]
  - name: "robot${robot}"    # three actors: ids 1, 2, 3
    for_each: {robot: ["1", "2", "3"]}
    command: chorus-actor
    args: [--preset, "${preset}", --env, maze, --actor-id, "${robot}", --behavior, switching, --flow, "${flow}", --steps, "${steps}",
           --seed, "${seed}${robot}", --rate, "${rate}", --wait-learners, "${wait_learners}", --domain, "${domain}",
           --system, "${system}", --profiles, "${profiles}", --out, "${out}/robot${robot}",
           --log-level, "${log_level}"]
