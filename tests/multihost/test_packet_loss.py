"""10% random packet loss between the actor and its learners (issue 7): each on its own
network namespace "host" (tests/multihost/netlab.py), UDP only (deploy/qos/chorus-udp.xml),
discovery through a Fast DDS discovery server, and on every learner host an nftables rule
dropping one UDP packet in ten at random to and from the actor (`numgen random mod 10`).
lossless: every learner still gets every transition exactly once, in order (zero gaps), and
with the fixed behavior its θ and curve equal chorus-experiment's bit for bit. realtime: the
losses are seen as sequence gaps, counted, and the trace reset. discovery: 40% of the packets
to and from the discovery server lost: no learner is dropped at its lease (its announcements
are frequent enough), so none misses a step.
Run by ctest: test_packet_loss.py TEST --bin DIR --work DIR --domain N --source DIR; exits 77
(skipped) when not root or without `ip netns` / nft."""
import math
import os
import re
import shutil
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import netlab  # noqa: E402
import test_multihost  # noqa: E402
from test_multihost import EXIT_TIMEOUT, Process, check, expect_exit, load_json, read_curves  # noqa: E402

LOSS_PERCENT = 10
DISCOVERY_LOSS_PERCENT = 40


def lossy_lab(run, tasks, peer="actor", percent=LOSS_PERCENT):
    """Hosts ds (discovery server), actor and one learner host per task, whose links to `peer`
    lose `percent` % of the UDP packets at random, both ways. Returns {task: host}."""
    lab = run.lab
    for name in ["ds", "actor"]:
        lab.add_host(name)
    hosts = {t: "l" + t[len("goal"):] for t in tasks}
    for h in hosts.values():
        lab.add_host(h)
    address = lab.address(peer)
    rules = ("table inet chorus_loss {\n"
             " chain in { type filter hook input priority 0; ip saddr %s meta l4proto udp "
             "numgen random mod 100 < %d counter drop; }\n"
             " chain out { type filter hook output priority 0; ip daddr %s meta l4proto udp "
             "numgen random mod 100 < %d counter drop; }\n}\n") % (address, percent, address, percent)
    for h in hosts.values():
        netlab.run("ip", "netns", "exec", lab.ns(h), "nft", "-f", "-", stdin=rules)
    run.discovery_server("ds")
    return hosts


def dropped(run, host):
    """UDP packets the loss rules of `host` dropped: (from the peer, to the peer)."""
    out = netlab.run("ip", "netns", "exec", run.lab.ns(host), "nft", "list", "table", "inet", "chorus_loss")
    counts = [int(n) for n in re.findall(r"counter packets (\d+)", out)]
    check(len(counts) == 2, "cannot read the loss counters of %s:\n%s" % (host, out))
    return counts[0], counts[1]


def packets(run, host):
    c = run.lab.counters(host)
    return c["rx_packets"], c["tx_packets"]


def report_loss(run, hosts, peer="actor"):
    """Prints and checks each learner host's drops (it really lost packets to and from `peer`)."""
    for task, h in hosts.items():
        got, sent = dropped(run, h)
        rx, tx = packets(run, h)
        check(got > 0 and sent > 0, "%s: no packet dropped (%d in, %d out)" % (h, got, sent))
        print("%s (%s): dropped %d of the packets from the %s and %d of those to it (eth0 rx %d, tx %d "
              "packets)" % (h, task, got, peer, sent, rx, tx))


def start(run, tasks, learner_args, actor_args, peer="actor", percent=LOSS_PERCENT):
    """The lossy lab, a learner per task on its host and the actor (its summary in out/actor):
    ({task: host}, [learner processes], actor process)."""
    hosts = lossy_lab(run, tasks, peer, percent)
    learners = [run.learner(h, t, "ds", *learner_args) for t, h in hosts.items()]
    actor = run.service("actor", "actor", "chorus-actor", actor_args + [
        "--wait-learners", len(tasks), "--out", run.out("actor"), "--status-period", 0.5], "ds")
    return hosts, learners, actor


