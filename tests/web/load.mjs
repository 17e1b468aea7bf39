// The load of `reach watch --web`: a measurement, not a test (run it by
// hand; docs/watch-web.md has its figures). tests/web/load.reach (the quick
// start's 4 jobs, publishing state every 10 steps) runs PAIRS times with
// the dashboard and 3 Chromium windows open on it, and PAIRS times without
// either, alternating, so a shared machine's drift falls on both alike.
// Reported: each run's wall time, the windows' frame times (deltas between
// requestAnimationFrame callbacks, measured in the page), and the
// dashboard server's resident memory, sampled every second.
//
//   node tests/web/load.mjs   (REACH_BIN: default target/release/reach; PAIRS: default 3; BUDGET: steps a job;
//                              SERVER_ONLY=1: the dashboard with no browser against none;
//                              BLANK=1: a third arm, the same browser with its 3 windows blank
//                              and no dashboard, so the dashboard's own share shows apart
//                              from what an open browser costs anyway;
//                              by default the page's own frames are timed (from its
//                              requestAnimationFrame call to the end of its drawing);
//                              PROBE=1: a frame asked every 100 ms and timed instead;
//                              RAF_LOOP=1: the deltas of a requestAnimationFrame loop)
//
// Besides wall times, each arm reports the CPU time (cores, user + sys) the
// dashboard server and the browser's processes took while the run ran.

import { spawn } from "node:child_process";
import { mkdtempSync, writeFileSync, readFileSync, readdirSync } from "node:fs";
import { tmpdir } from "node:os";
import net from "node:net";
import path from "node:path";
import { fileURLToPath } from "node:url";
import puppeteer from "puppeteer-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const REACH = process.env.REACH_BIN || path.join(here, "../../target/release/reach");
const CHROMIUM = process.env.CHROMIUM || "/usr/bin/chromium";
const PAIRS = +(process.env.PAIRS || 3);
const TABS = 3;
// a smaller budget for a slower build (the script's is 100,000 steps a job)
const BUDGET = process.env.BUDGET || null;
// SERVER_ONLY=1: the dashboard subscribed but no browser, against no dashboard
const SERVER_ONLY = !!process.env.SERVER_ONLY;
// PROBE=1: the frame latency of one frame asked every 100 ms, and the page's
// tasks over 50 ms, instead of the deltas of a requestAnimationFrame loop
// (which itself keeps each renderer producing 60 frames a second)
const PROBE = !!process.env.PROBE;
// RAF_LOOP=1: a requestAnimationFrame loop's deltas (which keeps every renderer at 60 frames a second)
const RAF_LOOP = !!process.env.RAF_LOOP;
const NO_SCOUTING = "{ scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }\n";
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

function freePort() {
  return new Promise((resolve) => {
    const s = net.createServer();
    s.listen(0, "127.0.0.1", () => {
      const { port } = s.address();
      s.close(() => resolve(port));
    });
  });
}

function start(args, dir) {
  const child = spawn(REACH, args, { cwd: dir, stdio: ["ignore", "ignore", "pipe"] });
  child.stderrText = "";
  child.stderr.on("data", (d) => (child.stderrText += d));
  child.exited = new Promise((resolve) => child.on("exit", (code) => resolve(code)));
  return child;
}

function rssKiB(pid) {
  try {
    const m = readFileSync(`/proc/${pid}/status`, "utf8").match(/VmRSS:\s+(\d+) kB/);
    return m ? +m[1] : null;
  } catch {
    return null;
  }
}

// CPU seconds (user + sys) of a process and every descendant now alive, from /proc
function treeCpuSeconds(root) {
  const stats = [];
  for (const d of readdirSync("/proc")) {
    if (!/^\d+$/.test(d)) continue;
    try {
      const s = readFileSync(`/proc/${d}/stat`, "utf8");
      // fields after the command (which may hold spaces) start at ") "
      const f = s.slice(s.lastIndexOf(")") + 2).split(" ");
      stats.push({ pid: +d, ppid: +f[1], ticks: +f[11] + +f[12] });
    } catch {
      // gone between the listing and the read
    }
  }
  const inTree = new Set([root]);
  let grew = true;
  while (grew) {
    grew = false;
    for (const s of stats) if (!inTree.has(s.pid) && inTree.has(s.ppid)) { inTree.add(s.pid); grew = true; }
  }
  return stats.filter((s) => inTree.has(s.pid)).reduce((a, s) => a + s.ticks, 0) / 100;
}

const quantile = (xs, q) => {
  const s = [...xs].sort((a, b) => a - b);
  return s.length ? s[Math.min(s.length - 1, Math.floor(q * s.length))] : NaN;
};

