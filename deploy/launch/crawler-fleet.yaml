# A crawler fleet (docs/fleet.md): three Bullet crawling arms (robots), each its own actor process
# with its own actor id, seed and schedule, at a robot's pace (--rate), and one learner per task
# (forward, backward), all in one named system. Each learner learns every robot's stream with its
# own traces (FleetLearner) and publishes θ to every robot.
# Run: build/bin/chorus-launch deploy/launch/crawler-fleet.yaml [--set steps=N] [--system NAME]
# Variables (override with --set NAME=VALUE): domain, system, profiles, out, steps, seed, rate,
# features, flow, preset, eval_every, log_level; built in: bin, source, name.
name: crawler-fleet
vars:
  system: crawlers
  steps: "40000"    # per robot
  seed: "1"         # robot R uses seed ${seed}${R}
  rate: "1000"      # steps per second per robot
  features: grid
  flow: lossless    # every robot waits for the slowest learner; in realtime a learner busy with its
                    # evaluation rollouts misses steps (gaps) at 3 x 1000 steps/s on 2 cores
  preset: recommended
  eval_every: "4000"
  log_level: info
stop_timeout: 30
processes:
  - name: "${task}"          # one learner per crawler task
    for_each: {task: [forward, backward]}
    command: chorus-learner
    args: [--task, "${task}", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}",
           --eval-every, "${eval_every}", --preset, "${preset}", --out, "${out}/${task}", --log-level, "${log_level}"]
  - name: "robot${robot}"    # three crawlers: ids 1, 2, 3
    for_each: {robot: ["1", "2", "3"]}
    command: chorus-actor
    args: [--preset, "${preset}", --env, crawler, --features, "${features}", --actor-id, "${robot}", --behavior, switching,
           --flow, "${flow}", --steps, "${steps}", --seed, "${seed}${robot}", --rate, "${rate}",
           --wait-learners, "2", --domain, "${domain}", --system, "${system}", --profiles, "${profiles}",
           --out, "${out}/robot${robot}", --log-level, "${log_level}"]
