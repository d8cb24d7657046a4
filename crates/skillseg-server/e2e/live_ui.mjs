// End-to-end test of the live page in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core; no browser download). Run by tests/e2e.rs, which starts the server and
// passes:
//   SKILLSEG_URL        the page
//   SKILLSEG_CSV        a stamping demonstration to replay through the page's upload
//   SKILLSEG_EXPECTED   its skill sequence, comma-separated
//   SKILLSEG_ARTIFACTS  where the screenshots go
// Last it relabels every press of a new session as contour, adapts the model and checks the
// re-recognised take; it prints `ADAPTED <session> <model>` for after_restart.mjs.
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import { launch } from "./browser.mjs";

const env = (name) => {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set`);
  return value;
};
const printed = env("SKILLSEG_URL");
const origin = new URL(printed).origin;
const otherOrigin = env("SKILLSEG_OTHER_ORIGIN");
const csv = env("SKILLSEG_CSV");
const expected = env("SKILLSEG_EXPECTED").split(",");
const artifacts = env("SKILLSEG_ARTIFACTS");
fs.mkdirSync(artifacts, { recursive: true });
const GRIPPER = new Set(["pick", "place", "open_gripper", "close_gripper"]);

const { context, userDataDir } = await launch();
const step = (text) => console.log(`e2e: ${text}`);
try {
  const page = context.pages()[0] || (await context.newPage());
  const errors = [];
  page.on("pageerror", (err) => errors.push(err.message));

  step("without the token the page says how to get in");
  await page.goto(`${origin}/`);
  await page.waitForSelector("#login:not([hidden])");
  assert.ok(await page.isHidden("#sources"), "the controls are hidden");
  assert.match(await page.textContent("#login"), /\?token=/);
  await page.screenshot({ path: path.join(artifacts, "login.png"), fullPage: true });
  await page.goto(`${origin}/?token=not-the-token-of-this-server`);
  await page.waitForFunction(() => document.getElementById("login-reason").textContent.includes("not this server's"));

  step("the printed URL logs in; the page loads with an empty session");
  await page.goto(printed);
  assert.equal(new URL(page.url()).search, "", "the token left the address bar");
  const cookies = await context.cookies(origin);
  assert.equal(cookies.length, 1, JSON.stringify(cookies));
  assert.ok(cookies[0].httpOnly && cookies[0].sameSite === "Strict", JSON.stringify(cookies));
  await page.waitForFunction(() => document.getElementById("status").textContent.includes("no recording"));

  step("replaying the stamping demonstration at 5x");
  await page.selectOption("#speed", "5");
  await page.setInputFiles("#replay-file", csv);
  await page.click("#replay");
  const stagesSeen = new Set();
  let liveShot = false;
  const deadline = Date.now() + 120_000;
  for (;;) {
    const { stages, status } = await page.evaluate(() => ({
      stages: [...document.querySelectorAll("#timeline rect.block")].map((b) => b.dataset.stage),
      status: document.getElementById("status").textContent,
    }));
    stages.forEach((s) => stagesSeen.add(s));
    if (!liveShot && stages.some((s) => s !== "final") && stages.includes("final")) {
      await page.screenshot({ path: path.join(artifacts, "live.png"), fullPage: true });
      liveShot = true;
    }
    if (status.includes("finished")) break;
    assert.ok(Date.now() < deadline, `the replay did not finish: ${status}`);
    await page.waitForTimeout(50);
  }
  step(`stages seen while recording: ${[...stagesSeen].join(", ")}`);
  assert.ok(stagesSeen.has("preliminary") || stagesSeen.has("predicting"), "no live stage was shown");
  // The last push can trail the status line by a frame.
  await page.waitForFunction(
    (n) => document.querySelectorAll("tr.segment").length === n &&
      [...document.querySelectorAll("tr.segment")].every((r) => r.dataset.stage === "final"),
    expected.length,
    { timeout: 10_000 },
  ).catch(() => {});
  const rows = () => page.$$eval("tr.segment", (all) => all.map((r) => ({ label: r.dataset.label, stage: r.dataset.stage })));
  const finalRows = await rows();
  assert.deepEqual(finalRows.map((r) => r.label), expected, "recognised sequence");
  assert.ok(finalRows.every((r) => r.stage === "final"), "every block turned final");
  const blocks = await page.$$eval("#timeline rect.block", (all) => all.map((b) => b.dataset.stage));
  assert.ok(blocks.length === expected.length && blocks.every((s) => s === "final"), `timeline ${blocks}`);
  await page.screenshot({ path: path.join(artifacts, "final.png"), fullPage: true });

  step("relabel the first press as contour");
  const position = expected.indexOf("press");
  assert.ok(position >= 0);
  const row = `tr.segment[data-position="${position}"]`;
  await page.selectOption(`${row} select.relabel`, "contour");
  await page.waitForSelector(`${row}[data-label="contour"]`);
  const exportJson = () => page.evaluate(async () => (await fetch(document.getElementById("export").href)).json());
  let exported = await exportJson();
  assert.equal(exported.schema_version, 2);
  assert.equal(exported.segments[position].label, "contour", "relabel in the exported JSON");
  assert.equal(exported.segments.length, expected.length);

  step("undo and redo");
  await page.click("#undo");
  await page.waitForSelector(`${row}[data-label="press"]`);
  await page.click("#redo");
  await page.waitForSelector(`${row}[data-label="contour"]`);

  step("a reload keeps the edit");
  await page.reload();
  await page.waitForSelector(`${row}[data-label="contour"]`);
  assert.equal(await page.$eval(`${row} select.relabel`, (s) => s.value), "contour");
  exported = await exportJson();
  assert.equal(exported.segments[position].label, "contour");

  step("switch to the time-line representation");
  await page.check('input[name=representation][value="timeline"]');
  await page.waitForSelector("#timeline circle.waypoint");
  const gripperEvents = await page.$$eval("#timeline rect.gripper-event", (all) => all.length);
  assert.equal(gripperEvents, expected.filter((s) => GRIPPER.has(s)).length, "gripper events");
  const entries = await page.$$eval("tr.timeline-entry", (all) => all.length);
  assert.equal(entries, expected.length + 1);
  await page.screenshot({ path: path.join(artifacts, "timeline.png"), fullPage: true });
  step("the Douglas-Peucker time-line of [51]");
  await page.selectOption("#timeline-source", "douglas_peucker");
  await page.waitForFunction(() =>
    [...document.querySelectorAll("tr.timeline-entry")].some((r) => r.textContent.includes("gripper")) &&
    document.querySelectorAll("#timeline circle.waypoint").length >= 2);
  await page.screenshot({ path: path.join(artifacts, "timeline-douglas-peucker.png"), fullPage: true });
  await page.selectOption("#timeline-source", "segmentation");
  await page.check('input[name=representation][value="skills"]');
  await page.waitForSelector("#timeline rect.block");

  step("replace a skill with a new (simulated) recording");
  const replaced = expected.length - 2;
  await page.click(`tr.segment[data-position="${replaced}"] button.replace`);
  await page.waitForSelector("#pending:not([hidden])");
  await page.selectOption("#sim-task", "assembly");
  await page.selectOption("#speed", "20");
  await page.click("#simulate");
  await page.waitForFunction(() => document.getElementById("status").textContent.includes("assembly"));
  await page.waitForFunction(
    () => document.getElementById("status").textContent.includes("finished") && document.getElementById("pending").hidden,
    null,
    { timeout: 60_000 },
  );
  exported = await exportJson();
  const labels = exported.segments.map((s) => s.label);
  const before = expected.slice(0, replaced).map((label, i) => (i === position ? "contour" : label));
  assert.deepEqual(labels.slice(0, replaced), before, "the skills before the replaced one");
  assert.ok(labels.includes("peg_in_hole") || labels.includes("slide"), `assembly skills in ${labels}`);
  assert.deepEqual(labels.slice(-1), expected.slice(-1));
  assert.ok(exported.segments.every((s, i) => i === 0 || s.start_index === exported.segments[i - 1].end_index), "the export tiles");
  assert.equal(await page.$$eval("#timeline rect.removed", (all) => all.length), 1, "the replaced part is marked");
  await page.screenshot({ path: path.join(artifacts, "replaced.png"), fullPage: true });

  step("a page of another origin can neither record, nor read, nor edit");
  const authorized = (route, options) =>
    page.evaluate(async ([route, options]) => {
      const response = await fetch(route, options);
      return { status: response.status, body: await response.json() };
    }, [route, options || {}]);
  const recorded = await page.evaluate(() => location.hash.slice(1));
  const created = await authorized("/api/sessions", { method: "POST", headers: { "content-type": "application/json" }, body: "{}" });
  assert.equal(created.status, 201);
  const empty = created.body.id;
  const unchanged = { recorded: await authorized(`/api/sessions/${recorded}`), list: await authorized("/api/sessions") };
  const other = await context.newPage();
  // Statuses the server gave (also of requests whose answer the page may not see); the reads
  // the browser withholds for want of CORS show as failed requests instead.
  const answers = [];
  const withheld = [];
  const toServer = (request) => new URL(request.url()).origin === origin;
  other.on("response", (response) => {
    if (toServer(response.request())) {
      answers.push(`${response.request().method()} ${new URL(response.url()).pathname} ${response.status()}`);
    }
  });
  other.on("requestfailed", (request) => {
    if (toServer(request)) withheld.push(`${request.method()} ${new URL(request.url()).pathname}`);
  });
  const query = new URLSearchParams({ target: origin, recorded, empty });
  await other.goto(`${otherOrigin}?${query}`);
  const outcome = await (await other.waitForFunction(() => window.outcome, null, { timeout: 30_000 })).jsonValue();
  step(`the server answered the other origin: ${answers.join("; ")}; withheld: ${withheld.join("; ")}`);
  assert.ok(!outcome.failed, outcome.failed);
  assert.ok(outcome.read.length === 3 && outcome.read.every((r) => r.blocked), `read: ${JSON.stringify(outcome.read)}`);
  assert.equal(outcome.events, "error", "the event stream");
  assert.equal(answers.length, 6, `the posts that reached the server: ${answers}`);
  assert.ok(answers.every((a) => a.endsWith(" 403")), `not refused: ${answers}`);
  await other.close();
  const after = { recorded: await authorized(`/api/sessions/${recorded}`), list: await authorized("/api/sessions") };
  assert.deepEqual(after, unchanged, "the other origin changed something");
  const untouched = await authorized(`/api/sessions/${empty}`);
  assert.deepEqual(untouched.body.takes, [], "recorded into the empty session");

  step("correct a new session, adapt the model, see the take recognised with it");
  await page.selectOption("#new-model", "base");
  await page.click("#new-session");
  await page.waitForFunction(() => document.getElementById("status").textContent.includes("no recording"));
  await page.selectOption("#speed", "20");
  await page.setInputFiles("#replay-file", csv);
  await page.click("#replay");
  await page.waitForFunction(
    (n) => document.getElementById("status").textContent.includes("finished") &&
      [...document.querySelectorAll("tr.segment")].filter((r) => r.dataset.stage === "final").length === n,
    expected.length,
    { timeout: 60_000 },
  );
  assert.equal(await page.textContent("#model-name"), "base");
  const corrected = expected.map((label) => (label === "press" ? "contour" : label));
  for (const [i, label] of expected.entries()) {
    if (label !== "press") continue;
    await page.selectOption(`tr.segment[data-position="${i}"] select.relabel`, "contour");
    await page.waitForFunction((i) => document.querySelector(`tr.segment[data-position="${i}"]`).dataset.label === "contour", i);
  }
  const adaptedSession = await page.evaluate(() => location.hash.slice(1));
  await page.selectOption("#held-out", "quick");
  await page.click("#adapt");
  await page.waitForFunction(() => document.getElementById("adapt-status").textContent.startsWith("adapting"));
  await page.waitForFunction(() => document.getElementById("adapt-status").textContent.startsWith("adapted"), null, { timeout: 120_000 });
  const status = await page.textContent("#adapt-status");
  step(status);
  assert.match(status, /held-out C .*before \d\.\d{4}, after \d\.\d{4}/);
  const model = `${adaptedSession}-1`;
  await page.waitForFunction((model) => document.getElementById("model-name").textContent === model, model);
  await page.waitForFunction(
    (corrected) => JSON.stringify([...document.querySelectorAll("tr.segment")].map((r) => r.dataset.label)) === JSON.stringify(corrected),
    corrected,
  );
  assert.match(await page.textContent("#notice"), /edit log starts afresh/);
  assert.ok(await page.isDisabled("#undo"), "the edit log was reset");
  assert.match(await page.textContent("#model-lineage"), new RegExp(`from test-model.json with ${adaptedSession}/take-0`));
  assert.ok((await page.$$eval("#new-model option", (all) => all.map((o) => o.value))).includes(model));
  await page.screenshot({ path: path.join(artifacts, "adapted.png"), fullPage: true });
  console.log(`ADAPTED ${adaptedSession} ${model}`);

  assert.deepEqual(errors, [], "errors in the page");
  step(`ok; screenshots in ${artifacts}`);
} finally {
  await context.close();
  fs.rmSync(userDataDir, { recursive: true, force: true });
}
