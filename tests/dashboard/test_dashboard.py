"""Process-level tests of `chorus-monitor serve` against a live chorus-actor and two learners.

Run as: test_dashboard.py TEST --bin DIR --work DIR --domain N [--source DIR]
  live        the page, Chart.js, /api/state and /api/events (server-sent events) are served;
              the curves it shows are the learners' own evaluations (every value is in their
              curves.csv); the series and events are there; `serve --out` of the finished run
              shows the curves.csv values; bad flags exit 2
  browser     headless Chromium loads the live page: from its DOM, every learner's curve has
              points and grows; a screenshot is saved (exit 77 without Chromium)
  discovery   the same system and dashboard as clients of a Fast DDS discovery server: the
              dashboard shows the learners' curves (exit 77 without fast-discovery-server)
Waits with deadlines, kills and reaps every process. Exit 0 pass, 1 fail, 77 skipped."""
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import time
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "integration"))
from chorus_processes import Skip, TestFailure, check, expect_exit, main, read_curves, wait_for_log  # noqa: E402

TASKS = ["goal0", "goal2"]


def fetch(url, timeout=5):
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(url, timeout=timeout) as response:
        return response.status, response.headers.get("Content-Type", ""), response.read()


def start_system(h, *dds_args, steps=40000, rate=8000):
    """Actor (`steps` steps at `rate` steps/s) + learners for TASKS + the dashboard, each with
    `dds_args` (e.g. --profiles FILE); returns (actor, learners, dash, url)."""
    learners = [h.start(t, "chorus-learner", "--task", t, "--out", h.out(t), "--status-period", "0.25",
                        "--eval-every", 1000, "--preset", "recommended", *dds_args) for t in TASKS]
    actor = h.start("actor", "chorus-actor", "--env", "maze", "--behavior", "switching", "--steps", steps,
                    "--rate", rate, "--wait-learners", len(TASKS), "--status-period", "0.25", "--out", h.out("actor"),
                    *dds_args)
    dash = h.start("dashboard", "chorus-monitor", "serve", "--port", 0, *dds_args)
    url = wait_for_log(dash, r"serving (http://\S+/)", 30, "the dashboard's address").group(1)
    check("loopback only" in dash.text(), "serve does not say it binds to loopback: " + dash.text())
    return actor, learners, dash, url


def wait_for_curves(url, points, timeout):
    """Polls /api/state until every task has `points` curve points; returns the state."""
    deadline = time.monotonic() + timeout
    state = {}
    while time.monotonic() < deadline:
        state = json.loads(fetch(url + "api/state")[2])
        if all(len(state["curves"].get(t, [])) >= points for t in TASKS) and state["actors"]:
            return state
        time.sleep(0.2)
    raise TestFailure("the dashboard showed no %d-point curves within %.0f s: %s" % (points, timeout,
                                                                                   json.dumps(state)[:2000]))


def first_event(url):
    """The first server-sent event of `url`, parsed."""
    opener = urllib.request.build_opener(urllib.request.ProxyHandler({}))
    with opener.open(url, timeout=10) as response:
        check(response.headers.get("Content-Type", "").startswith("text/event-stream"), "not an event stream")
        line = response.readline().decode()
    check(line.startswith("data: "), "event line %r" % line[:100])
    return json.loads(line[len("data: "):])


def check_finished_run(h):
    """`serve --out` of the learners' outputs shows exactly their curves.csv values."""
    dash = h.start("finished", "chorus-monitor", "serve", "--port", 0, "--out", os.path.join(h.work, "out"), dds=False)
    url = wait_for_log(dash, r"serving (http://\S+/)", 30, "the finished-run dashboard's address").group(1)
    state = json.loads(fetch(url + "api/state")[2])
    for task in TASKS:
        rows = [(int(r[2]), float(r[5])) for r in read_curves(os.path.join(h.out(task), "curves.csv"))]
        shown = [(int(p[0]), p[1]) for p in state["curves"][task]]
        check(shown == rows, "%s: --out shows %d points, curves.csv has %d" % (task, len(shown), len(rows)))
    dash.signal(signal.SIGTERM)
    expect_exit(dash, 0, 10)
    print("serve --out: every curves.csv row shown")


