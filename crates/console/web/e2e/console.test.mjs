// Browser tests of the bench console: the real `absbench console`, Debian's Chromium headless.
// Run with `node --test --test-concurrency=1 e2e/` (scripts/test-browser does it all).
import { test, before, after } from "node:test";
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import {
  cliSummary,
  launchBrowser,
  livePoints,
  newPage,
  openConsole,
  pickExample,
  shot,
  shownSummary,
  startConsole,
  takeControl,
  until,
} from "./harness.mjs";

const FIG14 = "paper/fig14-dry-wet";
const FIG14_FILE = "scenarios/paper/fig14-dry-wet.toml";
const TEST_TIMEOUT = 120_000;

let browser;
let cli; // absbench run's summary of Fig. 14, computed once

before(async () => {
  browser = await launchBrowser();
  cli = cliSummary(FIG14_FILE);
});

after(async () => {
  await browser?.close();
});

/** Runs `body` with a fresh console server and page; kills the server at the end, whatever happens. */
async function withConsole(body, { args = [], open = true, viewport } = {}) {
  const server = await startConsole(args);
  const { context, page, errors } = await newPage(browser, viewport);
  try {
    if (open) await openConsole(page, server.url);
    await body({ server, page, context, errors });
  } catch (e) {
    await shot(page, "failure-" + Date.now()).catch(() => {});
    e.message += `\n--- console log ---\n${server.log.join("").slice(-3000)}`;
    throw e;
  } finally {
    await context.close().catch(() => {});
    await server.stop();
  }
}

async function startRun(page, mode) {
  await page.selectOption("#run-mode", mode);
  await until("Start to be enabled", () => page.isEnabled("#btn-start"), 10_000);
  await page.click("#btn-start");
  await page.waitForSelector("#tab-live:not([hidden])", { timeout: 10_000 });
}

/** Waits for the end of a run other than `notId` (the previous run's end box may still be shown). */
async function waitEnd(page, notId = null, timeoutMs = 60_000) {
  await until(
    "the end of the run",
    async () => (await page.isVisible("#end-box")) && (await page.getAttribute("#end-box", "data-run-id")) !== notId,
    timeoutMs,
    100,
  );
  return page.getAttribute("#end-box", "data-status");
}

