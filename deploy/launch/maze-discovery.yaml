# The distributed maze without multicast: chorus-launch starts a Fast DDS discovery server
# first (fast-discovery-server, from fastdds-tools), waits until it listens, gives every
# process ROS_DISCOVERY_SERVER=${ds_address}:${ds_port} (a UDP-only chorus-udp.xml participant
# then becomes a client of the server) and stops the server last.
# Run: build/bin/chorus-launch deploy/launch/maze-discovery.yaml [--set steps=N] [--set ds_port=P]
# Variables: domain, system, profiles, out, steps, seed, ds_address, ds_port, eval_every, log_level;
# built in: bin, source, name, discovery_server (= ADDRESS:PORT of the server).
name: maze-discovery
vars:
  steps: "100000"
  seed: "1"
  ds_address: 127.0.0.1   # the server's address: one every host can reach
  ds_port: "11811"
  profiles: ${data}/qos/chorus-udp.xml
  eval_every: "1000"
  log_level: info
stop_timeout: 15
discovery_server:
  id: 0
  address: ${ds_address}
  port: ${ds_port}
  ready_timeout: 10
processes:
  - name: goal0
    command: chorus-learner
    args: [--task, goal0, --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --eval-every, "${eval_every}",
           --out, "${out}/goal0", --log-level, "${log_level}"]
  - name: goal2
    command: chorus-learner
    args: [--task, goal2, --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --eval-every, "${eval_every}",
           --out, "${out}/goal2", --log-level, "${log_level}"]
  - name: actor
    command: chorus-actor
    args: [--env, maze, --behavior, switching, --steps, "${steps}", --seed, "${seed}", --wait-learners, "2",
           --domain, "${domain}", --system, "${system}", --profiles, "${profiles}", --out, "${out}/actor", --log-level, "${log_level}"]