// arm: "none" (no dashboard, no browser), "blank" (the browser, windows blank), "tabs" (the dashboard, open in them)
async function once(arm, k) {
  const withTabs = arm === "tabs";
  const dir = mkdtempSync(path.join(tmpdir(), "reach-load-"));
  writeFileSync(path.join(dir, "z.json5"), NO_SCOUTING);
  const script = readFileSync(path.join(here, "load.reach"), "utf8");
  writeFileSync(path.join(dir, "load.reach"), BUDGET ? script.replace("budget: 100_000 steps", `budget: ${BUDGET} steps`) : script);
  const zport = await freePort();
  let web = null, browser = null, pages = [], rss = [], sampler = null, url = null;
  const runArgs = ["run", "load.reach", "-q", "--no-plots", "--zenoh-config", "z.json5"];
  if (withTabs) {
    web = start(["watch", "reach/load/**", "--web", "127.0.0.1:0", "--zenoh-config", "z.json5",
      "--listen", `tcp/127.0.0.1:${zport}`], dir);
    while (!url) {
      const m = web.stderrText.match(/the dashboard is at (http:\/\/[^ ]+\/)/);
      url = m && m[1];
      await sleep(50);
    }
  }
  if ((withTabs && !SERVER_ONLY) || arm === "blank") {
    browser = await puppeteer.launch({
      executablePath: CHROMIUM, headless: true,
      args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
      defaultViewport: { width: 1400, height: 800, deviceScaleFactor: 1 },
    });
    // one window each, so every one is visible and draws
    const cdp = await browser.target().createCDPSession();
    for (let t = 0; t < TABS; t++) {
      await cdp.send("Target.createTarget", { url: "about:blank", newWindow: true });
    }
    await sleep(500);
    pages = (await browser.pages()).filter((p) => p.url() === "about:blank").slice(0, TABS);
    for (const p of pages) {
      await p.setViewport({ width: 1400, height: 800, deviceScaleFactor: 1 });
      if (PROBE) {
        // ask one frame every 100 ms and time how long it takes to come (the
        // page's responsiveness, without keeping the renderer at 60 frames a
        // second as a rAF loop does); and every task over 50 ms
        await p.evaluateOnNewDocument(() => {
          window.__frames = [];
          window.__long = [];
          new PerformanceObserver((l) => l.getEntries().forEach((e) => window.__long.push(e.duration)))
            .observe({ type: "longtask", buffered: true });
          setInterval(() => {
            const asked = performance.now();
            requestAnimationFrame(() => window.__frames.push(performance.now() - asked));
          }, 100);
        });
      } else if (RAF_LOOP) {
        await p.evaluateOnNewDocument(() => {
          window.__frames = [];
          const loop = (t) => {
            window.__frames.push(t);
            requestAnimationFrame(loop);
          };
          requestAnimationFrame(loop);
        });
      } else {
        // passive: time only the frames the page itself asks for, from its
        // requestAnimationFrame call to the end of its callback (how late
        // its drawing is, and how long it takes), asking none of its own;
        // and every task over 50 ms
        await p.evaluateOnNewDocument(() => {
          window.__frames = [];
          window.__long = [];
          new PerformanceObserver((l) => l.getEntries().forEach((e) => window.__long.push(e.duration)))
            .observe({ type: "longtask", buffered: true });
          const raf = window.requestAnimationFrame.bind(window);
          window.requestAnimationFrame = (cb) => {
            const asked = performance.now();
            return raf((t) => {
              try {
                cb(t);
              } finally {
                window.__frames.push(performance.now() - asked);
              }
            });
          };
        });
      }
      if (url) await p.goto(url);
    }
  }
  if (arm === "blank") await sleep(1000);
  if (withTabs) {
    await sleep(1000);
    for (const p of pages) p.startMetrics = await p.metrics();
    runArgs.push("--connect", `tcp/127.0.0.1:${zport}`);
    sampler = setInterval(() => rss.push(rssKiB(web.pid)), 1000);
  }
  const cpu0 = { web: web ? treeCpuSeconds(web.pid) : 0, browser: browser ? treeCpuSeconds(browser.process().pid) : 0 };
  const t0 = performance.now();
  // bash's `time -p` adds the run's own CPU time (user + sys), which other load on the machine moves less
  const run = spawn("bash", ["-c", 'time -p "$0" "$@"', REACH, ...runArgs], { cwd: dir, stdio: ["ignore", "ignore", "pipe"] });
  let err = "";
  run.stderr.on("data", (d) => (err += d));
  const code = await new Promise((resolve) => run.on("exit", resolve));
  const seconds = (performance.now() - t0) / 1000;
  if (code !== 0) throw new Error(`run ${k} failed: ${err}`);
  const cpu = ["user", "sys"].map((w) => +(err.match(new RegExp(`^${w} ([\\d.]+)`, "m")) || [0, NaN])[1]);
  const out = { arm, seconds, cpu_seconds: +(cpu[0] + cpu[1]).toFixed(2) };
  // what the dashboard and the browser took from the machine while the run ran, in cores
  if (web) out.server_cores = +((treeCpuSeconds(web.pid) - cpu0.web) / seconds).toFixed(4);
  if (browser) out.browser_cores = +((treeCpuSeconds(browser.process().pid) - cpu0.browser) / seconds).toFixed(4);
  if (arm === "blank") await browser.close();
  if (withTabs && SERVER_ONLY) {
    clearInterval(sampler);
    const kib = rss.filter((x) => x !== null);
    out.rss = { first: kib[0], max: Math.max(...kib), last: kib[kib.length - 1], samples: kib.length };
    web.kill("SIGINT");
    await web.exited;
  } else if (withTabs) {
    clearInterval(sampler);
    const deltas = [];
    const perTab = [];
    const longTasks = [];
    for (const p of pages) {
      const frames = await p.evaluate(() => window.__frames);
      // a rAF loop records times, so its frames are the deltas; the probe and the passive timing record latencies
      const d = RAF_LOOP ? frames.slice(1).map((t, i) => t - frames[i]) : frames;
      if (!RAF_LOOP) longTasks.push(...(await p.evaluate(() => window.__long)));
      // the renderer's main thread: busy (TaskDuration) and in the page's script, per second of the run
      const m = await p.metrics();
      const busy = (m.TaskDuration - p.startMetrics.TaskDuration) / seconds;
      const script = (m.ScriptDuration - p.startMetrics.ScriptDuration) / seconds;
      perTab.push({ frames: frames.length, p99: quantile(d, 0.99), max: Math.max(...d),
        main_thread_busy: +busy.toFixed(4), script: +script.toFixed(4) });
      deltas.push(...d);
    }
    const shown = await pages[0].evaluate(() => ({
      jobs: document.querySelectorAll("#jobs li").length,
      frames: +document.getElementById("frames").textContent,
      lagged: +document.getElementById("lagged").textContent,
    }));
    const stats = await (await fetch(new URL("/api/stats", pages[0].url()))).json();
    out.frames = {
      n: deltas.length, p50: quantile(deltas, 0.5), p95: quantile(deltas, 0.95), p99: quantile(deltas, 0.99),
      max: Math.max(...deltas), over50: deltas.filter((d) => d > 50).length, perTab,
    };
    if (!RAF_LOOP) out.frames.long_tasks = { n: longTasks.length, max: longTasks.length ? Math.max(...longTasks) : 0 };
    const kib = rss.filter((x) => x !== null);
    out.rss = { first: kib[0], max: Math.max(...kib), last: kib[kib.length - 1], samples: kib.length };
    out.page = shown;
    out.server = stats.stats;
    await browser.close();
    web.kill("SIGINT");
    await web.exited;
  }
  return out;
}

