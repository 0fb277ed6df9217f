"""Multi-host test on one machine: a Fast DDS discovery server, the actor and learners each in
its own network namespace ("host"), joined by veth links to a bridge; UDP only, multicast off
(and dropped). Run by ctest: test_multihost.py TEST --bin DIR --work DIR --domain N --source DIR.
Exits 77 (skipped) when not root or without `ip netns`."""
import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "integration"))
import netlab  # noqa: E402
from chorus_processes import (Process, TestFailure, check, expect_exit, load_json, read_curves,  # noqa: E402
                              wait_for_log, wait_for_step)

EXIT_TIMEOUT = 120
DS_PORT = 11811
# Payload per step and learner of a maze TransitionBatch (observation, action, behavior
# probability: 8 bytes each; policy and version: 4 each; 4 rewards: 32): a floor for the bytes
# a learner's eth0 must have received.
BYTES_PER_STEP = 8 * 3 + 4 * 2 + 8 * 4


def learned(out, task, factor=2.0):
    """(first, last) exact goal rate of `task`; TestFailure unless it rose well above the start."""
    rows = [r for r in read_curves(os.path.join(out, "curves.csv")) if r[3] == task]
    check(len(rows) >= 2 and rows[0][4] == "exact_goal_rate", task + ": no exact goal-rate curve")
    first, last = float(rows[0][5]), float(rows[-1][5])
    check(last >= factor * first and last >= first + 10.0,
          "%s did not learn: goal rate %.2f at step %s -> %.2f at step %s" % (task, first, rows[0][2], last, rows[-1][2]))
    return first, last, int(rows[0][2])


class Run:
    """One test's lab, processes and outputs."""

    def __init__(self, args, lab):
        self.args, self.lab = args, lab
        self.processes = []
        self.plain = os.path.join(args.source, "deploy", "qos", "chorus-udp.xml")
        self.identities = None  # secure: directory made by make-identities
        os.makedirs(args.work, exist_ok=True)

    def make_identities(self, peers):
        """Identities actor and learner-TASK, confined to its task (deploy/security/make-identities
        --peers PEERS)."""
        self.identities = os.path.join(self.args.work, "identities")
        learners = ["learner-%s:learner:%s" % (t, t) for t in ("goal0", "goal2", "goal3")]
        p = subprocess.run([os.path.join(self.args.source, "deploy", "security", "make-identities"), "--out",
                            self.identities, "--peers", peers, "actor"] + learners, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, timeout=60)
        check(p.returncode == 0, "make-identities failed:\n" + p.stdout)

    def profiles(self, identity):
        """Profiles file of `identity`: its secure profile when identities exist, else chorus-udp.xml."""
        return os.path.join(self.identities, identity, "profiles.xml") if self.identities else self.plain

    def out(self, name):
        return os.path.join(self.args.work, "out", name)

    def start(self, host, name, argv, env=None):
        p = Process(self.args.work, name, self.lab.wrap(host, argv, env))
        self.processes.append(p)
        return p

    def discovery_server(self, host):
        """`fastdds discovery` (server id 0) listening on host's address; waits until it runs.
        Its server binary is started directly: killing the `fastdds` wrapper would orphan it."""
        server = shutil.which("fast-discovery-server") or "fastdds discovery"
        ds = self.start(host, "discovery", server.split() + ["-i", 0, "-l", self.lab.address(host), "-p", DS_PORT])
        wait_for_log(ds, r"Server is running", 20, "the discovery server running")
        return ds

    def client_env(self, ds_host):
        # The standard variable: a SIMPLE participant (chorus-udp.xml) becomes a client of server 0.
        return {"ROS_DISCOVERY_SERVER": "%s:%d" % (self.lab.address(ds_host), DS_PORT)} if ds_host else None

    def service(self, host, name, exe, args, ds_host):
        identity = "actor" if exe == "chorus-actor" else "learner-" + name  # learners are named by task
        argv = [os.path.join(self.args.bin, exe)] + [str(a) for a in args] + [
            "--profiles", self.profiles(identity), "--domain", self.args.domain]
        return self.start(host, name, argv, self.client_env(ds_host))

    def learner(self, host, task, ds_host, *extra):
        return self.service(host, task, "chorus-learner", ["--task", task, "--out", self.out(task),
                                                           "--status-period", 0.5] + list(extra), ds_host)

    def kill_all(self):
        for p in self.processes:
            if p.poll() is None:
                p.popen.kill()
            p.popen.wait()


def test_discovery_server(run):
    """DS + actor + 2 learners on 4 hosts; a 5th host's learner joins at runtime; all learn over
    the veth links; no multicast leaves any host."""
    for host in ["ds", "actor", "l0", "l2", "l3"]:
        run.lab.add_host(host)
    run.discovery_server("ds")
    learn_across_hosts(run, "ds")
    check_no_multicast(run)


