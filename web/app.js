// The bench console's page: one WebSocket to wmr-cosim --serve (console/mod.rs), which sends
// the catalog, the run's frames (started, samples, applied, paused, resumed, done, failed)
// and the answers to this page's commands (start, pause, resume, stop, act).
"use strict";

const $ = (id) => document.getElementById(id);
let catalog = null;
let socket = null;
let run = null; // the id of the run shown
// The samples of the run shown, one array per signal.
const data = { t: [], x: [], y: [], x_r: [], y_r: [], e1: [], e2: [], e3: [], u1: [], u2: [] };
let saturatedCount = 0;
let plots = null;
let drawQueued = false;

function log(text, error) {
  const li = document.createElement("li");
  li.textContent = text;
  if (error) li.className = "error";
  $("log").prepend(li);
}

function status(text, state) {
  $("status").textContent = text;
  $("status").dataset.state = state;
}

function options(select, items, label) {
  select.replaceChildren(...items.map((item) => {
    const o = document.createElement("option");
    o.value = item.value;
    o.textContent = label ? label(item) : item.value;
    return o;
  }));
}

function chosenSystem() {
  return catalog.systems.find((s) => s.name === $("system").value);
}

function fillSystem() {
  const s = chosenSystem();
  options($("parameter-set"), s.parameter_sets.map((p) => ({ value: p })));
  $("stop").value = s.stop;
  options($("model"), s.components.map((c) => ({ value: c.name })));
  fillModel();
}

function fillModel() {
  const c = chosenSystem().components.find((c) => c.name === $("model").value);
  options($("variable"), c.variables.map((v) => ({ value: v.name, v })),
    (i) => `${i.v.name} (${i.v.causality === "input" ? "input" : "tunable"})`);
  describeVariable();
}

function chosenVariable() {
  const c = chosenSystem().components.find((c) => c.name === $("model").value);
  return c.variables.find((v) => v.name === $("variable").value);
}

function describeVariable() {
  const v = chosenVariable();
  if (!v) return;
  const range = [v.min == null ? "" : `min ${v.min}`, v.max == null ? "" : `max ${v.max}`].filter(Boolean).join(", ");
  $("variable-info").textContent = `${v.type}${range ? ", " + range : ""}; start ${v.start}. ${v.description || ""}`;
  if (v.start != null) $("value").value = v.start;
}

function makePlots() {
  const width = Math.max(400, $("plots").clientWidth - 20);
  const time = (title, names, colors) => new uPlot({
    width, height: 180, legend: { show: true },
    scales: { x: { time: false } },
    series: [{ label: "t [s]" }, ...names.map((n, i) => ({ label: n, stroke: colors[i], width: 1.2 }))],
  }, [[], ...names.map(() => [])], $(title));
  const pathWidth = Math.min(520, width - 220);
  const path = new uPlot({
    mode: 2, width: pathWidth, height: pathWidth * 0.8,
    legend: { show: true },
    scales: { x: { time: false, auto: true }, y: { auto: true } },
    series: [
      {},
      { label: "robot", stroke: "#1d3557", width: 1.5, paths: uPlot.paths.linear(), points: { show: false },
        facets: [{ scale: "x", auto: true }, { scale: "y", auto: true }] },
      { label: "reference", stroke: "#e63946", width: 1, dash: [4, 4], paths: uPlot.paths.linear(), points: { show: false },
        facets: [{ scale: "x", auto: true }, { scale: "y", auto: true }] },
    ],
  }, [null, [[], []], [[], []]], $("path"));
  plots = {
    path,
    errors: time("errors", ["e1", "e2", "e3"], ["#1d3557", "#e63946", "#2a9d8f"]),
    volts: time("volts", ["u1", "u2"], ["#1d3557", "#e63946"]),
  };
}

function draw() {
  drawQueued = false;
  if (!plots) return;
  plots.path.setData([null, [data.x, data.y], [data.x_r, data.y_r]]);
  plots.errors.setData([data.t, data.e1, data.e2, data.e3]);
  plots.volts.setData([data.t, data.u1, data.u2]);
  $("samples").textContent = data.t.length;
  $("time").textContent = data.t.length ? data.t[data.t.length - 1].toFixed(3) : "0";
}

// Draws at most once per frame of the screen, however fast the samples come.
function queueDraw() {
  if (!drawQueued) {
    drawQueued = true;
    requestAnimationFrame(draw);
  }
}

function clearData() {
  for (const k of Object.keys(data)) data[k] = [];
  saturatedCount = 0;
  $("saturated").textContent = "no";
  $("saturated").dataset.on = "false";
}

