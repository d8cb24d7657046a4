// After the server restarted (tests/e2e.rs): the session adapted by live_ui.mjs reopens
// with the adapted model, and the page still shows its lineage. Gets SKILLSEG_URL (the new
// server's page), SKILLSEG_SESSION, SKILLSEG_MODEL and SKILLSEG_ARTIFACTS.
import assert from "node:assert/strict";
import fs from "node:fs";
import path from "node:path";
import { launch } from "./browser.mjs";

const env = (name) => {
  const value = process.env[name];
  if (!value) throw new Error(`${name} is not set`);
  return value;
};
const [printed, id, model] = ["SKILLSEG_URL", "SKILLSEG_SESSION", "SKILLSEG_MODEL"].map(env);
const artifacts = env("SKILLSEG_ARTIFACTS");
const { context, userDataDir } = await launch();
try {
  const page = context.pages()[0] || (await context.newPage());
  const errors = [];
  page.on("pageerror", (err) => errors.push(err.message));
  await page.goto(`${printed}#${id}`);
  await page.waitForFunction((model) => document.getElementById("model-name").textContent === model, model);
  const lineage = await page.textContent("#model-lineage");
  assert.match(lineage, new RegExp(`adapted from test-model.json with ${id}/take-0 \\(\\d+ samples\\)`));
  assert.match(lineage, /held-out C \d\.\d{4} → \d\.\d{4}/);
  assert.ok((await page.$$eval("tr.segment", (rows) => rows.map((r) => r.dataset.label))).includes("contour"));
  await page.screenshot({ path: path.join(artifacts, "after-restart.png"), fullPage: true });
  assert.deepEqual(errors, [], "errors in the page");
  console.log(`e2e: after the restart ${id} uses ${model}: ${lineage}`);
} finally {
  await context.close();
  fs.rmSync(userDataDir, { recursive: true, force: true });
}