def check_no_multicast(run):
    """No host tried to send RTPS multicast (the lab's nft counter of dropped UDP to 224/4 is 0
    on every host; without nft the test is skipped). Control: a multicast datagram sent from one
    host is counted, so a 0 means something."""
    drops = {h: run.lab.multicast_drops(h) for h in run.lab.hosts}
    print("multicast packets dropped per host: %s" % drops)
    check(all(d == 0 for d in drops.values()), "a host tried to send multicast: %s" % drops)
    host = sorted(run.lab.hosts)[0]
    netlab.run("ip", "netns", "exec", run.lab.ns(host), sys.executable, "-c",
               "import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); "
               "s.setsockopt(socket.IPPROTO_IP, socket.IP_MULTICAST_IF, socket.inet_aton('%s')); "
               "s.sendto(b'control', ('239.255.0.1', 7400))" % run.lab.address(host), check=False)
    control = run.lab.multicast_drops(host)
    check(control == 1, "control: a multicast datagram from %s counted %s times, expected 1" % (host, control))
    print("control: one multicast datagram sent from %s was counted" % host)


def test_secure_peers(run):
    """The same under DDS-Security (identities from make-identities). Fast DDS 2.9 has no
    secure discovery server, so discovery is unicast to the actor's host as initial peer;
    multicast stays dropped on every link."""
    for host in ["actor", "l0", "l2", "l3", "intruder"]:
        run.lab.add_host(host)
    run.make_identities(run.lab.address("actor"))
    # A participant without identity on a further host, pointed at the actor: it sees nothing.
    plain = os.path.join(run.args.work, "intruder.xml")
    with open(run.plain) as f, open(plain, "w") as g:
        g.write(f.read().replace("<builtin>", "<builtin><initialPeersList><locator><udpv4><address>%s</address>"
                                 "</udpv4></locator></initialPeersList>" % run.lab.address("actor"), 1))
    intruder = run.start("intruder", "intruder", [os.path.join(run.args.bin, "chorus-learner"), "--task", "goal1",
                                                  "--profiles", plain, "--domain", run.args.domain,
                                                  "--wait-timeout", 8])
    learn_across_hosts(run, None)
    expect_exit(intruder, 3, 30)
    print("a learner without identity on host intruder found no actor (exit 3)")
    check_no_multicast(run)


class VethCapture:
    """A capture (dumpcap) on the bridge side of one host's veth: what really crossed that link."""

    def __init__(self, run, host):
        ns, port = run.lab.bridge_port(host)
        self.path = os.path.join(run.args.work, "veth-%s.pcap" % host)
        self.p = Process(run.args.work, "dumpcap-" + host,
                         ["ip", "netns", "exec", ns, "dumpcap", "-i", port, "-f", "udp", "-w", self.path])
        run.processes.append(self.p)
        wait_for_log(self.p, r"Capturing on", 20, "dumpcap capturing")

    def stop(self):
        self.p.signal(signal.SIGINT)
        self.p.wait(30)

    def flow(self, src, dst):
        """(RTPS messages, IPv4 bytes) from address src to address dst in the capture."""
        def fields(display_filter, field):
            out = subprocess.run(["tshark", "-r", self.path, "-Y", display_filter, "-T", "fields", "-e", field],
                                 stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True, timeout=120).stdout
            return [int(v) for v in out.split() if v.isdigit()]
        pair = "ip.src==%s && ip.dst==%s" % (src, dst)
        return len(fields(pair + " && rtps", "frame.number")), sum(fields(pair, "ip.len"))