test("a: pick Fig. 14, start it, live points arrive, the summary matches absbench run (real time, then lockstep)", { timeout: 2 * TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page, errors }) => {
    await takeControl(page);
    await pickExample(page, FIG14);
    await shot(page, "a1-editor-fig14");
    // the bench's ranges read as a person writes them: no raw parameter names, units with the values
    const ranges = await page.$$eval("#limits dt", (ds) => ds.map((d) => [d.textContent, d.nextElementSibling.textContent]));
    const byName = Object.fromEntries(ranges);
    for (const [k] of ranges) assert.ok(!/_| pa | per v$|^dt$/.test(k), `a bench range is named like a parameter: ${k}`);
    assert.equal(byName["valve gain (pressure per volt)"], "10 bar/V");
    assert.equal(byName["bench time step"], "0.1 ms");

    // real time: within the main application's real-time tolerances. Like the rig's own
    // faithfulness tests, more tries are allowed for real-time noise on a shared 2-core machine
    // (a run the supervisor ended for a late bench, or one outside the tolerances): up to 3
    // tries; a try ended by a stall of the whole machine (the bench silent, or its watchdog
    // missing the rig's commands) says nothing of the console and is not counted, up to 5 in all.
    let prevId = null;
    let misses = [];
    let stalls = 0;
    let passed = false;
    for (let attempt = 1; attempt <= 5 && attempt - stalls <= 3; attempt++) {
      await startRun(page, "realtime");
      if (attempt === 1) {
        const n1 = await until("live points", async () => ((await livePoints(page)) > 0 ? livePoints(page) : 0), 15_000);
        await page.waitForTimeout(600);
        const n2 = await livePoints(page);
        assert.ok(n2 > n1, `the plotted series grow between two samples (${n1} then ${n2})`);
        // redraws per second while rows arrive (the server sends ~20 messages a second)
        const f0 = await page.evaluate(() => window.__absbench.run.frames);
        await page.waitForTimeout(1000);
        const fps = (await page.evaluate(() => window.__absbench.run.frames)) - f0;
        console.log(`live redraws: ${fps} per second`);
        assert.ok(fps >= 20, `the live plots redraw at 20 frames/s or more (${fps} in 1 s)`);
        await shot(page, "a2-live-running");
      }
      const status = await waitEnd(page, prevId);
      prevId = await page.getAttribute("#end-box", "data-run-id");
      const rt = await shownSummary(page);
      const d = Number(rt.stopping_distance_m);
      const u = Number(rt.adhesion_utilization);
      const dOk = Math.abs(d - cli.stopping_distance_m) <= 0.02 * cli.stopping_distance_m;
      const uOk = Math.abs(u - cli.adhesion_utilization) <= 0.02;
      if (status === "completed" && dOk && uOk) {
        passed = true;
        break;
      }
      const reason = status === "completed" ? "" : ` (${await page.textContent("#end-box .end-head")})`;
      if (status === "fail-safe" && /bench is silent|watchdog/.test(reason)) {
        stalls += 1;
        console.log(`real time run stalled, not counted: try ${attempt}${reason}`);
        continue;
      }
      misses.push(
        `try ${attempt}: ${status}${reason}; stopping distance ${d} vs absbench run ${cli.stopping_distance_m} (2 %), adhesion utilisation ${u} vs ${cli.adhesion_utilization} (0.02)`,
      );
      console.log("real time run missed: " + misses.at(-1));
    }
    assert.ok(passed, `the real-time summary matches absbench run (misses: ${JSON.stringify(misses)}; stalls: ${stalls})`);
    await shot(page, "a3-live-ended");

    // lockstep: exactly the offline run
    await startRun(page, "lockstep");
    assert.equal(await waitEnd(page, prevId), "completed");
    const ls = await shownSummary(page);
    assert.equal(Number(ls.stopping_distance_m), cli.stopping_distance_m, "lockstep stopping distance is exactly absbench run's");
    assert.equal(Number(ls.adhesion_utilization), cli.adhesion_utilization, "lockstep adhesion utilisation is exactly absbench run's");
    await shot(page, "a4-lockstep-ended");

    // the other tabs, for the screenshots
    await page.click('[data-tab="results"]');
    await page.waitForSelector("#runs-body tr[data-run-id]", { timeout: 10_000 });
    await page.click("#runs-body tr[data-run-id]");
    await until("the run's plots", async () => Number(await page.getAttribute("#result-plots", "data-points")) > 0, 15_000);
    // the stored summary shows speeds in km/h, as the plots do, and says so
    const speedRow = await page.$eval('#summary tr[data-key="initial_speed_mps"]', (r) => [r.cells[0].textContent, r.cells[1].textContent]);
    assert.deepEqual(speedRow, ["initial speed (km/h)", "97.920"]);
    const ids = await page.$$eval("#runs-body tr[data-run-id]", (rs) => rs.map((r) => r.dataset.runId));
    assert.ok(ids.length >= 2, `the runs are listed (${ids})`);
    await page.selectOption("#overlay-select", ids[1]);
    await until("the overlay", async () => (await page.getAttribute("#result-plots", "data-overlay")) === ids[1], 15_000);
    await shot(page, "a5-results-overlay", true);
    await page.click('[data-tab="controllers"]');
    await until("a control surface", async () => (await page.getAttribute("#surface", "data-drawn")) === "1", 15_000);
    await shot(page, "a6-controllers-heatmap");
    await page.selectOption("#ctl-view", "mesh");
    await shot(page, "a7-controllers-mesh");
    assert.deepEqual(errors, [], "no errors in the page");
  });
});