def test_lossless(run):
    """fixed + lossless over lossy links: zero gaps, every step once, θ = chorus-experiment's."""
    tasks = ["goal0", "goal3"]
    seed, steps = 13, 100000
    hosts, learners, actor = start(run, tasks, ["--eval-every", 1000], [
        "--behavior", "fixed", "--flow", "lossless", "--steps", steps, "--seed", seed])
    reference = Process(run.args.work, "experiment", [str(a) for a in [
        os.path.join(run.args.bin, "chorus-experiment"), "--env", "maze", "--methods", "fixed", "--trials", 1,
        "--seed", seed, "--steps", steps, "--eval-every", 1000, "--out", run.out("experiment"), "--quiet"]])
    run.processes.append(reference)
    expect_exit(reference, 0, EXIT_TIMEOUT)
    expect_exit(actor, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(run.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == steps, "actor: %s" % summary)
    expected = load_json(os.path.join(run.out("experiment"), "final_params.json"))["fixed"]["0"]
    expected_rows = read_curves(os.path.join(run.out("experiment"), "curves.csv"))
    for t in tasks:
        final = load_json(os.path.join(run.out(t), "final_params.json"))
        c = final["counters"]
        check(final["finished_by"] == "end_of_stream" and final["steps"] == steps, "%s: %s at step %s" % (
            t, final["finished_by"], final["steps"]))
        check(c["gaps"] == 0 and c["steps_missed"] == 0 and c["duplicates"] == 0 and c["bad_batches"] == 0
              and c["transitions_seen"] == steps and c["trace_resets"] == 0, "%s lost or repeated steps: %s" % (t, c))
        want = [e["theta"] for e in expected if e["task"] == int(t[len("goal"):])]
        check(len(want) == 1 and [x.hex() for x in final["theta"]] == [x.hex() for x in want[0]],
              "%s: θ differs from chorus-experiment's" % t)
        rows = read_curves(os.path.join(run.out(t), "curves.csv"))
        check(rows == [r for r in expected_rows if r[3] == t], "%s: curve differs from chorus-experiment's" % t)
        print("%s: %d steps, each once and in order (0 gaps, 0 duplicates); θ and %d curve rows = chorus-experiment's"
              % (t, c["transitions_seen"], len(rows)))
    report_loss(run, hosts)
    print("actor: %d steps in %.1f s over the lossy links (%.0f steps/s), %d write timeouts" % (
        steps, summary["seconds"], summary["steps_per_second"], summary["write_failures"]))


def test_realtime(run):
    """realtime (best effort) over lossy links: the lost batches are gaps, counted, trace reset."""
    tasks = ["goal0", "goal1"]
    steps, rate = 100000, 20000
    hosts, learners, actor = start(run, tasks, ["--end-grace", 2], [
        "--behavior", "switching", "--flow", "realtime", "--steps", steps, "--rate", rate, "--seed", 14])
    expect_exit(actor, 0, EXIT_TIMEOUT)
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(run.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == steps, "actor: %s" % summary)
    for t, p in zip(tasks, learners):
        final = load_json(os.path.join(run.out(t), "final_params.json"))
        c = final["counters"]
        check(final["finished_by"].startswith("end_of_stream"), "%s finished by %s" % (t, final["finished_by"]))
        check(c["gaps"] >= 1 and c["steps_missed"] > 0 and c["trace_resets"] >= c["gaps"],
              "%s: losses not seen as gaps: %s" % (t, c))
        check(0 < c["transitions_seen"] and c["transitions_seen"] + c["steps_missed"] <= steps and c["duplicates"] == 0,
              "%s: counters do not add up to the stream: %s" % (t, c))
        check(all(math.isfinite(x) for x in final["theta"]), t + ": θ not finite")
        # The same counters reach the status topic and the log.
        check(re.search(r"sequence gaps \(\d+ steps missed\) since the last report; trace reset", p.text()),
              t + ": no gap warning in the log")
        print("%s: %d of %d steps received, %d gaps (%d steps missed, %.1f%%), %d trace resets" % (
            t, c["transitions_seen"], steps, c["gaps"], c["steps_missed"], 100.0 * c["steps_missed"] / steps,
            c["trace_resets"]))
    report_loss(run, hosts)
    print("actor: %d steps in %.2f s (nominal %.1f s), longest write %.4f s" % (
        steps, summary["seconds"], steps / rate, summary["max_write_seconds"]))


def test_discovery(run):
    """lossless, 40% of the packets to and from the discovery server lost for the whole run: the
    server hears each learner often enough within its lease (4 s), so it never drops one, the
    actor never leaves a task, and every learner gets every step. With one announcement a second
    (deploy/qos before) three or four lost in a row were enough: the learner was dropped, joined
    again a second later and missed the steps written meanwhile (tools/chaos, docs/reliability.md)."""
    tasks = ["goal0", "goal1"]
    steps, rate = 150000, 5000
    hosts, learners, actor = start(run, tasks, [], [
        "--behavior", "switching", "--flow", "lossless", "--steps", steps, "--rate", rate, "--seed", 16],
        peer="ds", percent=DISCOVERY_LOSS_PERCENT)
    expect_exit(actor, 0, EXIT_TIMEOUT)
    summary = load_json(os.path.join(run.out("actor"), "actor.json"))
    check(summary["completed"] and summary["steps"] == steps, "actor: %s" % summary)
    left = [e for e in summary["schedule_events"] if e["event"] == "left"]
    check(not left, "the actor dropped a learner at its lease: %s" % left)  # before waiting for a lost one
    for p in learners:
        expect_exit(p, 0, EXIT_TIMEOUT)
    for t in tasks:
        final = load_json(os.path.join(run.out(t), "final_params.json"))
        c = final["counters"]
        check(final["finished_by"] == "end_of_stream" and final["steps"] == steps, "%s: %s at step %s" % (
            t, final["finished_by"], final["steps"]))
        check(c["gaps"] == 0 and c["steps_missed"] == 0 and c["transitions_seen"] == steps,
              "%s missed steps: %s" % (t, c))
        print("%s: all %d steps, 0 gaps" % (t, steps))
    report_loss(run, hosts, "ds")
    print("actor: %d steps in %.1f s, no task left the schedule" % (steps, summary["seconds"]))


TESTS = {"lossless": test_lossless, "realtime": test_realtime, "discovery": test_discovery}

if __name__ == "__main__":
    if not shutil.which("nft") and netlab.unavailable() is None:
        print("SKIP: no nft (nftables) to drop packets")
        sys.exit(netlab.SKIP)
    sys.exit(test_multihost.main(TESTS))
