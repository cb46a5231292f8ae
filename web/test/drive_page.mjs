// Drives bidir's web page in Chromium (WebGPU on SwiftShader) for
// tests/cli/web_page.rs, and for anyone measuring the page by hand.
//
//   node drive_page.mjs URL OUT.json [--drop FILE...] [--timeout SECONDS]
//
// Chromium runs headless; with BIDIR_HEADFUL=1 it opens a window on the display.
// Opens URL and waits until the page's title says "bidir: done N spp" or "bidir: failed".
// With --drop, it first waits for the page to finish its own render, then drops FILEs on the
// canvas as a user would (a DataTransfer on a drop event), and waits for "bidir: loaded" and
// the next "done". Writes {title, stats, log, image, screen} to OUT.json, where image is
// window.bidirImage (linear RGB, top row first) as base64 of little-endian f32, and screen a
// screenshot of the image on the canvas (base64 PNG).
// CHROMIUM names the browser (default /usr/bin/chromium).
import puppeteer from "puppeteer-core";
import { readFileSync, writeFileSync } from "node:fs";
import { basename } from "node:path";

const args = process.argv.slice(2);
const [url, out] = args;
const drops = [];
let timeout = 600;
for (let i = 2; i < args.length; i++) {
  if (args[i] === "--drop") {
    while (i + 1 < args.length && !args[i + 1].startsWith("--")) drops.push(args[++i]);
  } else if (args[i] === "--timeout") {
    timeout = Number(args[++i]);
  }
}
if (!url || !out) {
  console.error("usage: node drive_page.mjs URL OUT.json [--drop FILE...] [--timeout SECONDS]");
  process.exit(2);
}

const browser = await puppeteer.launch({
  executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
  headless: process.env.BIDIR_HEADFUL !== "1",
  // WebGPU on SwiftShader. Headless Chromium 156 presents a WebGPU canvas only with ANGLE
  // and the compositor on SwiftShader's Vulkan: with its defaults the first present loses
  // the device ("Could not find SharedImageBackingFactory ... WebgpuSwapChainTexture").
  // (--disable-vulkan-surface, tried too, presents as well, but a headless screenshot of
  // the canvas is then white.)
  args: [
    "--enable-unsafe-webgpu",
    "--enable-features=Vulkan",
    "--use-vulkan=swiftshader",
    "--use-angle=vulkan",
    "--use-gl=angle",
    "--no-sandbox",
    "--disable-dev-shm-usage",
    ...(process.env.BIDIR_CHROMIUM_ARGS ?? "").split(" ").filter((a) => a),
  ],
  protocolTimeout: timeout * 1000,
  dumpio: process.env.BIDIR_DUMPIO === "1",
});
const log = [];
let result = { title: "", stats: null, log, image: null };
let page;
try {
  page = await browser.newPage();
  page.on("console", (m) => log.push(`${m.type()}: ${m.text()}`));
  page.on("pageerror", (e) => log.push(`pageerror: ${e.message}`));
  await page.setViewport({ width: 900, height: 640 });
  await page.goto(url, { waitUntil: "load" });
  const settled = (prefix) =>
    page.waitForFunction(
      (p) => document.title.startsWith(p) || document.title === "bidir: failed",
      { timeout: timeout * 1000, polling: 200 },
      prefix,
    );
  await settled("bidir: done");
  if (drops.length > 0 && !(await page.title()).includes("failed")) {
    const files = drops.map((f) => ({ name: basename(f), data: readFileSync(f).toString("base64") }));
    await page.evaluate((files) => {
      window.bidirImage = undefined;
      const dt = new DataTransfer();
      for (const f of files) {
        const bytes = Uint8Array.from(atob(f.data), (c) => c.charCodeAt(0));
        dt.items.add(new File([bytes], f.name));
      }
      const canvas = document.getElementById("bidir_canvas");
      canvas.dispatchEvent(new DragEvent("dragover", { dataTransfer: dt, bubbles: true }));
      canvas.dispatchEvent(new DragEvent("drop", { dataTransfer: dt, bubbles: true }));
    }, files);
    await settled("bidir: loaded");
    await page.waitForFunction(
      () => window.bidirImage !== undefined || document.title === "bidir: failed",
      { timeout: timeout * 1000, polling: 200 },
    );
  }
  result.title = await page.title();
  result.stats = await page.evaluate(() => window.bidirStats ?? null);
  // What reaches the screen: the image's rectangle of the canvas, as a PNG (base64).
  const r = result.stats?.image_rect;
  if (r && r[2] > 0 && r[3] > 0) {
    await new Promise((done) => setTimeout(done, 500));
    result.screen = await page.screenshot({
      clip: { x: r[0], y: r[1], width: r[2], height: r[3] },
      encoding: "base64",
    });
  }
  result.image = await page.evaluate(() => {
    const img = window.bidirImage;
    if (!img) return null;
    const bytes = new Uint8Array(img.buffer, img.byteOffset, img.byteLength);
    let s = "";
    for (let i = 0; i < bytes.length; i += 0x8000) {
      s += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    }
    return btoa(s);
  });
} catch (e) {
  log.push(`driver: ${e}; the title was "${await page?.title().catch(() => "")}"`);
  result.title = result.title || "driver failed";
  // What the page showed when it gave up, beside OUT.json.
  await page?.screenshot({ path: out.replace(/\.json$/, "") + ".png" }).catch(() => {});
} finally {
  writeFileSync(out, JSON.stringify(result));
  await browser.close();
}