def test_live(h):
    actor, learners, dash, url = start_system(h)
    status, kind, body = fetch(url)
    check(status == 200 and kind.startswith("text/html") and b"<canvas" in body, "no page at " + url)
    status, kind, body = fetch(url + "chart.js")
    check(status == 200 and b"Chart" in body and len(body) > 10000, "Chart.js not served")
    state = wait_for_curves(url, 5, 60)
    check({l["task"] for l in state["learners"]} == set(TASKS), "learners: %s" % state["learners"])
    check(state["metric"] == "exact_goal_rate", "metric %r" % state["metric"])
    for task in TASKS:
        for name in ("mean_rho", "max_rho", "effective_sample_size", "lag_steps", "gaps", "trace_resets"):
            check(len(state["series"][task][name]) >= 2, "%s: no %s series" % (task, name))
    check(any("joined" in e["what"] for e in state["events"]), "no join events: %s" % state["events"])
    check(state["actor_rate"], "no actor rate series")
    event = first_event(url + "api/events")
    check(set(event) >= {"curves", "learners", "actors", "events"}, "server-sent event: %s" % str(event)[:300])
    expect_exit(actor, 0, 60)
    for p in learners:
        expect_exit(p, 0, 60)
    final = json.loads(fetch(url + "api/state")[2])
    for task in TASKS:
        evaluated = {float(row[5]) for row in read_curves(os.path.join(h.out(task), "curves.csv"))}
        shown = final["curves"][task]
        check(len(shown) >= 5, "%s: only %d points" % (task, len(shown)))
        strangers = [p for p in shown if p[1] not in evaluated]
        check(not strangers, "%s: %d shown values are no evaluation of the learner, e.g. %s" % (
            task, len(strangers), strangers[:3]))
        steps = [p[0] for p in shown]
        check(steps == sorted(steps), task + ": curve steps not increasing")
        print("%s: %d points shown, every value one of the learner's %d evaluations" % (task, len(shown),
                                                                                       len(evaluated)))
    check(any("finished" in e["what"] for e in final["events"]), "no finish events: %s" % final["events"])
    dash.signal(signal.SIGINT)
    expect_exit(dash, 0, 10)
    check_finished_run(h)
    bad = h.start("bad", "chorus-monitor", "serve", "--port", 70000, dds=False)
    expect_exit(bad, 2, 10)
    check("--port 70000" in bad.text(), "bad port message: " + bad.text())
    missing = h.start("missing", "chorus-monitor", "serve", "--out", os.path.join(h.work, "nowhere"), dds=False)
    expect_exit(missing, 2, 10)
    check("nowhere" in missing.text(), "bad --out message: " + missing.text())


def dom_points(chromium, url):
    """The page's per-task curve point counts, read from its DOM after its scripts ran."""
    run = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=3000",
                          "--dump-dom", url + "?poll"], capture_output=True, text=True, timeout=90)
    check(run.returncode == 0, "chromium --dump-dom failed (%d): %s" % (run.returncode, run.stderr[-2000:]))
    match = re.search(r'<pre id="points" hidden="">(.*?)</pre>', run.stdout)
    check(match, "no points element in the DOM: " + run.stdout[:500])
    return json.loads(match.group(1))


def test_browser(h):
    chromium = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    if not chromium:
        raise Skip("no chromium-headless-shell or chromium (Debian: chromium-headless-shell)")
    # A minute of stream (a curve point a second): Chromium's first load can take tens of
    # seconds on a loaded machine, and the curves must still be growing after it.
    actor, learners, dash, url = start_system(h, steps=60000, rate=1000)
    wait_for_curves(url, 2, 60)
    first = dom_points(chromium, url)
    check(set(first) == set(TASKS) and all(first[t] > 0 for t in TASKS), "DOM curves: %s" % first)
    wait_for_curves(url, max(first.values()) + 3, 60)
    later = dom_points(chromium, url)
    check(all(later[t] > first[t] for t in TASKS), "curves did not grow in the browser: %s then %s" % (first, later))
    print("in the browser: curve points %s, then %s" % (first, later))
    png = os.path.join(h.work, "dashboard.png")
    run = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                          "--window-size=1200,1000", "--virtual-time-budget=4000", "--screenshot=" + png, url + "?poll"],
                         capture_output=True, text=True, timeout=90)
    check(run.returncode == 0 and os.path.isfile(png), "chromium failed (%d): %s" % (run.returncode, run.stderr[-2000:]))
    with open(png, "rb") as handle:
        head = handle.read(24)
    check(head[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG")
    width, height = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    size = os.path.getsize(png)
    check(width == 1200 and height == 1000 and size > 20000, "screenshot %dx%d, %d bytes" % (width, height, size))
    print("rendered %s: %dx%d, %d bytes" % (png, width, height, size))
    for p in [actor] + learners:
        expect_exit(p, 0, 120)


def test_discovery(h):
    """Over a Fast DDS discovery server (every process, the dashboard too, a client of it, no
    multicast): the dashboard shows both learners' curves and the actor."""
    server = shutil.which("fast-discovery-server")
    if not server:
        raise Skip("no fast-discovery-server (Debian: fastdds-tools)")
    from test_distributed import client_profile  # deploy/qos/chorus-discovery-client.xml on our port
    port = 24000 + h.domain
    ds = h.start("discovery", server, "-i", 0, "-l", "127.0.0.1", "-p", port, dds=False)
    wait_for_log(ds, r"Server is running", 20, "the discovery server")
    actor, learners, dash, url = start_system(h, "--profiles", client_profile(h, port))
    plain = h.start("plain", "chorus-monitor", "serve", "--port", 0)  # multicast discovery: finds no client
    plain_url = wait_for_log(plain, r"serving (http://\S+/)", 30, "the plain dashboard's address").group(1)
    state = wait_for_curves(url, 3, 90)
    check({l["task"] for l in state["learners"]} == set(TASKS), "learners: %s" % state["learners"])
    check(state["actors"], "no actor shown")
    control = json.loads(fetch(plain_url + "api/state")[2])
    check(not control["learners"] and not control["actors"], "a dashboard outside the discovery server saw the "
          "system: %s" % json.dumps(control)[:1000])
    for p in [actor] + learners:
        expect_exit(p, 0, 60)
    print("over the discovery server on port %d: learners %s, curve points %s; without it: %d learners" % (
        port, sorted(l["task"] for l in state["learners"]), {t: len(state["curves"][t]) for t in TASKS},
        len(control["learners"])))


if __name__ == "__main__":
    sys.exit(main({"live": test_live, "browser": test_browser, "discovery": test_discovery}))
