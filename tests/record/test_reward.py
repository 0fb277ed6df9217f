"""Process-level tests of tasks the actor never had (chorus-learner --reward EXPR) over real
DDS and real MCAP files (one domain per test): a reward expression learned from a recording is
checked against a hand computation on that recording (decoded here, independently of chorus),
an expression equal to a built-in task learns that task's θ bit for bit, bad expressions exit
2 naming the position and the signal, and a learner of a new goal learns live and from
--history while the actor adds the new task to its schedule.
Run by ctest: test_reward.py TEST --bin DIR --work DIR --domain N --source DIR."""
import os
import statistics
import struct
import zlib
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "integration"))
from chorus_processes import check, expect_exit, load_json, main, read_curves, wait_for_log, wait_for_step  # noqa: E402
from test_history import live_recording, offline, record_run, same_learning  # noqa: E402
from test_record import actor, files_of, learner  # noqa: E402

EXIT_TIMEOUT = 120
median = statistics.median
FAR_GOAL = "100 * (state == 17 && action == 1)"  # 17 E: the right-hand dead end, far from the four goals
ENTER_FAR = "100 * (next_state == 17 && state != 17)"  # entering 17 (the best policy walks in and out)


def maze_goal_expression(source, task):
    """The built-in task `task` of the shipped maze as an expression, from its goal lines."""
    events = []
    with open(os.path.join(source, "deploy", "envs", "kimura24.maze")) as f:
        for line in f:
            words = line.split()
            if len(words) == 4 and words[0] == "goal" and int(words[1]) == task:
                events.append("(state == %s && action == %d)" % (words[2], "NESW".index(words[3])))
    check(events, "no goal line of task %d" % task)
    return "100 * (%s)" % " || ".join(events)


def mcap_messages(path, topic):
    """Payloads of `topic`'s messages in an uncompressed MCAP file (the spec's records, read here)."""
    data = open(path, "rb").read()
    check(data[:8] == b"\x89MCAP0\r\n", path + ": not MCAP")
    channels, out = {}, []

    def records(buf, pos, end):
        while pos + 9 <= end:
            op, length = buf[pos], struct.unpack_from("<Q", buf, pos + 1)[0]
            yield op, buf[pos + 9:pos + 9 + length]
            pos += 9 + length

    def handle(op, body):
        if op == 0x04:  # Channel: id u16, schema u16, topic string
            cid, _, tlen = struct.unpack_from("<HHI", body, 0)
            channels[cid] = body[8:8 + tlen].decode()
        elif op == 0x05:  # Message: channel u16, sequence u32, log_time u64, publish_time u64, data
            if channels.get(struct.unpack_from("<H", body, 0)[0]) == topic:
                out.append(body[22:])
        elif op == 0x06:  # Chunk: 3 x u64, crc u32, compression string, records (u64 length)
            clen = struct.unpack_from("<I", body, 28)[0]
            check(clen == 0, path + ": a compressed chunk (record with --compression none)")
            pos = 32 + clen
            rlen = struct.unpack_from("<Q", body, pos)[0]
            for inner in records(body, pos + 8, pos + 8 + rlen):
                handle(*inner)

    for op, body in records(data, 8, len(data) - 8):
        handle(op, body)
    return out


class Cdr:
    """Little-endian XCDR1 after the 4-byte encapsulation header (alignment from its end)."""

    def __init__(self, payload):
        check(payload[:2] == b"\x00\x01", "not little-endian CDR")
        self.buf, self.pos = payload[4:], 0

    def take(self, fmt, size):
        self.pos += (-self.pos) % size
        value = struct.unpack_from("<" + fmt, self.buf, self.pos)
        self.pos += struct.calcsize("<" + fmt)
        return value

    def seq(self, fmt, size):
        n = self.take("I", 4)[0]
        if n == 0:
            return ()
        return self.take("%d%s" % (n, fmt), size)


def encoded_strings(names):
    """Bytes of a CDR sequence<string> `names` starting at a 4-aligned offset."""
    out = struct.pack("<I", len(names))
    for name in names:
        out += b"\0" * ((-len(out)) % 4) + struct.pack("<I", len(name) + 1) + name.encode() + b"\0"
    return out


