// reach watch --web: the page. It folds the reach/v4 messages the server
// forwards (docs/zenoh-schema.md) into one view per job, as the terminal
// dashboard does (src/live/watch/dashboard.rs), and draws the chosen one.
// It only reads: the feed's WebSocket is never written to, and the snapshot
// is a GET.
"use strict";

const SCHEMA = "reach/v4";
const GRAPH_METRICS = ["nodes", "edges", "finite_edges"];
// the registry's evaluation metrics, headline first
const HEADLINES = ["accuracy", "goal_rate", "score", "mean_reward"];
const IDLE_MS = 2000;
const EVENTS_KEPT = 300;

const model = {
  keyexpr: "",
  runs: new Map(), // prefix → run summary
  ended: new Set(), // prefixes whose run has ended
  jobs: new Map(), // id → job
  selected: null,
  showGraph: true,
  events: [],
  page: { frames: 0, snapshots: 0, bad: 0, lagged: 0 },
  server: null,
  lastFrame: Date.now(),
  asked: new Map(), // snapshot selector → time asked
};

// ------------------------------------------------------------ the model

function prefixOf(key) {
  const parts = key.split("/");
  if (parts.length >= 4 && /^\d+$/.test(parts[parts.length - 2])) return parts.slice(0, -3).join("/");
  return key.endsWith("/run/events") ? key.slice(0, -"/run/events".length) : key;
}

