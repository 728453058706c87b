// The dashboard in a real browser: start a live demo with --dashboard, open the page in
// headless Chromium, and check that the goal bars show the kitchen's goals, that their weights
// move, that the MAP goal is marked and that the step costs are shown; save a screenshot; then
// check that when the session is over the page offers it as a replay.
//
// Usage: node tests/browser/dashboard.mjs PATH/TO/goalfilter [SCREENSHOT.png]
import { spawn } from "node:child_process";
import { mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";
import { chromium } from "playwright-core";

const binary = process.argv[2];
const screenshot = process.argv[3] ?? join(tmpdir(), "goalfilter-dashboard.png");
if (!binary) {
  console.error("usage: node dashboard.mjs PATH/TO/goalfilter [SCREENSHOT.png]");
  process.exit(2);
}
const SECONDS = 25;
const port = 18000 + Math.floor(Math.random() * 1000);
const demo = spawn(binary, [
  "demo", "--dashboard", `127.0.0.1:${port}`, "--seconds", `${SECONDS}`, "--compare", "0", "--json",
], { stdio: ["ignore", "ignore", "pipe"] });
let stderr = "";
demo.stderr.on("data", d => { stderr += d; });
const url = await new Promise((resolve, reject) => {
  const timer = setTimeout(() => reject(new Error("no dashboard URL printed:\n" + stderr)), 20000);
  demo.stderr.on("data", () => {
    const m = stderr.match(/dashboard: (http:\/\/\S+)/);
    if (m) { clearTimeout(timer); resolve(m[1]); }
  });
  demo.on("exit", code => reject(new Error(`the demo ended (${code}) before its dashboard:\n${stderr}`)));
});

const fail = message => { throw new Error(message); };
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM ?? "/usr/bin/chromium",
  args: ["--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
    "--disable-background-networking", "--disable-component-update", "--disable-sync"],
});
try {
  const page = await (await browser.newContext({ viewport: { width: 1400, height: 950 } })).newPage();
  await page.goto(url);
  await page.waitForSelector("#goals .row", { timeout: 20000 });
  const read = () => page.$$eval("#goals .row", rows =>
    rows.map(r => ({ goal: r.dataset.goal, weight: Number(r.dataset.weight), map: r.classList.contains("map") })));
  const first = await read();
  const goal = /^[a-z_]+\([a-z_]+(, [a-z_]+)?\)$/;
  if (!first.every(r => goal.test(r.goal))) fail("goal bars without goal names: " + JSON.stringify(first));
  // The share outside the set (the belief's open world) has a bar of its own.
  const other = await page.textContent("#goals .other .name");
  if (other !== "none of these") fail("no bar for the share outside the set: " + other);
  const kitchen = ["oven", "microwave", "bread", "mug", "sponge", "plate", "coffee_pot"];
  if (!first.some(r => kitchen.some(o => r.goal.includes(o)))) fail("no kitchen goal: " + JSON.stringify(first));
  // Weights move as the simulated operator drives.
  let moved = false;
  for (let i = 0; i < 20 && !moved; i++) {
    await page.waitForTimeout(500);
    const now = await read();
    const before = Object.fromEntries(first.map(r => [r.goal, r.weight]));
    moved = now.some(r => r.goal in before && Math.abs(before[r.goal] - r.weight) > 1e-3)
      || now.map(r => r.goal).join() !== first.map(r => r.goal).join();
  }
  if (!moved) fail("the weights did not change in 10 s");
  // The MAP goal is marked: one row, the heaviest.
  const last = await read();
  const marked = last.filter(r => r.map);
  if (marked.length !== 1) fail("expected one MAP row, got " + JSON.stringify(last));
  const heaviest = Math.max(...last.map(r => r.weight));
  if (marked[0].weight !== heaviest) fail("the MAP row is not the heaviest: " + JSON.stringify(last));
  const status = await page.textContent("#status");
  if (!/step [0-9.]+ µs mean, [0-9.]+ µs max .* deadline misses at 100 Hz/.test(status)) {
    fail("no step costs in the status: " + status);
  }
  if (!/last set: \d+ goals of \d+ bins from \d+ proposals .*coverage [0-9.]+/.test(status)) {
    fail("no account of the last goal set in the status: " + status);
  }
  // A screenshot with some history on it: 15 s into the session.
  await page.waitForFunction(() => {
    const m = document.querySelector("#status").textContent.match(/^t ([0-9.]+) s/);
    return m && Number(m[1]) >= 15;
  }, null, { timeout: 30000 });
  await page.screenshot({ path: screenshot });
  // The session ends: the page gets it whole, stops at its end and offers the slider.
  await page.waitForSelector("#controls:not([hidden])", { timeout: (SECONDS + 30) * 1000 });
  const end = Number(await page.$eval("#slider", s => s.max));
  if (!(end > SECONDS - 2 && end <= SECONDS)) fail(`the replay ends at ${end} s, not near ${SECONDS} s`);
  const rows = await read();
  if (!rows.length) fail("no goal bars once the session was over");
  await page.$eval("#slider", s => { s.value = 5; s.dispatchEvent(new Event("input")); });
  const clock = await page.textContent("#clock");
  if (!clock.startsWith("5.0 /")) fail("the slider does not move the replay: " + clock);
  console.log(`dashboard ok: ${last.length} goals, MAP ${marked[0].goal} ${marked[0].weight}; `
    + `replay of ${end.toFixed(1)} s after the end; screenshot: ${screenshot}`);
} finally {
  await browser.close();
  demo.kill();
}