def learn_across_hosts(run, ds_host):
    """Actor on host actor, learners goal0 (l0) and goal2 (l2), then goal3 (l3) joining at
    runtime: all learn, and the bytes they learned from crossed their eth0."""
    lab = run.lab
    steps = 200000
    first = [run.learner("l0", "goal0", ds_host), run.learner("l2", "goal2", ds_host)]
    capture = VethCapture(run, "l0") if shutil.which("tshark") and shutil.which("dumpcap") else None
    before = {h: lab.counters(h) for h in lab.hosts}
    actor = run.service("actor", "actor", "chorus-actor",
                        ["--behavior", "switching", "--steps", steps, "--rate", 25000, "--wait-learners", 2,
                         "--seed", 7, "--out", run.out("actor"), "--status-period", 0.25], ds_host)
    joined_after = wait_for_step(actor, 30000, 60)
    late = run.learner("l3", "goal3", ds_host)
    wait_for_log(actor, r"task goal3 joined the schedule at step (\d+)", 30, "goal3 joining the schedule")
    expect_exit(actor, 0, EXIT_TIMEOUT)
    for p in first + [late]:
        expect_exit(p, 0, EXIT_TIMEOUT)
    after = {h: lab.counters(h) for h in lab.hosts}
    if capture:
        capture.stop()
    delta = {h: {k: after[h][k] - before[h][k] for k in after[h]} for h in lab.hosts}

    summary = load_json(os.path.join(run.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == steps, "actor did not complete %d steps" % steps)
    joins = [e for e in summary["schedule_events"] if e["event"] == "joined" and e["task"] == "goal3"]
    check(len(joins) == 1 and joins[0]["step"] >= joined_after, "goal3 join not recorded: %s" % summary["schedule_events"])
    for host, task in [("l0", "goal0"), ("l2", "goal2"), ("l3", "goal3")]:
        final = load_json(os.path.join(run.out(task), "final_params.json"))
        check(final["finished_by"] == "end_of_stream" and final["steps"] == steps,
              "%s: %s steps, finished by %s" % (task, final["steps"], final["finished_by"]))
        check(summary["steps_by_policy"].get(task, 0) > 0, "the actor never followed " + task)
        first_rate, last_rate, from_step = learned(run.out(task), task)
        consumed = steps - from_step if task == "goal3" else steps
        floor = BYTES_PER_STEP * consumed
        check(delta[host]["rx_bytes"] >= floor, "%s's eth0 received %d bytes, less than the %d of the %d steps it "
              "learned from" % (host, delta[host]["rx_bytes"], floor, consumed))
        print("%s on %s (%s): goal rate %.2f -> %.2f; eth0 rx %.1f MB (floor %.1f MB)" % (
            task, host, lab.address(host), first_rate, last_rate, delta[host]["rx_bytes"] / 1e6, floor / 1e6))
    check(delta["actor"]["tx_bytes"] >= sum(delta[h]["rx_bytes"] for h in ["l0", "l2", "l3"]) * 0.9,
          "the actor sent less than its learners received: %s" % delta)
    print("goal3 joined at step %d (host l3); actor eth0 tx %.1f MB" % (joins[0]["step"], delta["actor"]["tx_bytes"] / 1e6))
    if capture:
        messages, sent = capture.flow(lab.address("actor"), lab.address("l0"))
        check(messages > 0 and sent >= BYTES_PER_STEP * steps, "capture on l0's veth: %d RTPS messages, %d bytes from "
              "the actor (floor %d)" % (messages, sent, BYTES_PER_STEP * steps))
        print("capture on l0's veth (bridge side): %d RTPS messages, %.1f MB of IPv4 from the actor %s to %s" % (
            messages, sent / 1e6, lab.address("actor"), lab.address("l0")))
    if ds_host:
        check(delta[ds_host]["rx_packets"] > 0 and delta[ds_host]["tx_packets"] > 0,
              "no traffic to/from the discovery server")
        print("discovery server rx/tx %d/%d packets" % (delta[ds_host]["rx_packets"], delta[ds_host]["tx_packets"]))


def test_no_server(run):
    """Without a reachable discovery server (and no multicast) nothing matches: the learner
    gives up after its wait timeout (exit 3) - the discovery path above is the real one."""
    lab = run.lab
    for host in ["ds", "actor", "l0"]:
        lab.add_host(host)
    actor = run.service("actor", "actor", "chorus-actor", ["--steps", 0, "--rate", 1000, "--status-period", 0.25], "ds")
    wait_for_step(actor, 1, 30)
    lonely = run.learner("l0", "goal0", "ds", "--wait-timeout", 4)
    expect_exit(lonely, 3, 30)
    actor.signal(signal.SIGINT)
    expect_exit(actor, 0, 30)
    print("no server: the learner found no actor (exit 3), as it must")


TESTS = {"discovery_server": test_discovery_server, "secure_peers": test_secure_peers,
         "no_server": test_no_server}


def remove_stale_labs():
    """Namespaces of earlier runs killed before their clean-up (ctest timeout): remove them."""
    out = netlab.run("ip", "netns", "list", check=False)
    for line in out.splitlines():
        m = re.match(r"(chorus-(\d+)-\S+)", line)
        if m and not os.path.exists("/proc/" + m.group(2)):
            subprocess.run(["ip", "netns", "del", m.group(1)], stderr=subprocess.DEVNULL)


def main(tests=None):
    """Runs the test named by argv (one of `tests`, default this file's) in a fresh lab."""
    tests = tests or TESTS
    parser = argparse.ArgumentParser()
    parser.add_argument("test", choices=sorted(tests))
    parser.add_argument("--bin", required=True)
    parser.add_argument("--work", required=True)
    parser.add_argument("--domain", type=int, required=True)
    parser.add_argument("--source", required=True)
    args = parser.parse_args()
    why = netlab.unavailable()
    if why:
        print("SKIP %s: %s" % (args.test, why))
        return netlab.SKIP
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # run the clean-up below
    remove_stale_labs()
    start = time.monotonic()
    code = 1
    try:
        with netlab.Lab() as lab:
            run = Run(args, lab)
            try:
                tests[args.test](run)
                code = 0
            finally:
                run.kill_all()
    except netlab.Unavailable as e:
        print("SKIP %s: %s" % (args.test, e))
        return netlab.SKIP
    except (TestFailure, RuntimeError) as e:
        print("FAIL %s (%.1f s): %s" % (args.test, time.monotonic() - start, e))
        return 1
    print("PASS %s (%.1f s)" % (args.test, time.monotonic() - start))
    return code


if __name__ == "__main__":
    sys.exit(main())