def older_build_copy(src, dst):
    """`src` (uncompressed) as a build before raw signals would have written it: EnvSpec without
    its signal names, batches without their signals. Written up to the last chunk (like a killed
    recorder's file: no summary), chunk CRCs recomputed; returns the steps it holds."""
    data = open(src, "rb").read()
    out, channels, steps = bytearray(data[:8]), {}, 0
    signals_tail = encoded_strings(["state", "action", "next_state", "goal", "wall"])

    def record(op, body):
        return bytes([op]) + struct.pack("<Q", len(body)) + body

    def strip(topic, payload):
        nonlocal steps
        if topic == "chorus/env_spec":  # the signal names, then zero padding to a multiple of 4
            at = payload.rfind(signals_tail)
            check(at > 0 and len(payload) - at - len(signals_tail) < 4 and not any(payload[at + len(signals_tail):]),
                  "EnvSpec does not end with the maze's signal names")
            return payload[:at]
        if topic == "chorus/transitions":
            b = decode_batch(payload)
            steps += len(b["behavior_prob"])
            cut = len(payload) - 8 * len(b["signals"])  # the doubles, then the alignment and the count
            cut -= (cut - 4) % 8 if b["signals"] else 0
            while struct.unpack_from("<I", payload, cut - 4)[0] != len(b["signals"]):
                cut -= 4
            return payload[:cut - 4]
        return payload

    pos = 8
    while pos + 9 <= len(data) and data[pos] != 0x0F:  # up to Data End
        op, length = data[pos], struct.unpack_from("<Q", data, pos + 1)[0]
        body = data[pos + 9:pos + 9 + length]
        pos += 9 + length
        if op == 0x04:
            channels[struct.unpack_from("<H", body, 0)[0]] = body[8:8 + struct.unpack_from("<I", body, 4)[0]].decode()
        if op == 0x06:
            clen = struct.unpack_from("<I", body, 28)[0]
            rpos = 32 + clen
            inner, ipos, iend = bytearray(), rpos + 8, rpos + 8 + struct.unpack_from("<Q", body, rpos)[0]
            while ipos < iend:
                iop, ilen = body[ipos], struct.unpack_from("<Q", body, ipos + 1)[0]
                ibody = body[ipos + 9:ipos + 9 + ilen]
                ipos += 9 + ilen
                if iop == 0x05:
                    ibody = ibody[:22] + strip(channels.get(struct.unpack_from("<H", ibody, 0)[0]), ibody[22:])
                inner += record(iop, ibody)
            head = body[:16] + struct.pack("<QI", len(inner), zlib.crc32(bytes(inner))) + body[28:rpos]
            out += record(op, head + struct.pack("<Q", len(inner)) + bytes(inner))
        elif op != 0x07:  # message indexes would point into the old chunks: left out
            out += record(op, body)
    open(dst, "wb").write(bytes(out))
    return steps


def decode_batch(payload):
    """TransitionBatch fields by idl/chorus.idl's order."""
    c = Cdr(payload)
    b = {"actor_id": c.take("Q", 8)[0], "epoch": c.take("I", 4)[0], "first_seq": c.take("Q", 8)[0]}
    b["observation_dim"], b["action_dim"], b["num_rewards"] = c.take("III", 4)
    for name, fmt, size in (("observations", "d", 8), ("actions", "d", 8), ("behavior_prob", "d", 8),
                            ("behavior_policy", "i", 4), ("param_version", "I", 4), ("rewards", "d", 8),
                            ("signals", "d", 8)):
        b[name] = c.seq(fmt, size)
    return b


