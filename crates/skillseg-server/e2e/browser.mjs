// Headless Chromium for the end-to-end tests: Debian's /usr/bin/chromium (or $CHROMIUM)
// driven by playwright-core, in a profile of its own that the caller removes.
import fs from "node:fs";
import os from "node:os";
import path from "node:path";
import { chromium } from "playwright-core";

/** A persistent context in a new temporary profile: { context, userDataDir }. */
export async function launch() {
  const userDataDir = fs.mkdtempSync(path.join(os.tmpdir(), "skillseg-chromium-"));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    viewport: { width: 1200, height: 900 },
    args: [
      "--headless",
      "--no-sandbox",
      "--disable-gpu",
      "--disable-quic",
      "--no-first-run",
      "--disable-background-networking",
      "--disable-component-update",
      "--disable-sync",
    ],
  });
  return { context, userDataDir };
}
