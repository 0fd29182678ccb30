// Test harness of the console's browser tests: starts the real `absbench console` on a free loopback
// port with a fresh --data folder, drives Debian's Chromium headless through playwright-core, saves
// screenshots under target/console-screenshots/. Every wait is bounded.
import { spawn, execFileSync } from "node:child_process";
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { chromium } from "playwright-core";

const here = path.dirname(fileURLToPath(import.meta.url));
export const repoRoot = path.resolve(here, "../../../..");
export const screenshotDir = path.join(repoRoot, "target", "console-screenshots");
export const chromiumPath = process.env.CHROMIUM || "/usr/bin/chromium";

export function absbenchBin() {
  const bin = process.env.ABSBENCH_BIN || path.join(repoRoot, "target", "debug", "absbench");
  if (!fs.existsSync(bin)) throw new Error(`absbench binary not found at ${bin} (build it, or set ABSBENCH_BIN)`);
  return bin;
}

export function tmpDir(prefix) {
  return fs.mkdtempSync(path.join(os.tmpdir(), `absbench-e2e-${prefix}-`));
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));

/** Polls `f` until it returns a truthy value, at most `timeoutMs`; throws with `what` otherwise. */
export async function until(what, f, timeoutMs = 10_000, everyMs = 100) {
  const t0 = Date.now();
  let last;
  while (Date.now() - t0 < timeoutMs) {
    try {
      last = await f();
      if (last) return last;
    } catch (e) {
      last = e;
    }
    await sleep(everyMs);
  }
  throw new Error(`timed out after ${timeoutMs} ms waiting for ${what} (last: ${last instanceof Error ? last.message : JSON.stringify(last)})`);
}

/** Starts `absbench console --listen 127.0.0.1:0 --port-file … --data DIR`; resolves when it listens. */
export async function startConsole(extraArgs = []) {
  const data = tmpDir("data");
  const portFile = path.join(data, "..", path.basename(data) + ".port");
  const log = [];
  const proc = spawn(absbenchBin(), ["console", "--listen", "127.0.0.1:0", "--port-file", portFile, "--data", data, ...extraArgs], {
    stdio: ["ignore", "pipe", "pipe"],
  });
  proc.stdout.on("data", (d) => log.push(String(d)));
  proc.stderr.on("data", (d) => log.push(String(d)));
  let exited = null;
  proc.on("exit", (code, sig) => (exited = { code, sig }));
  const port = await until(
    "the console's port file",
    () => {
      if (exited) throw new Error(`absbench console exited early (${JSON.stringify(exited)}): ${log.join("")}`);
      if (!fs.existsSync(portFile)) return null;
      const p = fs.readFileSync(portFile, "utf8").trim();
      return /^\d+$/.test(p) ? Number(p) : null;
    },
    30_000,
    50,
  );
  const url = `http://127.0.0.1:${port}/`;
  return {
    url,
    data,
    log,
    proc,
    async stop() {
      if (exited) return exited;
      proc.kill("SIGTERM");
      try {
        await until("the console to exit", () => exited, 15_000, 50);
      } catch (e) {
        proc.kill("SIGKILL");
        await until("the console to die", () => exited, 5_000, 50);
      }
      fs.rmSync(portFile, { force: true });
      return exited;
    },
  };
}

export const CHROMIUM_ARGS = [
  "--headless",
  "--no-sandbox",
  "--disable-gpu",
  "--disable-quic",
  "--no-first-run",
  "--disable-background-networking",
  "--disable-component-update",
  "--disable-sync",
];

/**
 * Launches Debian's Chromium (playwright-core makes a fresh --user-data-dir for each launch). On this
 * 2-core test machine the browser shares the cores with the bench's real-time threads, so it runs
 * at a lower priority (`nice -n 10`, through a small wrapper script) when `nice` is there.
 */
export async function launchBrowser() {
  if (!fs.existsSync(chromiumPath)) throw new Error(`${chromiumPath} is missing (apt-get install chromium, or scripts/test-browser)`);
  let exe = chromiumPath;
  const nice = ["/usr/bin/nice", "/bin/nice"].find((p) => fs.existsSync(p));
  if (nice) {
    exe = path.join(tmpDir("chromium"), "chromium-nice");
    fs.writeFileSync(exe, `#!/bin/sh\nexec ${nice} -n 10 ${chromiumPath} "$@"\n`, { mode: 0o755 });
  }
  return chromium.launch({ executablePath: exe, headless: true, args: CHROMIUM_ARGS, timeout: 30_000 });
}

/** A page with a desktop-sized viewport; page errors and console errors are collected. */
export async function newPage(browser, viewport = { width: 1440, height: 900 }) {
  const context = await browser.newContext({ viewport });
  const page = await context.newPage();
  page.setDefaultTimeout(15_000);
  const errors = [];
  page.on("pageerror", (e) => errors.push("pageerror: " + e.message));
  page.on("console", (m) => {
    if (m.type() === "error") errors.push("console: " + m.text());
  });
  return { context, page, errors };
}

export async function shot(page, name, fullPage = false) {
  fs.mkdirSync(screenshotDir, { recursive: true });
  const file = path.join(screenshotDir, `${name}.png`);
  await page.screenshot({ path: file, fullPage });
  return file;
}

/** Opens the page and waits until it has loaded its lists. */
export async function openConsole(page, url) {
  await page.goto(url, { timeout: 20_000 });
  await page.waitForSelector("body[data-ready='1']", { timeout: 20_000 });
  await page.waitForSelector("#conn[data-state='up']", { timeout: 10_000 });
}

export async function takeControl(page) {
  await page.click("#btn-control");
  await page.waitForSelector("#control-state[data-state='mine']", { timeout: 10_000 });
}

export async function pickExample(page, name) {
  await until(`the example ${name} in the list`, () => page.$(`#example-select option[value="${name}"]`), 10_000);
  await page.selectOption("#example-select", name);
  await until("the example's text", async () => (await page.inputValue("#scenario-text")).includes("schema_version"), 10_000);
  await page.waitForSelector("#validate-state[data-state='ok']", { timeout: 15_000 });
}

/** The number of points in the live plots (the page writes it on every redraw). */
export async function livePoints(page) {
  return Number((await page.getAttribute("#live-plots", "data-points")) ?? "0");
}

/** The end-of-run summary shown on the Live tab: key → number (from the table's data-value). */
export async function shownSummary(page) {
  return page.$$eval("#end-box tr[data-key]", (rows) => Object.fromEntries(rows.map((r) => [r.dataset.key, r.dataset.value])));
}

/** `absbench run` on the same scenario: its summary.json. */
export function cliSummary(scenarioRel) {
  const out = tmpDir("cli");
  execFileSync(absbenchBin(), ["run", path.join(repoRoot, scenarioRel), "--out", path.join(out, "run"), "--no-plots"], {
    stdio: ["ignore", "pipe", "pipe"],
    timeout: 60_000,
  });
  const s = JSON.parse(fs.readFileSync(path.join(out, "run", "summary.json"), "utf8"));
  fs.rmSync(out, { recursive: true, force: true });
  return s;
}
