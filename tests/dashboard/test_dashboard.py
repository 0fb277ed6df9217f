"""Process-level tests of chorus-dashboard against a live chorus-actor and two chorus-learners.

Run as: test_dashboard.py TEST --bin DIR --work DIR --domain N [--source DIR]
  live        the page, Chart.js and /api/state are served; the curves it shows are the
              learners' own evaluations (every value is in their curves.csv); bad flags exit 2
  screenshot  headless Chromium renders the live page to a PNG (exit 77 without Chromium)
Waits with deadlines, kills and reaps every process. Exit 0 pass, 1 fail, 77 skipped."""
import json
import os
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


def start_system(h):
    """Actor (40k steps, paced) + learners for TASKS + the dashboard; returns (actor, learners, dash, url)."""
    learners = [h.start(t, "chorus-learner", "--task", t, "--out", h.out(t), "--status-period", "0.25",
                        "--eval-every", 1000, "--preset", "recommended") for t in TASKS]
    actor = h.start("actor", "chorus-actor", "--env", "maze", "--behavior", "switching", "--steps", 40000,
                    "--rate", 8000, "--wait-learners", len(TASKS), "--status-period", "0.25", "--out", h.out("actor"))
    dash = h.start("dashboard", "chorus-dashboard", "--port", 0)
    url = wait_for_log(dash, r"serving (http://\S+/)", 30, "the dashboard's address").group(1)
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


def test_live(h):
    actor, learners, dash, url = start_system(h)
    status, kind, body = fetch(url)
    check(status == 200 and kind.startswith("text/html") and b"<canvas" in body, "no page at " + url)
    status, kind, body = fetch(url + "chart.js")
    check(status == 200 and b"Chart" in body and len(body) > 10000, "Chart.js not served")
    state = wait_for_curves(url, 5, 60)
    check({l["task"] for l in state["learners"]} == set(TASKS), "learners: %s" % state["learners"])
    check(state["metric"] == "exact_goal_rate", "metric %r" % state["metric"])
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
    dash.signal(signal.SIGINT)
    expect_exit(dash, 0, 10)
    bad = h.start("bad", "chorus-dashboard", "--port", 70000, dds=False)
    expect_exit(bad, 2, 10)
    check("--port 70000" in bad.text(), "bad port message: " + bad.text())


def test_screenshot(h):
    chromium = shutil.which("chromium-headless-shell") or shutil.which("chromium")
    if not chromium:
        raise Skip("no chromium-headless-shell or chromium (Debian: chromium-headless-shell)")
    actor, learners, dash, url = start_system(h)
    wait_for_curves(url, 5, 60)
    png = os.path.join(h.work, "dashboard.png")
    run = subprocess.run([chromium, "--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars",
                          "--window-size=1200,1000", "--virtual-time-budget=4000", "--screenshot=" + png, url],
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
        expect_exit(p, 0, 60)


if __name__ == "__main__":
    sys.exit(main({"live": test_live, "screenshot": test_screenshot}))
