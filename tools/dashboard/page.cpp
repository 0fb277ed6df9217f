#include "dashboard_model.hpp"

namespace chorus::dashboard {

const std::string& dashboard_page() {
  static const std::string page = R"HTML(<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>chorus dashboard</title>
<script src="/chart.js"></script>
<style>
  body { font-family: sans-serif; margin: 1.2em; color: #222; }
  h1 { font-size: 1.3em; margin: 0 0 0.3em 0; }
  #status { color: #666; font-size: 0.9em; margin-bottom: 0.8em; }
  table { border-collapse: collapse; margin: 0.4em 0 1.2em 0; font-size: 0.9em; }
  th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
  th { background: #f3f3f3; }
  td.text { text-align: left; }
  .stale { color: #b00; }
  #chart-box { width: 100%; max-width: 1100px; height: 420px; }
</style>
</head>
<body>
<h1>chorus dashboard</h1>
<div id="status">waiting for the first status sample...</div>
<div id="chart-box"><canvas id="curves"></canvas></div>
<p>Per task over steps:
<select id="series-name">
  <option value="mean_rho">mean importance weight ρ</option>
  <option value="max_rho">max importance weight ρ</option>
  <option value="effective_sample_size">effective sample size</option>
  <option value="lag_steps">lag (steps)</option>
  <option value="gaps">gaps</option>
  <option value="trace_resets">trace resets</option>
</select></p>
<div id="series-box" style="width:100%;max-width:1100px;height:260px"><canvas id="series"></canvas></div>
<pre id="points" hidden>{}</pre>
<h2>Learners</h2>
<table id="learners"><thead><tr><th>task</th><th>mode</th><th>variant</th><th>step</th><th>lag</th>
<th>steps/s</th><th>mean &rho;</th><th>ESS</th><th>gaps</th><th>metric</th><th>age (s)</th></tr></thead><tbody></tbody></table>
<h2>Actors</h2>
<table id="actors"><thead><tr><th>actor</th><th>env</th><th>behavior</th><th>flow</th><th>steps</th>
<th>steps/s</th><th>following</th><th>schedule</th><th>learners</th><th>finished</th><th>age (s)</th></tr></thead><tbody></tbody></table>
<div style="width:100%;max-width:1100px;height:200px"><canvas id="rate"></canvas></div>
<h2>Events</h2>
<ul id="events"></ul>
<script>
const colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
function lineChart(id, xTitle, yTitle) {
  return new Chart(document.getElementById(id), {
    type: "line", data: { datasets: [] },
    options: { animation: false, maintainAspectRatio: false, parsing: false,
               scales: { x: { type: "linear", title: { display: true, text: xTitle } },
                         y: { title: { display: true, text: yTitle } } } } });
}
const curves = lineChart("curves", "actor steps", "metric");
const series = lineChart("series", "actor steps", "");
const rate = lineChart("rate", "seconds since the dashboard started", "actor steps/s");
function datasets(named) {
  return Object.keys(named).sort().map((k, i) => ({ label: k, data: named[k].map(p => ({ x: p[0], y: p[1] })),
                                                   borderColor: colors[i % colors.length], pointRadius: 0 }));
}
function cell(value, text) {
  const td = document.createElement("td");
  td.textContent = value;
  if (text) td.className = "text";
  return td;
}
function fixed(x, digits) { return typeof x === "number" && isFinite(x) ? x.toFixed(digits) : "–"; }
function fillTable(id, rows, columns) {
  document.querySelector("#" + id + " tbody").replaceChildren(...rows.map(r => {
    const tr = document.createElement("tr");
    for (const [get, text] of columns) tr.appendChild(cell(get(r), text));
    if (r.age > 5 && !r.finished) tr.className = "stale";
    return tr;
  }));
}
function render(state) {
  curves.data.datasets = datasets(state.curves);
  curves.options.scales.y.title.text = state.metric || "metric";
  curves.update();
  const name = document.getElementById("series-name").value;
  const picked = {};
  for (const task of Object.keys(state.series)) if (state.series[task][name]) picked[task] = state.series[task][name];
  series.data.datasets = datasets(picked);
  series.options.scales.y.title.text = name;
  series.update();
  rate.data.datasets = datasets(state.actor_rate);
  rate.update();
  const counts = {};
  for (const task of Object.keys(state.curves)) counts[task] = state.curves[task].length;
  document.getElementById("points").textContent = JSON.stringify(counts);
  fillTable("learners", state.learners, [
    [r => r.task, true], [r => r.mode, true], [r => r.variant, true], [r => r.next_seq], [r => r.lag_steps],
    [r => fixed(r.steps_per_second, 0)], [r => fixed(r.mean_rho, 3)], [r => fixed(r.effective_sample_size, 0)],
    [r => r.gaps], [r => fixed(r.metric_value, 4)], [r => fixed(r.age, 1)]]);
  fillTable("actors", state.actors, [
    [r => r.actor_id, true], [r => r.env_name, true], [r => r.behavior, true], [r => r.flow, true], [r => r.steps],
    [r => fixed(r.steps_per_second, 0)], [r => r.current_policy], [r => (r.known_tasks || []).join(" "), true],
    [r => r.matched_learners], [r => r.finished ? "yes" : "no", true], [r => fixed(r.age, 1)]]);
  document.getElementById("events").replaceChildren(...state.events.slice(-30).map(e => {
    const li = document.createElement("li");
    li.textContent = fixed(e.t, 1) + " s: " + e.what;
    return li;
  }));
  document.getElementById("status").textContent = state.learners.length + " learners, " + state.actors.length +
    " actors; updated " + new Date().toLocaleTimeString();
}
async function poll() {
  try { render(await (await fetch("/api/state")).json()); } catch (error) {
    document.getElementById("status").textContent = "dashboard not reachable: " + error;
  }
}
// Server-sent events; "?poll" in the address polls /api/state instead (headless renderers wait
// for the network to go idle, which an event stream never does).
if (window.EventSource && !location.search.includes("poll")) {
  const source = new EventSource("/api/events");
  source.onmessage = event => render(JSON.parse(event.data));
  source.onerror = () => { document.getElementById("status").textContent = "reconnecting..."; };
} else {
  poll();
  setInterval(poll, 1000);
}
</script>
</body>
</html>
)HTML";
  return page;
}

}  // namespace chorus::dashboard