def test_reward_offline(h):
    """A recorded stream (fixed behavior, lossless, uncompressed files) learned offline with
    --reward: the far goal's reward total equals the hand count of its goal events in the
    decoded recording; goal1's own expression learns goal1's θ bit for bit; bad expressions
    and a reward task named like a channel exit 2."""
    steps = 100000
    rec, live = record_run(h, "record", steps, task="goal1", recorder_args=("--compression", "none"))
    far_events = goal1_events = recorded = 0
    states, last_next = [], None  # the stream's states in order; next_state of its last step
    for path in files_of(rec):
        for payload in mcap_messages(path, "chorus/transitions"):
            b = decode_batch(payload)
            n = len(b["behavior_prob"])
            width = len(b["signals"]) // n
            check(width == 5 and len(b["signals"]) == 5 * n, "signals per step: %d" % width)
            for i in range(n):
                state, action = b["observations"][i], b["actions"][i]
                sig = b["signals"][5 * i:5 * i + 5]
                check(sig[0] == state and sig[1] == action, "step %d: signals %s, state %s action %s"
                      % (b["first_seq"] + i, sig, state, action))
                far_events += state == 17 and action == 1
                states.append(state)
                last_next = sig[2]
                goal1_events += state == 22 and action == 1
                check((b["rewards"][b["num_rewards"] * i + 1] == 100.0) == (state == 22 and action == 1),
                      "goal1 reward disagrees with its goal line at step %d" % (b["first_seq"] + i))
            recorded += n
    check(recorded == steps, "decoded %d steps, expected %d" % (recorded, steps))
    # next_state by hand: the state of the following step (the stream is contiguous from 0).
    successors = states[1:] + [last_next]
    entering = sum(1 for s, n in zip(states, successors) if n == 17 and s != 17)
    check(far_events > 0, "the fixed behavior never reached the far goal in %d steps" % steps)

    p, far = offline(h, "offline-far", "far", rec, "--reward", FAR_GOAL)
    s = load_json(os.path.join(far, "final_params.json"))
    check(s["reward"] == FAR_GOAL and s["counters"]["steps_trained"] == steps, "far: %s %s" % (s["reward"], s["counters"]))
    check(s["reward_total"] == 100.0 * far_events, "far: reward total %s, hand count %d goal events x 100"
          % (s["reward_total"], far_events))
    check(s["metric"] == "exact_avg_reward", "far: metric %s" % s["metric"])

    _, enter = offline(h, "offline-enter", "enter", rec, "--reward", ENTER_FAR)
    e = load_json(os.path.join(enter, "final_params.json"))
    check(entering > 0 and e["reward_total"] == 100.0 * entering, "entering 17: reward total %s, hand count %d x 100"
          % (e["reward_total"], entering))

    _, g1 = offline(h, "offline-goal1-expr", "goal1_expr", rec, "--reward", maze_goal_expression(h.source, 1))
    g = load_json(os.path.join(g1, "final_params.json"))
    check(g["theta"] == load_json(os.path.join(live, "final_params.json"))["theta"],
          "goal1 as an expression learned another θ than the goal1 learner")
    check(g["reward_total"] == 100.0 * goal1_events, "goal1 expression: reward total %s, hand %d events"
          % (g["reward_total"], goal1_events))
    rates = [float(r[5]) for r in read_curves(os.path.join(live, "curves.csv"))]
    averages = [float(r[5]) for r in read_curves(os.path.join(g1, "curves.csv"))]
    check(len(rates) == len(averages) and all(abs(a * 10.0 - r) <= 1e-6 * max(1.0, r) for a, r in zip(averages, rates)),
          "exact_avg_reward x 10 != exact_goal_rate along the curve")

    bad = [(FAR_GOAL.replace("state", "stat", 1), ["unknown signal 'stat'", "at position 7", "signals: state, action"]),
           ("100 * (state == 17", ["reward expression '100 * (state == 17'", "position"]),
           ]
    for i, (expr, needles) in enumerate(bad):
        p, _ = offline(h, "bad-%d" % i, "far", rec, "--reward", expr, code=2)
        for needle in needles:
            check(needle in p.text(), "bad expression %r: no %r in:\n%s" % (expr, needle, p.text()))
    # A recording of a build before raw signals: still learned for a built-in task; --reward refuses it.
    older = os.path.join(h.out("older"), "older.mcap")
    os.makedirs(os.path.dirname(older), exist_ok=True)
    older_steps = older_build_copy(files_of(rec)[0], older)
    p, old_goal1 = offline(h, "older-goal1", "goal1", older)
    check(load_json(os.path.join(old_goal1, "final_params.json"))["counters"]["steps_trained"] == older_steps,
          "the older recording was not learned whole (%d steps)" % older_steps)
    p, _ = offline(h, "older-reward", "far", older, "--reward", FAR_GOAL, code=2)
    check("the stream carries no raw signals" in p.text(), "--reward on an older recording:\n" + p.text())
    p, _ = offline(h, "bad-name", "goal1", rec, "--reward", FAR_GOAL, code=2)
    check("is one of the stream's reward channels" in p.text(), "reward task named goal1:\n" + p.text())
    print("entering 17: %d times by hand = reward total %.0f; " % (entering, e["reward_total"]) +
          "far goal: %d events in %d recorded steps = reward total %.0f; goal1 as an expression = goal1 bit for bit; "
          "%d bad expressions exit 2; a recording without signals (%d steps) is learned for goal1 and refused for --reward"
          % (far_events, steps, s["reward_total"], len(bad) + 1, older_steps))


