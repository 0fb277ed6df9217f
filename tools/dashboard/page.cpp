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
<h2>Learners</h2>
<table id="learners"><thead><tr><th>task</th><th>mode</th><th>variant</th><th>step</th><th>lag</th>
<th>steps/s</th><th>mean &rho;</th><th>ESS</th><th>gaps</th><th>metric</th><th>age (s)</th></tr></thead><tbody></tbody></table>
<h2>Actors</h2>
<table id="actors"><thead><tr><th>actor</th><th>env</th><th>behavior</th><th>flow</th><th>steps</th>
<th>steps/s</th><th>following</th><th>learners</th><th>finished</th><th>age (s)</th></tr></thead><tbody></tbody></table>
<script>
const colors = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
const chart = new Chart(document.getElementById("curves"), {
  type: "line",
  data: { datasets: [] },
  options: { animation: false, maintainAspectRatio: false, parsing: false,
             scales: { x: { type: "linear", title: { display: true, text: "actor steps" } },
                       y: { title: { display: true, text: "metric" } } } }
});
function cell(value, text) {
  const td = document.createElement("td");
  td.textContent = value;
  if (text) td.className = "text";
  return td;
}
function fixed(x, digits) { return typeof x === "number" && isFinite(x) ? x.toFixed(digits) : "–"; }
function fillTable(id, rows, columns) {
  const body = document.querySelector("#" + id + " tbody");
  body.replaceChildren(...rows.map(r => {
    const tr = document.createElement("tr");
    for (const [get, text] of columns) tr.appendChild(cell(get(r), text));
    if (r.age > 5) tr.className = "stale";
    return tr;
  }));
}
async function refresh() {
  try {
    const state = await (await fetch("/api/state")).json();
    const tasks = Object.keys(state.curves).sort();
    chart.data.datasets = tasks.map((t, i) => ({ label: t, data: state.curves[t].map(p => ({ x: p[0], y: p[1] })),
                                                 borderColor: colors[i % colors.length], pointRadius: 0 }));
    chart.options.scales.y.title.text = state.metric || "metric";
    chart.update();
    fillTable("learners", state.learners, [
      [r => r.task, true], [r => r.mode, true], [r => r.variant, true], [r => r.next_seq], [r => r.lag_steps],
      [r => fixed(r.steps_per_second, 0)], [r => fixed(r.mean_rho, 3)], [r => fixed(r.effective_sample_size, 0)],
      [r => r.gaps], [r => fixed(r.metric_value, 4)], [r => fixed(r.age, 1)]]);
    fillTable("actors", state.actors, [
      [r => r.actor_id, true], [r => r.env_name, true], [r => r.behavior, true], [r => r.flow, true], [r => r.steps],
      [r => fixed(r.steps_per_second, 0)], [r => r.current_policy], [r => r.matched_learners],
      [r => r.finished ? "yes" : "no", true], [r => fixed(r.age, 1)]]);
    document.getElementById("status").textContent = state.learners.length + " learners, " + state.actors.length +
      " actors; updated " + new Date().toLocaleTimeString();
  } catch (error) {
    document.getElementById("status").textContent = "dashboard not reachable: " + error;
  }
}
refresh();
setInterval(refresh, 1000);
</script>
</body>
</html>
)HTML";
  return page;
}

}  // namespace chorus::dashboard