function keyChunk(agent) {
  return agent.replaceAll("::", ".").replace(/[*$?#/]/g, "_");
}

function jobId(prefix, agent, seed) {
  return `${prefix}\u0000${agent}\u0000${seed}`;
}

function job(prefix, experiment, agent, seed) {
  const id = jobId(prefix, agent, seed);
  let j = model.jobs.get(id);
  if (!j) {
    j = {
      id, prefix, experiment, agent, seed, budget: 0, step: 0, phase: null, done: false, error: null,
      state: null, nodes: new Map(), edges: new Map(), plan: [], graphSeq: null, nodeCount: 0, edgeCount: 0,
      seq: 0, gap: false, missedBelow: 0, metrics: new Map(), returns: [],
    };
    model.jobs.set(id, j);
    if (model.selected === null) model.selected = id;
    dirty.jobs = true;
  }
  return j;
}

function missed(j, below) {
  j.gap = true;
  j.missedBelow = Math.max(j.missedBelow, below);
}

// the next message of a job's reliable stream: false if older than the view
function nextInStream(j, seq) {
  if (seq < j.seq) return false;
  if (seq > j.seq) missed(j, seq);
  j.seq = seq + 1;
  return true;
}

function foldMetric(j, m) {
  if (m.value === null || m.value === undefined) return;
  let series = j.metrics.get(m.metric);
  if (!series) j.metrics.set(m.metric, (series = new Map()));
  series.set(m.step, m.value);
}

function foldGraph(j, g) {
  if (j.graphSeq !== null && g.seq <= j.graphSeq) return;
  if (!g.full && g.base !== j.graphSeq) missed(j, g.seq + 1);
  if (g.full) {
    j.nodes.clear();
    j.edges.clear();
  }
  for (const n of g.nodes) j.nodes.set(n.id, n);
  for (const e of g.edges) j.edges.set(e.id, e);
  j.plan = g.plan;
  j.graphSeq = g.seq;
  j.nodeCount = g.node_count;
  j.edgeCount = g.edge_count;
  j.step = Math.max(j.step, g.step);
}

function foldState(j, s) {
  if (s.seq > j.seq) missed(j, s.seq);
  if (j.state && j.state.step >= s.step) return;
  if (s.last_return !== null && (!j.state || j.state.episode !== s.episode)) {
    j.returns.push(s.last_return);
    if (j.returns.length > 4096) j.returns.shift();
  }
  j.step = Math.max(j.step, s.step);
  j.state = s;
}

function logEvent(prefix, e) {
  model.events.unshift({ prefix, e });
  if (model.events.length > EVENTS_KEPT) model.events.pop();
  dirty.events = true;
}

function end(prefix) {
  model.ended.add(prefix);
}

function foldSnapshot(prefix, s) {
  model.runs.set(prefix, s.run);
  if (s.run_ended) end(prefix);
  const j = job(prefix, s.experiment, s.agent, s.seed);
  if (j.gap && s.seq >= j.missedBelow) {
    j.graphSeq = null;
    j.gap = false;
  }
  j.seq = Math.max(j.seq, s.seq);
  j.budget = s.budget;
  j.step = Math.max(j.step, s.step);
  j.phase = s.phase ?? j.phase;
  j.done = j.done || s.done;
  j.error = s.error ?? j.error;
  if (s.state) foldState(j, s.state);
  if (s.graph) foldGraph(j, s.graph);
  for (const m of s.metrics) foldMetric(j, m);
  model.page.snapshots++;
}

// One frame of the server: {key, message}, {stats}, {hello} or {lagged}.
function receive(frame) {
  model.page.frames++;
  model.lastFrame = Date.now();
  if (frame.hello) {
    model.keyexpr = frame.hello.keyexpr;
    document.getElementById("keyexpr").textContent = model.keyexpr;
    return;
  }
  if (frame.stats) {
    model.server = frame.stats;
    dirty.counts = true;
    return;
  }
  if (frame.lagged !== undefined) {
    model.page.lagged += frame.lagged;
    askSnapshots(null);
    return;
  }
  const m = frame.message;
  if (!m || m.schema !== SCHEMA || typeof frame.key !== "string") throw new Error("not a reach/v4 frame");
  const prefix = prefixOf(frame.key);
  check(m);
  const j = (x) => job(prefix, x.experiment, x.agent, x.seed);
  switch (m.kind) {
    case "state": {
      const v = j(m);
      foldState(v, m);
      if (v.id === model.selected) dirty.world = true;
      dirty.jobs = true;
      break;
    }
    case "graph": {
      const v = j(m);
      if (nextInStream(v, m.seq)) foldGraph(v, m);
      if (v.id === model.selected) dirty.world = true;
      dirty.jobs = true;
      break;
    }
    case "metric": {
      const v = j(m);
      if (nextInStream(v, m.seq)) foldMetric(v, m);
      dirty.charts = dirty.jobs = true;
      break;
    }
    case "event": {
      if (m.run) model.runs.set(prefix, m.run);
      logEvent(prefix, m);
      if (m.agent !== null && m.seed !== null) {
        const v = job(prefix, m.experiment, m.agent, m.seed);
        if (!nextInStream(v, m.seq)) break;
        if (m.budget !== null) v.budget = m.budget;
        if (m.phase !== null) v.phase = m.phase;
        if (m.step !== null) v.step = Math.max(v.step, m.step);
        if (m.event === "job_end") {
          v.done = true;
          v.error = m.error;
        }
      } else if (m.event === "run_end") {
        end(prefix);
      }
      dirty.jobs = dirty.spec = true;
      break;
    }
    case "snapshot":
      foldSnapshot(prefix, m);
      dirty.all();
      break;
    default:
      throw new Error(`unknown kind ${m.kind}`);
  }
}

// What the folding relies on, checked before anything is folded (the
// server forwards only messages that parsed, but the page trusts no one).
function check(m) {
  const is = (v, type) => typeof v === type;
  const array = (v) => Array.isArray(v);
  const job = m.kind === "event" ? m.agent !== null || m.seed !== null : true;
  if (!is(m.experiment, "string") || !Number.isInteger(m.seq)) throw new Error("no experiment or seq");
  if (job && (!is(m.agent, "string") || !Number.isInteger(m.seed))) throw new Error("no job");
  const ok = {
    state: () => array(m.position) && array(m.goal) && Number.isInteger(m.step) && Number.isInteger(m.episode) &&
      (m.lidar == null || (is(m.lidar.heading, "number") && array(m.lidar.ranges))) &&
      (m.road == null || (array(m.road.red) && array(m.road.green) && array(m.road.targets))),
    graph: () => array(m.nodes) && array(m.edges) && array(m.plan) && Number.isInteger(m.step) &&
      m.nodes.every((n) => Number.isInteger(n.id) && array(n.position)) &&
      m.edges.every((e) => Number.isInteger(e.id) && Number.isInteger(e.from) && Number.isInteger(e.to)),
    metric: () => is(m.metric, "string") && Number.isInteger(m.step),
    event: () => is(m.event, "string"),
    snapshot: () => m.run && array(m.run.agents) && array(m.metrics) && (m.graph === null || array(m.graph.nodes)),
  }[m.kind];
  if (!ok || !ok()) throw new Error(`a ${m.kind} message the page cannot read`);
}

function safely(frame) {
  try {
    receive(frame);
  } catch (err) {
    model.page.bad++;
    dirty.counts = true;
  }
  schedule();
}

// ------------------------------------------------------------ the feed

async function askSnapshots(job) {
  const selector = job ? `${job.prefix}/${keyChunk(job.agent)}/${job.seed}` : "*";
  const asked = model.asked.get(selector);
  if (asked && Date.now() - asked < IDLE_MS) return;
  model.asked.set(selector, Date.now());
  try {
    const url = job ? `/api/snapshot?job=${encodeURIComponent(selector)}` : "/api/snapshot";
    const response = await fetch(url, { cache: "no-store" });
    if (!response.ok || !response.body) return;
    // one frame a line, each drawn as it comes
    const reader = response.body.pipeThrough(new TextDecoderStream()).getReader();
    let buffer = "";
    for (;;) {
      const { value, done } = await reader.read();
      if (done) break;
      buffer += value;
      let end;
      while ((end = buffer.indexOf("\n")) >= 0) {
        const line = buffer.slice(0, end);
        buffer = buffer.slice(end + 1);
        if (!line) continue;
        let f;
        try {
          f = JSON.parse(line);
        } catch (err) {
          model.page.bad++;
          continue;
        }
        safely(f);
        dirty.all();
        schedule();
      }
    }
  } catch (err) {
    model.page.bad++;
  }
}

// jobs whose run's start was not seen, that missed a message, or of an ended run with no end of their own
function wanted() {
  const out = [];
  for (const j of model.jobs.values()) {
    if (!model.runs.has(j.prefix) || j.gap || (!j.done && model.ended.has(j.prefix))) out.push(j);
  }
  return out;
}

function allEnded() {
  return model.runs.size > 0 && [...model.runs.keys()].every((p) => model.ended.has(p));
}

function setStatus(state, text) {
  const el = document.getElementById("status");
  el.dataset.state = state;
  el.textContent = text;
}

function connect() {
  const ws = new WebSocket(`ws://${location.host}/api/feed`);
  setStatus("connecting", "connecting…");
  ws.onopen = () => {
    setStatus("open", "live");
    // subscribed first, so nothing falls between the snapshot and the stream
    model.asked.delete("*");
    askSnapshots(null);
  };
  ws.onmessage = (event) => {
    let frame;
    try {
      frame = JSON.parse(event.data);
    } catch (err) {
      model.page.bad++;
      dirty.counts = true;
      return;
    }
    safely(frame);
  };
  ws.onclose = () => {
    setStatus("closed", "disconnected: retrying");
    setTimeout(connect, IDLE_MS);
  };
}

setInterval(() => {
  for (const j of wanted()) askSnapshots(j);
  // a quiet stream while a run has not ended: ask again, in case its end was lost
  if (Date.now() - model.lastFrame > IDLE_MS && model.runs.size && !allEnded()) askSnapshots(null);
}, 500);

// ------------------------------------------------------------ drawing

const dirty = {
  jobs: true, world: true, charts: true, spec: true, events: true, counts: true,
  all() {
    this.jobs = this.world = this.charts = this.spec = this.events = this.counts = true;
  },
  any() {
    return this.world || this.slow();
  },
  slow() {
    return this.jobs || this.charts || this.spec || this.events || this.counts;
  },
};

// A frame only when something changed: an idle page asks the browser for
// nothing. The world is redrawn at most WORLD_MS apart, the lists, charts
// and counts at most SLOW_MS apart: a run's states come faster than anyone
// reads them, and every redraw is raster work the browser does on the cores
// the run needs. What waits for its turn waits on a timer, asking no frames.
const WORLD_MS = 200;
const SLOW_MS = 1000;
let lastWorld = -Infinity;
let lastSlow = -Infinity;
let later = null;
let scheduled = false;
function schedule() {
  if (!scheduled && later === null) {
    scheduled = true;
    requestAnimationFrame(frame);
  }
}

// What the user did is drawn at the next frame, whatever the cadence.
function scheduleNow() {
  if (later !== null) {
    clearTimeout(later);
    later = null;
  }
  lastWorld = lastSlow = -Infinity;
  schedule();
}

function selectedJob() {
  return model.selected === null ? null : model.jobs.get(model.selected) || null;
}

function headline(j) {
  for (const name of HEADLINES) if (j.metrics.has(name)) return name;
  for (const name of j.metrics.keys()) if (!GRAPH_METRICS.includes(name)) return name;
  return null;
}

function lastValue(series) {
  let best = null;
  for (const [step, v] of series) if (best === null || step > best[0]) best = [step, v];
  return best ? best[1] : null;
}

function fmt(v) {
  if (v === null || v === undefined) return "–";
  if (Number.isInteger(v)) return String(v);
  return Math.abs(v) >= 100 ? v.toFixed(1) : v.toFixed(3);
}

function sortedJobs() {
  return [...model.jobs.values()].sort(
    (a, b) => a.prefix.localeCompare(b.prefix) || a.agent.localeCompare(b.agent) || a.seed - b.seed,
  );
}

function drawJobs() {
  const list = document.getElementById("jobs");
  const jobs = sortedJobs();
  while (list.children.length > jobs.length) list.lastChild.remove();
  while (list.children.length < jobs.length) {
    const li = document.createElement("li");
    li.innerHTML = '<div class="name"></div><div class="meta"></div>';
    li.addEventListener("click", () => {
      model.selected = li.dataset.id;
      dirty.all();
      scheduleNow();
    });
    list.appendChild(li);
  }
  jobs.forEach((j, k) => {
    const li = list.children[k];
    setDataset(li, { id: j.id, agent: j.agent, seed: j.seed, prefix: j.prefix });
    const h = headline(j);
    const points = j.metrics.get("accuracy");
    setDataset(li, { accuracyPoints: points ? points.size : 0 });
    const className = [
      j.id === model.selected ? "selected" : "",
      j.done ? (j.error ? "failed" : "done") : "",
      j.gap ? "gap" : "",
    ].join(" ");
    if (li.className !== className) li.className = className;
    if (li.title !== (j.error || "")) li.title = j.error || "";
    setText(li.children[0], `${j.experiment} · ${j.agent} · seed ${j.seed}`);
    const parts = [];
    if (h) parts.push(`${h} ${fmt(lastValue(j.metrics.get(h)))}`);
    if (j.graphSeq !== null) parts.push(`graph ${j.nodes.size}n/${j.edges.size}e`);
    parts.push(j.budget ? `${Math.round((100 * j.step) / j.budget)} %` : `step ${j.step}`);
    setText(li.children[1], parts.join(" · "));
  });
}

// Set an element's text only when it changed: writing the same text is
// still a layout of its box.
function setText(el, text) {
  if (el.textContent !== text) el.textContent = text;
}

// The same for data attributes (a change restyles the element).
function setDataset(el, values) {
  for (const [k, v] of Object.entries(values)) {
    const text = String(v);
    if (el.dataset[k] !== text) el.dataset[k] = text;
  }
}

function drawWorld() {
  const j = selectedJob();
  const canvas = document.getElementById("world");
  const world = j ? (model.runs.get(j.prefix) || {}).world || null : null;
  ReachWorld.draw(canvas, world, j, model.showGraph);
  const legend = document.getElementById("legend");
  if (legend.dataset.world !== canvas.dataset.world) legend.dataset.world = canvas.dataset.world;
  const title = document.getElementById("job-title");
  const info = document.getElementById("agent-info");
  const size = document.getElementById("graph-size");
  if (!j) return;
  const ended = j.done ? (j.error ? ` · failed: ${j.error}` : " · done") : "";
  setText(title, `${j.experiment} · ${j.agent} seed ${j.seed} · step ${j.step}${j.budget ? "/" + j.budget : ""}` +
    `${j.phase ? " · " + j.phase : ""}${ended}${j.gap ? " · messages missed: asking the snapshot" : ""}`);
  const s = j.state;
  const p = (v) => (v ? `(${v.map((x) => fmt(x)).join(", ")})` : "–");
  setText(info, s
    ? `agent ${p(s.position)} · goal ${p(s.goal)} · episode ${s.episode} · return ${fmt(s.episode_return)}`
    : "no state yet");
  setDataset(size, { nodes: j.nodes.size, edges: j.edges.size });
  const pruned = [...j.edges.values()].filter((e) => e.pruned).length;
  setText(size, j.graphSeq === null ? "no graph" : `graph ${j.nodes.size} nodes, ${j.edges.size} edges (${pruned} pruned), plan ${j.plan.length}`);
}

function drawSpec() {
  const j = selectedJob();
  const dl = document.getElementById("spec");
  const run = j ? model.runs.get(j.prefix) : null;
  const rows = [];
  if (run) {
    rows.push(["prefix", j.prefix], ["experiment", run.experiment], ["env", `${run.env} (${run.env_kind})`],
      ["agents", run.agents.join(", ")], ["seeds", run.seeds.join(", ")], ["budget", `${run.budget} steps`],
      ["state every", `${run.state_every} steps`]);
    const w = run.world;
    if (w) {
      const what = { blocks: `${w.width} × ${w.height} block maze`, walls: `${w.width} × ${w.height} thin walls`,
        roads: `${(w.names || []).length} nodes, ${(w.roads || []).length} roads`, arena: w.size ? `${w.size[0]} × ${w.size[1]} m arena` : "arena" }[w.kind];
      rows.push(["world", what || w.kind]);
    }
    rows.push(["status", model.ended.has(j.prefix) ? "ended" : "running"]);
  }
  dl.replaceChildren(...rows.flatMap(([k, v]) => {
    const dt = document.createElement("dt"), dd = document.createElement("dd");
    dt.textContent = k;
    dd.textContent = v;
    return [dt, dd];
  }));
}

function drawEvents() {
  const ol = document.getElementById("events");
  ol.replaceChildren(...model.events.slice(0, 100).map(({ prefix, e }) => {
    const li = document.createElement("li");
    const who = e.agent !== null ? `${e.agent} seed ${e.seed}` : prefix;
    const what = e.event === "phase" ? `phase ${e.phase}` : e.event.replace("_", " ");
    const step = document.createElement("span");
    step.className = "step";
    step.textContent = e.step !== null ? ` @${e.step}` : "";
    li.textContent = `${who}: ${what}${e.error ? " — " + e.error : ""}`;
    li.appendChild(step);
    return li;
  }));
}

function drawCounts() {
  const s = model.server || {};
  const set = (id, v) => (document.getElementById(id).textContent = v ?? 0);
  set("received", s.received);
  set("rejected", s.rejected);
  set("dropped", s.dropped);
  set("tabs", s.tabs);
  set("frames", model.page.frames);
  set("snapshots", model.page.snapshots);
  set("bad", model.page.bad);
  set("lagged", model.page.lagged);
  document.getElementById("last-rejection").textContent = s.last_rejection ? `last: ${s.last_rejection}` : "";
}

// ------------------------------------------------------------ charts

const PALETTE = ["#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f"];
const charts = new Map(); // metric → {plot, signature, el}

function fade(hex, alpha) {
  const n = parseInt(hex.slice(1), 16);
  return `rgba(${n >> 16},${(n >> 8) & 255},${n & 255},${alpha})`;
}

// per agent of the selected job's run: mean and mean ± std over seeds at every step
function curves(metric, prefix) {
  const byAgent = new Map();
  let points = 0;
  for (const j of model.jobs.values()) {
    if (j.prefix !== prefix) continue;
    const series = j.metrics.get(metric);
    if (!series) continue;
    points += series.size;
    if (!byAgent.has(j.agent)) byAgent.set(j.agent, []);
    byAgent.get(j.agent).push(series);
  }
  const steps = new Set();
  for (const list of byAgent.values()) for (const s of list) for (const k of s.keys()) steps.add(k);
  const xs = [...steps].sort((a, b) => a - b);
  const agents = [...byAgent.keys()].sort();
  const data = [xs];
  for (const a of agents) {
    const mean = [], lo = [], hi = [];
    for (const x of xs) {
      const vs = byAgent.get(a).map((s) => s.get(x)).filter((v) => v !== undefined);
      if (!vs.length) {
        mean.push(null); lo.push(null); hi.push(null);
        continue;
      }
      const m = vs.reduce((p, v) => p + v, 0) / vs.length;
      const sd = Math.sqrt(vs.reduce((p, v) => p + (v - m) * (v - m), 0) / vs.length);
      mean.push(m); lo.push(m - sd); hi.push(m + sd);
    }
    data.push(mean, lo, hi);
  }
  return { agents, data, points };
}

function makeChart(el, metric, agents, width) {
  const series = [{ label: "step" }];
  const bands = [];
  agents.forEach((a, k) => {
    const c = PALETTE[k % PALETTE.length];
    const base = series.length;
    series.push({ label: `${a} mean`, stroke: c, width: 2, spanGaps: true, points: { show: true, size: 4 } });
    series.push({ label: `${a} −σ`, stroke: fade(c, 0.25), width: 1, spanGaps: true, points: { show: false } });
    series.push({ label: `${a} +σ`, stroke: fade(c, 0.25), width: 1, spanGaps: true, points: { show: false } });
    bands.push({ series: [base + 2, base + 1], fill: fade(c, 0.15) });
  });
  const state = { zoomed: false };
  const plot = new uPlot({
    width, height: 180, series, bands,
    scales: { x: { time: false } },
    axes: [{ label: "env steps" }, { label: metric }],
    cursor: { drag: { x: true, y: false } },
    hooks: {
      setSelect: [() => (state.zoomed = true)],
      ready: [(u) => u.over.addEventListener("dblclick", () => (state.zoomed = false))],
    },
  }, [[]].concat(agents.flatMap(() => [[], [], []])), el);
  return { plot, state };
}

function drawCharts() {
  const box = document.getElementById("charts");
  const j = selectedJob();
  if (!j) return;
  const names = new Set();
  for (const v of model.jobs.values()) if (v.prefix === j.prefix) for (const k of v.metrics.keys()) names.add(k);
  // evaluations first (the headline first), then the graph's size
  const order = [...names].sort((a, b) => {
    const rank = (n) => (HEADLINES.includes(n) ? HEADLINES.indexOf(n) : GRAPH_METRICS.includes(n) ? 100 + GRAPH_METRICS.indexOf(n) : 50);
    return rank(a) - rank(b) || a.localeCompare(b);
  });
  for (const [name, c] of charts) {
    if (!names.has(name) || c.prefix !== j.prefix) {
      c.plot.destroy();
      c.el.remove();
      charts.delete(name);
    }
  }
  const width = Math.max(300, box.clientWidth - 4);
  let shown = 0;
  for (const name of order) {
    const { agents, data, points } = curves(name, j.prefix);
    const signature = agents.join("\u0000");
    let c = charts.get(name);
    if (c && (c.signature !== signature || Math.abs(c.width - width) > 20)) {
      c.plot.destroy();
      c.el.remove();
      charts.delete(name);
      c = null;
    }
    if (!c) {
      const el = document.createElement("div");
      el.className = "chart";
      el.dataset.metric = name;
      const h = document.createElement("h3");
      h.textContent = GRAPH_METRICS.includes(name) ? `graph ${name.replace("_", " ")}` : name;
      el.appendChild(h);
      box.appendChild(el);
      c = { el, signature, prefix: j.prefix, width, ...makeChart(el, name, agents, width) };
      charts.set(name, c);
    }
    // keeps the order, moving an element only when it is out of place (a
    // move is layout and paint for the whole panel)
    if (box.children[shown] !== c.el) box.insertBefore(c.el, box.children[shown] || null);
    shown++;
    // a chart is redrawn only when its points changed
    const key = `${points}/${data[0].length}/${data[0][data[0].length - 1]}`;
    if (c.key === key) continue;
    c.key = key;
    c.el.dataset.points = points;
    c.el.dataset.steps = data[0].length;
    c.plot.setData(data, !c.state.zoomed);
  }
}

// ------------------------------------------------------------ the frame loop

function frame(now) {
  scheduled = false;
  try {
    if (dirty.world && now - lastWorld >= WORLD_MS) {
      lastWorld = now;
      dirty.world = false;
      drawWorld();
    }
    if (now - lastSlow >= SLOW_MS) {
      lastSlow = now;
      if (dirty.jobs) { dirty.jobs = false; drawJobs(); }
      if (dirty.charts) { dirty.charts = false; drawCharts(); }
      if (dirty.spec) { dirty.spec = false; drawSpec(); }
      if (dirty.events) { dirty.events = false; drawEvents(); }
      if (dirty.counts) { dirty.counts = false; drawCounts(); }
    }
  } catch (err) {
    model.page.bad++;
  }
  // what is left waits for its turn, on a timer (no frames are asked meanwhile)
  if (dirty.any() && later === null) {
    const t = performance.now();
    const slowDue = dirty.slow() ? lastSlow + SLOW_MS : Infinity;
    const worldDue = dirty.world ? lastWorld + WORLD_MS : Infinity;
    later = setTimeout(() => {
      later = null;
      schedule();
    }, Math.max(0, Math.min(slowDue, worldDue) - t));
  }
}

document.getElementById("show-graph").addEventListener("change", (e) => {
  model.showGraph = e.target.checked;
  dirty.world = true;
  scheduleNow();
});
window.addEventListener("resize", () => {
  dirty.all();
  scheduleNow();
});
setInterval(() => {
  dirty.counts = true;
  schedule();
}, 1000);

connect();
schedule();