def test_reward_live(h):
    """A switching actor with goal0's learner; after step 100 000 a learner of the far goal
    joins with --history (and one without, the control). The actor adds the new tasks to its
    schedule; the history learner trains every step once and both improve the far goal's exact
    average reward over the initial policy's."""
    steps, join_at = 300000, 100000
    out, rec, a, first = live_recording(h, steps, "switching", "--preset", "recommended")
    wait_for_step(a, join_at, 60)
    joined = learner(h, "far_h", "--reward", ENTER_FAR, "--history", out, "--preset", "recommended")
    fresh = learner(h, "far_f", "--reward", ENTER_FAR, "--preset", "recommended")
    for p in (a, first, joined, fresh, rec):
        expect_exit(p, 0, EXIT_TIMEOUT)
    for task in ("far_h", "far_f"):
        wait_for_log(a, r"task %s joined the schedule at step (\d+)" % task, 1, "actor scheduling " + task)
    hist = load_json(os.path.join(h.out("far_h"), "final_params.json"))
    c = hist["counters"]
    check(c["steps_trained"] == steps and c["gaps"] == 0 and c["trace_resets"] == 0, "far_h counters %s" % c)
    check(hist["history"]["live_from"] >= join_at, "far_h joined live at %s" % hist["history"].get("live_from"))
    control = load_json(os.path.join(h.out("far_f"), "final_params.json"))
    control_first = int(read_curves(os.path.join(h.out("far_f"), "curves.csv"))[0][2])
    check(control["counters"]["steps_trained"] < steps and control_first >= join_at,
          "control trained %d from %d" % (control["counters"]["steps_trained"], control_first))
    # The median over the rows after the join: the exact metric is the true long-run average, which
    # for a nearly deterministic policy can hinge on a tiny probability (a second sticky state).
    curve = read_curves(os.path.join(h.out("far_h"), "curves.csv"))
    start = float(curve[0][5])
    end = median([float(r[5]) for r in curve if int(r[2]) >= join_at])
    fresh_end = median([float(r[5]) for r in read_curves(os.path.join(h.out("far_f"), "curves.csv"))])
    check(end > 2 * start, "far_h did not learn: exact_avg_reward %.4g at step 0, median %.4g after" % (start, end))
    check(fresh_end > start, "far_f did not improve: median %.4g, initial policy %.4g" % (fresh_end, start))
    # The actor followed the new tasks' policies: some steps were chosen by them.
    events = load_json(os.path.join(h.out("actor"), "actor.json")).get("schedule_events", [])
    joined_tasks = {e["task"] for e in events if e["event"] == "joined"}
    check({"far_h", "far_f"} <= joined_tasks, "actor schedule events %s" % events)
    print("far goal: with --history %d steps trained, exact avg reward %.4g at step 0, median %.4g after step %d; "
          "without history %d steps from %d, median %.4g; the actor scheduled %s"
          % (c["steps_trained"], start, end, join_at, control["counters"]["steps_trained"], control_first, fresh_end,
             sorted(joined_tasks)))