function onFrame(f) {
  switch (f.type) {
    case "hello":
      catalog = f.catalog;
      options($("system"), catalog.systems.map((s) => ({ value: s.name })));
      options($("scenario"), [{ value: "" }, ...catalog.scenarios.map((s) => ({ value: s.name }))],
        (i) => i.value || "(none)");
      fillSystem();
      status(f.running ? `run ${f.running} going on` : "ready", f.running ? "running" : "idle");
      break;
    case "started":
      run = f.run;
      clearData();
      $("files").textContent = "";
      status(`run ${f.run}: ${f.system}, ${f.parameter_set}${f.scenario ? ", " + f.scenario : ""}, ` +
        (f.speed ? `x${f.speed}` : "free"), "running");
      setRunning(true);
      log(`started ${f.run}`);
      break;
    case "samples":
      for (const k of Object.keys(data)) if (f[k]) data[k].push(...f[k]);
      if (f.saturated && f.saturated.length) {
        const now = f.saturated[f.saturated.length - 1];
        saturatedCount += f.saturated.filter(Boolean).length;
        $("saturated").textContent = now ? `YES (${saturatedCount} samples)` : `no (${saturatedCount} samples so far)`;
        $("saturated").dataset.on = String(now);
      }
      queueDraw();
      break;
    case "applied":
      log(`t = ${f.t.toFixed(3)} s: ${f.action}`);
      break;
    case "accepted":
      if (f.action) log(`accepted: ${f.action} (acts at the next point)`);
      break;
    case "paused":
      status(`run ${run} paused at ${f.t.toFixed(3)} s`, "paused");
      $("pause").disabled = true; $("resume").disabled = false;
      break;
    case "resumed":
      status(`run ${run} running`, "running");
      $("pause").disabled = false; $("resume").disabled = true;
      break;
    case "done": {
      setRunning(false);
      const misses = f.deadline_misses == null ? "" : `, ${f.deadline_misses} deadline misses`;
      status(`run ${f.run} ${f.stopped ? "stopped" : "done"} at ${f.t} s: ${f.points} points${misses}`, "done");
      if (f.pacing) $("pacing").textContent = f.pacing;
      $("files").replaceChildren(...f.files.map((name) => {
        const a = document.createElement("a");
        a.href = `/runs/${f.run}/${name}`;
        a.textContent = name === "actions.json" ? "actions.json (the scenario that replays this run)" : name;
        a.download = `${f.run}-${name}`;
        a.id = `download-${name.replace(".", "-")}`;
        const p = document.createElement("div");
        p.append(a);
        return p;
      }));
      log(`${f.run} ${f.stopped ? "stopped" : "done"}`);
      queueDraw();
      break;
    }
    case "failed":
      setRunning(false);
      status(`run ${f.run} failed`, "failed");
      log(f.message, true);
      break;
    case "skipped":
      log(`this page fell behind: ${f.frames} frames skipped`, true);
      break;
    case "error":
      log(f.message, true);
      break;
  }
}

function setRunning(on) {
  $("start").disabled = on;
  $("pause").disabled = !on;
  $("resume").disabled = true;
  $("stop-run").disabled = !on;
  $("apply").disabled = !on;
}

function send(msg) {
  socket.send(JSON.stringify(msg));
}

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.onmessage = (e) => onFrame(JSON.parse(e.data));
  socket.onclose = () => status("disconnected: reload the page", "error");
}

function valueOf(v) {
  const text = $("value").value.trim();
  if (v.type === "Boolean") return text === "true" || text === "1";
  return Number(text);
}

window.addEventListener("load", () => {
  makePlots();
  connect();
  $("system").onchange = fillSystem;
  $("model").onchange = fillModel;
  $("variable").onchange = describeVariable;
  $("start").onclick = () => {
    const pacing = document.querySelector("input[name=pacing]:checked").value;
    send({
      cmd: "start", system: $("system").value, parameter_set: $("parameter-set").value,
      scenario: $("scenario").value || null,
      speed: pacing === "realtime" ? 1 : pacing === "speed" ? Number($("speed").value) : null,
      stop: Number($("stop").value),
    });
  };
  $("pause").onclick = () => send({ cmd: "pause" });
  $("resume").onclick = () => send({ cmd: "resume" });
  $("stop-run").onclick = () => send({ cmd: "stop" });
  $("apply").onclick = () => {
    const v = chosenVariable();
    const action = { model: $("model").value, variable: v.name, action: $("action").value };
    if (action.action !== "reset") action.value = valueOf(v);
    send({ cmd: "act", action });
  };
});