test("b: an invalid value is shown at its line, Start disabled", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page }) => {
    await takeControl(page);
    await pickExample(page, FIG14);
    assert.ok(await page.isEnabled("#btn-start"), "Start enabled for the valid example");
    const text = await page.inputValue("#scenario-text");
    const lines = text.split("\n");
    const k = lines.findIndex((l) => l.startsWith("initial_speed_mps"));
    assert.ok(k >= 0, "the example sets initial_speed_mps");
    lines[k] = "initial_speed_mps = -27.2";
    await page.fill("#scenario-text", lines.join("\n"));
    await page.waitForSelector("#validate-state[data-state='error']", { timeout: 10_000 });
    const line = k + 1;
    const item = await page.waitForSelector(`#problems li.problem.error[data-line="${line}"]`, { timeout: 5_000 });
    const msg = await item.textContent();
    assert.match(msg, /initial_speed_mps|speed/i, `the message names the value: ${msg}`);
    assert.ok(await page.$(`.code-gutter .mark-error[data-line="${line}"]`), "the line is marked in the gutter");
    assert.ok(await page.$(`.line-mark.error[data-line="${line}"]`), "the line is marked in the text");
    assert.equal(await page.isEnabled("#btn-start"), false, "Start disabled while there is an error");
    assert.match(await page.textContent("#start-why"), /error/);
    await shot(page, "b1-invalid-speed");
    // clicking the message puts the caret on the line
    await item.click();
    // fixing it enables Start again
    lines[k] = "initial_speed_mps = 27.2";
    await page.fill("#scenario-text", lines.join("\n"));
    await page.waitForSelector("#validate-state[data-state='ok']", { timeout: 10_000 });
    await until("Start enabled again", () => page.isEnabled("#btn-start"), 5_000);
  });
});

test("c: Stop mid-run ends it fail-safe, and its data is listed in Results with its trace", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page, server }) => {
    await takeControl(page);
    await pickExample(page, FIG14);
    await startRun(page, "realtime");
    await until("live points", async () => (await livePoints(page)) > 20, 15_000);
    await until("Stop enabled", () => page.isEnabled("#btn-stop"), 5_000);
    await shot(page, "c1-before-stop");
    await page.click("#btn-stop");
    assert.equal(await waitEnd(page, null, 20_000), "fail-safe");
    const id = await page.getAttribute("#end-box", "data-run-id");
    await shot(page, "c2-stopped-fail-safe");
    await page.click('[data-tab="results"]');
    const row = await page.waitForSelector(`#runs-body tr[data-run-id="${id}"]`, { timeout: 10_000 });
    assert.match(await row.textContent(), /fail-safe/);
    await row.click();
    await until("the stopped run's plots", async () => Number(await page.getAttribute("#result-plots", "data-points")) > 0, 15_000);
    const files = await page.$$eval("#downloads a", (as) => as.map((a) => a.textContent));
    assert.ok(files.some((f) => f.includes("trace.csv")), `trace.csv offered for download (${files})`);
    assert.equal(await page.getAttribute('#summary tr[data-key="status"]', "data-value"), "fail-safe");
    assert.ok(fs.existsSync(path.join(server.data, "runs", id, "trace.csv")), "the trace is kept under --data");
    await shot(page, "c3-results-stopped", true);
  });
});

test("d: reloading the page during a run resumes the live view", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page }) => {
    await takeControl(page);
    await pickExample(page, FIG14);
    await startRun(page, "realtime");
    await until("live points", async () => (await livePoints(page)) > 20, 15_000);
    await page.reload({ timeout: 20_000 });
    await page.waitForSelector("body[data-ready='1']", { timeout: 20_000 });
    const n1 = await until("live points right after the reload", async () => livePoints(page), 3_000, 50);
    await page.waitForTimeout(500);
    const n2 = await livePoints(page);
    const ended = await page.isVisible("#end-box");
    assert.ok(n2 > n1 || ended, `the series grow after the reload (${n1} then ${n2})`);
    await shot(page, "d1-after-reload");
    assert.equal(await page.getAttribute("#control-state", "data-state"), "mine", "the lease survives the reload");
    await waitEnd(page);
  });
});

test("e: a second console cannot take control while the first holds it", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page, server }) => {
    await takeControl(page);
    const second = await newPage(browser);
    try {
      await openConsole(second.page, server.url);
      await second.page.click("#btn-control");
      await second.page.waitForSelector("#control-state[data-state='other']", { timeout: 10_000 });
      assert.equal(await second.page.textContent("#control-state"), "watching: controlled by another console");
      const t = await second.page.waitForSelector(".toast", { timeout: 5_000 });
      assert.match(await t.textContent(), /controlled by another console/);
      await pickExample(second.page, FIG14);
      assert.equal(await second.page.isEnabled("#btn-start"), false, "the watcher cannot start");
      await shot(second.page, "e1-second-console-watching");
      // the first still controls
      await page.waitForTimeout(3500);
      assert.equal(await page.getAttribute("#control-state", "data-state"), "mine");
    } finally {
      await second.context.close();
    }
  });
});