def test_reward_multi(h):
    """Several --reward tasks in one learner process (issue 17): a lossless fixed-behavior actor
    with one process learning goal1 (a channel of the stream) and two expression tasks, beside
    a single-task learner of each expression (one given as TASK=EXPR, one as EXPR alone). Each
    expression task of the shared process ends bit for bit (θ and every curve row) as its
    single-task learner, and trains every step; bad --reward forms exit 2 naming the value and
    the expected form."""
    steps = 60000
    a = actor(h, "--behavior", "fixed", "--flow", "lossless", "--batch", 256, "--steps", steps, "--wait-learners", 3)
    both = h.start("both", "chorus-learner", "--task", "goal1,far,enter", "--reward", "far=" + FAR_GOAL,
                   "--reward", "enter=" + ENTER_FAR, "--out", h.out("both"), "--status-period", "0.5")
    far = learner(h, "far", "--reward", "far=" + FAR_GOAL)
    enter = learner(h, "enter", "--reward", ENTER_FAR)
    for p in (a, both, far, enter):
        expect_exit(p, 0, EXIT_TIMEOUT)
    for task, single in (("far", far), ("enter", enter)):
        shared = load_json(os.path.join(h.out("both"), task, "final_params.json"))
        alone = load_json(os.path.join(h.out(task), "final_params.json"))
        check(shared["counters"]["steps_trained"] == steps and shared["counters"]["gaps"] == 0,
              "%s in the shared process: counters %s" % (task, shared["counters"]))
        check(shared["reward"] == alone["reward"] and shared["reward_total"] == alone["reward_total"],
              "%s: reward %r total %s, alone %r total %s" % (task, shared["reward"], shared["reward_total"],
                                                            alone["reward"], alone["reward_total"]))
        check(same_learning(os.path.join(h.out("both"), task), h.out(task)),
              "%s: the shared process learned another θ or curve than its single-task learner" % task)
    g1 = load_json(os.path.join(h.out("both"), "goal1", "final_params.json"))
    check(g1["reward"] is None and g1["counters"]["steps_trained"] == steps, "goal1 beside them: %s" % g1["counters"])
    far_total = load_json(os.path.join(h.out("far"), "final_params.json"))["reward_total"]
    check(far_total > 0, "the far goal was never reached in %d steps: the comparison proves little" % steps)
    bad = [(("--task", "far,enter", "--reward", FAR_GOAL), ["--reward '%s'" % FAR_GOAL, "expected TASK=EXPR",
                                                          "(far, enter)"]),
           (("--task", "far", "--reward", FAR_GOAL, "--reward", ENTER_FAR), ["expected TASK=EXPR"]),
           (("--task", "far,enter", "--reward", "far=" + FAR_GOAL, "--reward", "other=" + ENTER_FAR),
            ["--reward 'other=", "expected TASK=EXPR with TASK one of the tasks (far, enter)"]),
           (("--task", "far,enter", "--reward", "far=" + FAR_GOAL, "--reward", "far=" + ENTER_FAR),
            ["task 'far' has a --reward already"]),
           (("--task", "far,enter", "--reward", "far=", "--reward", "enter=" + ENTER_FAR),
            ["--reward 'far=': an empty expression"])]
    for i, (args, needles) in enumerate(bad):
        p = h.start("bad-%d" % i, "chorus-learner", *args, dds=False)
        expect_exit(p, 2, EXIT_TIMEOUT)
        for needle in needles:
            check(needle in p.text(), "%s: no %r in:\n%s" % (" ".join(args), needle, p.text()))
    print("one process learning goal1, far and enter (%d steps, far reward total %.0f) = the two single-task "
          "expression learners bit for bit; %d bad --reward forms exit 2" % (steps, far_total, len(bad)))


if __name__ == "__main__":
    main({"reward_offline": test_reward_offline, "reward_live": test_reward_live, "reward_multi": test_reward_multi})