const results = [];
const arms = process.env.BLANK ? ["none", "blank", "tabs"] : ["none", "tabs"];
for (let k = 0; k < PAIRS; k++) {
  // alternate the order, so drift falls on every arm alike
  const order = k % 2 === 0 ? arms : [...arms].reverse();
  for (const arm of order) {
    const r = await once(arm, results.length);
    results.push(r);
    console.log(JSON.stringify(r));
  }
}
const mean = (xs) => xs.reduce((a, b) => a + b, 0) / xs.length;
const of = (arm, f) => results.filter((r) => r.arm === arm).map(f);
// the dashboard's arm against each other arm, pair by pair
const against = (base) => {
  const b = of(base, (r) => r.seconds), t = of("tabs", (r) => r.seconds);
  const pairs = b.map((x, i) => (t[i] - x) / x);
  const cb = of(base, (r) => r.cpu_seconds), ct = of("tabs", (r) => r.cpu_seconds);
  return {
    [`${base}_s`]: b, tabs_s: t,
    paired_change_percent: pairs.map((x) => +(100 * x).toFixed(2)),
    mean_change_percent: +(100 * mean(pairs)).toFixed(2),
    run_cpu_change_percent: cb.map((x, i) => +((100 * (ct[i] - x)) / x).toFixed(2)),
    browser_cores: { [base]: of(base, (r) => r.browser_cores ?? 0), tabs: of("tabs", (r) => r.browser_cores ?? 0) },
  };
};
console.log(JSON.stringify({ against_none: against("none"), ...(process.env.BLANK ? { against_blank: against("blank") } : {}) }));
