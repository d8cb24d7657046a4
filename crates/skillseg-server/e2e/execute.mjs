// End-to-end test of editing a skill parameter and running the program on the simulated robot
// (issue 12), in headless Chromium like live_ui.mjs. Run by tests/e2e.rs, which starts the
// server and passes:
//   SKILLSEG_URL        the page
//   SKILLSEG_ARTIFACTS  where the screenshots go
// It records the simulated stamping demonstration, sets the first press's force well away from
// the demonstrated one, runs the program and checks that the executed press peaks at the new
// force (±15 %); undo marks the run as outdated; a session without a simulated scene says so.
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
const artifacts = env("SKILLSEG_ARTIFACTS");
fs.mkdirSync(artifacts, { recursive: true });
/// The tolerance of the executed press force.
const TOLERANCE = 0.15;

const { context, userDataDir } = await launch();
const step = (text) => console.log(`e2e: ${text}`);
try {
  const page = context.pages()[0] || (await context.newPage());
  const errors = [];
  page.on("pageerror", (err) => errors.push(err.message));
  await page.goto(printed);
  await page.waitForFunction(() => document.getElementById("status").textContent.includes("no recording"));

  step("an empty session cannot run and says why");
  await page.click("#execute");
  await page.waitForFunction(() => document.getElementById("execute-status").textContent.includes("no simulated scene"));
  assert.ok(await page.isHidden("#execution"));

  step("recording the simulated stamping demonstration at 20x");
  await page.selectOption("#sim-task", "stamping");
  await page.selectOption("#sim-user", "4");
  await page.selectOption("#speed", "20");
  await page.click("#simulate");
  await page.waitForFunction(
    () => document.getElementById("status").textContent.includes("finished") &&
      document.querySelectorAll("tr.segment").length > 0 &&
      [...document.querySelectorAll("tr.segment")].every((r) => r.dataset.stage === "final"),
    null,
    { timeout: 120_000 },
  );
  // The recording brought the scene: the page no longer says there is none.
  await page.waitForFunction(() => !document.getElementById("execute-status").textContent.includes("no simulated scene"));
  const labels = await page.$$eval("tr.segment", (all) => all.map((r) => r.dataset.label));
  step(`recognised: ${labels.join(" ")}`);
  const press = labels.indexOf("press");
  assert.ok(press >= 0, "a press was recognised");

  step("edit the first press's force");
  await page.click(`tr.segment[data-position="${press}"] td:first-child`);
  await page.waitForSelector("#segment-panel:not([hidden])");
  const input = '#parameters tr[data-name="target_force"] input';
  const demonstrated = Number(await page.inputValue(input));
  const wanted = Math.round(demonstrated * 1.6);
  step(`demonstrated ${demonstrated} N, set to ${wanted} N`);
  await page.fill(input, String(wanted));
  await page.press(input, "Enter");
  await page.waitForSelector('#parameters tr.changed[data-name="target_force"]');
  assert.equal(Number(await page.inputValue(input)), wanted);
  await page.waitForSelector(`tr.segment.edited[data-position="${press}"]`);
  assert.ok(await page.isEnabled("#undo"), "the edit is in the undo history");

  step("run on the simulated robot");
  await page.click("#execute");
  await page.waitForFunction(() => document.getElementById("execute-status").textContent.includes("running"));
  await page.waitForSelector("#execution:not([hidden]) tr.outcome", { timeout: 180_000 });
  const outcome = await page.$eval(`tr.outcome[data-segment="${press}"]`, (r) => ({ ...r.dataset }));
  const peak = Number(outcome.achieved);
  step(`the executed press peaked at ${peak.toFixed(1)} N for ${wanted} N (${await page.textContent("#execute-status")})`);
  assert.equal(outcome.skill, "press");
  assert.ok(Math.abs(peak - wanted) <= TOLERANCE * wanted, `peak ${peak} N for ${wanted} N`);
  const executedPresses = await page.$$eval("#execution-timeline rect.executed", (all) => all.filter((b) => b.dataset.label === "press").length);
  assert.equal(executedPresses, labels.filter((l) => l === "press").length, "executed presses in the timeline");
  assert.ok(await page.$$eval("#execution-timeline rect.recognised", (all) => all.length) > 0, "the execution's recognition");
  await page.screenshot({ path: path.join(artifacts, "executed.png"), fullPage: true });

  step("undo: the value is the demonstrated one again, the run is outdated");
  await page.click("#undo");
  await page.waitForFunction(() => !document.querySelector('#parameters tr[data-name="target_force"]').classList.contains("changed"));
  assert.equal(Number(await page.inputValue(input)), demonstrated);
  await page.waitForFunction(() => document.getElementById("execute-status").textContent.includes("changed since this run"));

  step("exchange the press for a slide, through the same history");
  await page.selectOption("#exchange", "slide");
  await page.waitForSelector(`tr.segment[data-position="${press}"][data-label="slide"]`);
  await page.waitForSelector('#parameters tr[data-name="normal_force"]');
  assert.match(await page.textContent(`tr.segment[data-position="${press}"]`), /demonstrated press/);
  await page.click("#undo");
  await page.waitForSelector(`tr.segment[data-position="${press}"][data-label="press"]`);

  assert.deepEqual(errors, [], "errors in the page");
  step(`ok; screenshots in ${artifacts}`);
} finally {
  await context.close();
  fs.rmSync(userDataDir, { recursive: true, force: true });
}