test("f: with --token the page needs ?token=, keeps it out of the address bar, and sends it", { timeout: TEST_TIMEOUT }, async () => {
  const token = "e2e-secret-token";
  await withConsole(
    async ({ page, server }) => {
      // without the token: every call is refused, and the page says what to do
      await page.goto(server.url, { timeout: 20_000 });
      const t = await page.waitForSelector(".toast.error", { timeout: 10_000 });
      assert.match(await t.textContent(), /token/i);
      assert.match(await page.textContent("#bench-label"), /not reachable/);
      await shot(page, "f1-token-missing");
      // with it: the page works (API and WebSocket) and the token leaves the address bar
      await openConsole(page, `${server.url}?token=${token}`);
      assert.ok(!page.url().includes(token), `the token is not left in the address bar (${page.url()})`);
      await takeControl(page);
      await pickExample(page, FIG14);
      const href = await page.evaluate(() => location.href);
      assert.ok(!href.includes("token"), href);
    },
    { args: ["--token", token], open: false },
  );
});

test("g: when the server goes away the page says so, and API errors are shown", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page, server }) => {
    await pickExample(page, FIG14);
    await server.stop();
    await page.waitForSelector("#conn[data-state='down']", { timeout: 10_000 });
    assert.match(await page.textContent("#conn"), /disconnected/);
    await page.click('[data-tab="results"]');
    await page.click("#btn-runs-refresh");
    await page.waitForSelector("#results-error:not([hidden])", { timeout: 10_000 });
    assert.match(await page.textContent("#results-error"), /cannot reach the console server/);
    await shot(page, "g1-server-gone");
  });
});

test("h: a narrow window (tablet, portrait) stacks the panels", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(
    async ({ page }) => {
      await takeControl(page);
      await pickExample(page, FIG14);
      const w = await page.evaluate(() => document.documentElement.scrollWidth);
      assert.ok(w <= 800, `no horizontal scrolling at 800 px (page is ${w} px wide)`);
      await shot(page, "h1-narrow-editor", true);
    },
    { viewport: { width: 800, height: 1000 } },
  );
});

test("i: save a test, load it back, refuse to save an invalid one, delete it", { timeout: TEST_TIMEOUT }, async () => {
  await withConsole(async ({ page, server }) => {
    await pickExample(page, FIG14);
    const text = (await page.inputValue("#scenario-text")).replace("seed = 14", "seed = 15");
    await page.fill("#scenario-text", text);
    await page.fill("#save-name", "my-fig14");
    await page.click("#btn-save");
    await page.waitForSelector('#saved-select option[value="my-fig14"]', { state: "attached", timeout: 10_000 });
    assert.ok(fs.existsSync(path.join(server.data, "scenarios", "my-fig14.toml")), "saved under --data/scenarios");
    // another text, then the saved one back
    await pickExample(page, FIG14);
    await page.selectOption("#saved-select", "my-fig14");
    await until("the saved text", async () => (await page.inputValue("#scenario-text")).includes("seed = 15"), 10_000);
    // a bad name is refused by the page, an invalid text by the server (with its reason)
    await page.fill("#save-name", "../escape");
    await page.click("#btn-save");
    await page.waitForSelector("#editor-error:not([hidden])", { timeout: 5_000 });
    assert.match(await page.textContent("#editor-error"), /Name/);
    await page.fill("#save-name", "broken");
    await page.fill("#scenario-text", "schema_version = 2\ninitial_speed_mps = [\n");
    await page.click("#btn-save");
    await until("the refusal", async () => /Not saved/.test(await page.textContent("#editor-error")), 10_000);
    assert.ok(!fs.existsSync(path.join(server.data, "scenarios", "broken.toml")), "an invalid test is not saved");
    await shot(page, "i1-save-refused");
    // delete the saved one (the page asks first)
    page.once("dialog", (d) => d.accept());
    await page.selectOption("#saved-select", "my-fig14");
    await until("Delete enabled", () => page.isEnabled("#btn-delete"), 5_000);
    await page.click("#btn-delete");
    await page.waitForSelector('#saved-select option[value="my-fig14"]', { state: "detached", timeout: 10_000 });
    assert.ok(!fs.existsSync(path.join(server.data, "scenarios", "my-fig14.toml")), "deleted from --data");
  });
});
