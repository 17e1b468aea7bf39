// The screenshots of docs/watch-web.md: a script runs, publishing, with
// `reach watch --web` and Chromium on it; after SECS seconds the page is
// photographed with the job JOB (its place in the list, from 0) chosen.
//
//   node tests/web/screenshots.mjs SCRIPT OUT.png [SECS] [JOB] [--seeds LIST]
//   (REACH_BIN: default target/debug/reach)

import { spawn } from "node:child_process";
import { mkdtempSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import net from "node:net";
import path from "node:path";
import { fileURLToPath } from "node:url";
import puppeteer from "puppeteer-core";

const here = path.dirname(fileURLToPath(import.meta.url));
const REACH = process.env.REACH_BIN || path.join(here, "../../target/debug/reach");
const [script, out, secs = "8", job = "0", ...extra] = process.argv.slice(2);
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

const port = await new Promise((resolve) => {
  const s = net.createServer();
  s.listen(0, "127.0.0.1", () => {
    const { port } = s.address();
    s.close(() => resolve(port));
  });
});
const dir = mkdtempSync(path.join(tmpdir(), "reach-shot-"));
writeFileSync(path.join(dir, "z.json5"), "{ scouting: { multicast: { enabled: false }, gossip: { enabled: false } } }\n");
const web = spawn(REACH, ["watch", "reach/**", "--web", "127.0.0.1:0", "--zenoh-config", "z.json5",
  "--listen", `tcp/127.0.0.1:${port}`], { cwd: dir, stdio: ["ignore", "ignore", "pipe"] });
let text = "";
web.stderr.on("data", (d) => (text += d));
let url = null;
while (!url) {
  const m = text.match(/the dashboard is at (http:\/\/[^ ]+\/)/);
  url = m && m[1];
  await sleep(50);
}
const run = spawn(REACH, ["run", path.resolve(script), "-q", "--no-plots", "--out", path.join(dir, "out"),
  "--publish", "reach/shot", "--zenoh-config", "z.json5", "--connect", `tcp/127.0.0.1:${port}`, ...extra],
{ cwd: dir, stdio: "inherit" });
const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
  defaultViewport: { width: 1400, height: 800, deviceScaleFactor: 1 },
});
const page = await browser.newPage();
await page.goto(url);
await sleep(+secs * 1000);
const items = await page.$$("#jobs li");
if (items[+job]) await items[+job].click();
await sleep(600);
await page.screenshot({ path: out });
console.log(`wrote ${out}`);
await browser.close();
run.kill("SIGINT");
web.kill("SIGINT");
