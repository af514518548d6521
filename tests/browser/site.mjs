// Browser test of a site written by `dpbench site` (run by tests/site_browser.rs; docs/site.md):
// headless Chromium through playwright-core. Usage: node site.mjs SITE_DIR [SCREENSHOT_DIR]
// Checks, on every page, from file:// and from a static HTTP server on loopback: no console error,
// no request outside the site folder; sorting by a click (and reversed by a second); the animation
// plays and scrubs to the trace's angles; every link and image has its target.
import { chromium } from "playwright-core";
import fs from "node:fs";
import http from "node:http";
import path from "node:path";
import { pathToFileURL } from "node:url";

const site = path.resolve(process.argv[2] || "");
const shots = process.argv[3] ? path.resolve(process.argv[3]) : null;
const executablePath = process.env.CHROMIUM || "/usr/bin/chromium";
const failures = [];
const fail = (msg) => { failures.push(msg); console.error("FAIL: " + msg); };
const check = (ok, msg) => { if (!ok) fail(msg); };

function htmlPages(dir, rel = "") {
  let out = [];
  for (const e of fs.readdirSync(path.join(dir, rel), { withFileTypes: true })) {
    const r = rel ? rel + "/" + e.name : e.name;
    if (e.isDirectory()) out = out.concat(htmlPages(dir, r));
    else if (e.name.endsWith(".html")) out.push(r);
  }
  return out.sort();
}

// a static host: the site folder on 127.0.0.1, nothing else
const types = { ".html": "text/html; charset=utf-8", ".svg": "image/svg+xml", ".csv": "text/csv", ".toml": "text/plain" };
const server = http.createServer((req, res) => {
  const rel = decodeURIComponent(new URL(req.url, "http://x").pathname).replace(/^\/+/, "");
  const file = path.join(site, rel);
  if (!file.startsWith(site) || !fs.existsSync(file) || fs.statSync(file).isDirectory()) { res.writeHead(404); res.end(); return; }
  res.writeHead(200, { "content-type": types[path.extname(file)] || "application/octet-stream" });
  fs.createReadStream(file).pipe(res);
});
await new Promise((r) => server.listen(0, "127.0.0.1", r));
const httpBase = `http://127.0.0.1:${server.address().port}/`;
const fileBase = pathToFileURL(site).href + "/";

const browser = await chromium.launch({
  executablePath,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync"],
});
const context = await browser.newContext({ viewport: { width: 1280, height: 900 } });
const pages = htmlPages(site);
check(pages.includes("index.html"), "the site has an index.html");
let slowest = { ms: 0, page: "" };

async function open(base, rel) {
  const page = await context.newPage();
  const errors = [];
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("request", (r) => {
    const u = r.url();
    if (!u.startsWith(base) && !u.startsWith("data:")) errors.push("request outside the site: " + u);
  });
  const t0 = Date.now();
  const resp = await page.goto(base + rel, { waitUntil: "load" });
  const ms = Date.now() - t0;
  if (ms > slowest.ms) slowest = { ms, page: base + rel };
  if (resp && base.startsWith("http")) check(resp.ok(), `${rel}: HTTP ${resp.status()}`);
  return { page, errors };
}

// 1. every page, both ways: no console error, no outside request, and every link and image has its target
for (const base of [fileBase, httpBase]) {
  for (const rel of pages) {
    const { page, errors } = await open(base, rel);
    await page.waitForTimeout(50);
    for (const e of errors) fail(`${base}${rel}: ${e}`);
    const targets = await page.evaluate(() => [
      ...Array.from(document.querySelectorAll("a[href]"), (a) => a.href),
      ...Array.from(document.querySelectorAll("img[src]"), (i) => i.src),
    ]);
    for (const t of targets) {
      check(t.startsWith(base), `${rel}: link outside the site: ${t}`);
      if (base !== fileBase || !t.startsWith(base)) continue; // files checked once, from disk
      const u = new URL(t);
      const file = decodeURIComponent(u.pathname);
      check(fs.existsSync(file) && fs.statSync(file).isFile(), `${rel}: link target missing: ${t}`);
      if (u.hash && file.endsWith(".html") && fs.existsSync(file)) {
        const id = decodeURIComponent(u.hash.slice(1));
        check(fs.readFileSync(file, "utf8").includes(`id="${id}"`), `${rel}: ${t}: no element with id ${id}`);
      }
    }
    await page.close();
  }
}

// 2. sorting: the first board's performance table, by a numeric column with "—" cells, and by name
const boards = pages.filter((p) => p.endsWith("/index.html"));
check(boards.length > 0, "the site has a board page");
const cellValues = (page, table, col) => page.$$eval(`${table} tbody tr`, (rows, c) =>
  rows.map((r) => { const td = r.cells[c]; return td.hasAttribute("data-missing") ? null : td.getAttribute("data-v"); }), col);
{
  const { page } = await open(fileBase, boards[0]);
  const table = await page.$eval("table.sortable[id$='-performance']", (t) => "#" + t.id);
  const heads = await page.$$eval(`${table} thead th`, (ths) => ths.map((th) => th.getAttribute("data-key")));
  // controller names first (ascending puts the rows without a swing-up time first), so that sorting
  // by swing-up time has to move the "—" cells to the end
  const steps = [["controller", false, "ascending"], ["swingup_time_s", true, "ascending"], ["swingup_time_s", true, "descending"],
    ["controller", false, "ascending"], ["swingup_time_s", true, "descending"], ["realai", true, "ascending"],
    ["realai", true, "descending"], ["controller", false, "ascending"], ["controller", false, "descending"]];
  for (const [key, numeric, dir] of steps) {
    const col = heads.indexOf(key);
    check(col >= 0, `${table}: column ${key}`);
    if (col < 0) continue;
    const before = await cellValues(page, table, col);
    const was = await page.$eval(`${table} thead th:nth-child(${col + 1})`, (th) => th.getAttribute("aria-sort"));
    // a header sorts ascending on its first click (other headers' clicks reset it), then reverses
    const clicks = was === null ? (dir === "ascending" ? 1 : 2) : (was === dir ? 2 : 1);
    for (let c = 0; c < clicks; c++) await page.click(`${table} thead th:nth-child(${col + 1}) button`);
    const got = await cellValues(page, table, col);
    check(got.length === before.length, `${key} ${dir}: rows kept`);
    const present = got.filter((v) => v !== null);
    const firstMissing = got.indexOf(null);
    check(firstMissing < 0 || got.slice(firstMissing).every((v) => v === null), `${key} ${dir}: "—" cells last: ${got}`);
    const want = [...present].sort((a, b) => (numeric ? parseFloat(a) - parseFloat(b) : a.localeCompare(b)));
    if (dir === "descending") want.reverse();
    check(JSON.stringify(present) === JSON.stringify(want), `${key} ${dir}: ${present} != ${want}`);
    const aria = await page.$eval(`${table} thead th:nth-child(${col + 1})`, (th) => th.getAttribute("aria-sort"));
    check(aria === dir, `${key}: aria-sort ${aria}, expected ${dir}`);
  }
  if (shots) await page.screenshot({ path: path.join(shots, "board.png"), fullPage: true });
  await page.close();
}

// 3. the animation: plays (the links move), scrubs to the trace's angles at that time
const controllerPages = pages.filter((p) => /\/controller_[^/]+\.html$/.test(p));
check(controllerPages.length > 0, "the site has controller pages");
let animated = 0, movedPages = 0;
for (const rel of controllerPages) {
  const { page } = await open(fileBase, rel);
  if (!(await page.$("#pendulum"))) { await page.close(); continue; }
  animated += 1;
  const tip = () => page.$eval("#link2", (l) => [l.getAttribute("x2"), l.getAttribute("y2")].join(","));
  const before = await tip();
  await page.selectOption("#speed", "4");
  await page.click("#play");
  await page.waitForTimeout(700);
  await page.click("#play"); // pause
  const after = await tip();
  const t = parseFloat(await page.$eval("#pendulum", (s) => s.getAttribute("data-t")));
  check(t > 0.5, `${rel}: time advanced while playing (t = ${t})`);
  // a controller that leaves the pendulum hanging (LQR at the top, from the bottom) draws no motion
  const moves = await page.evaluate(() => {
    const tr = JSON.parse(document.getElementById("trace-data").textContent);
    const played = tr.t.filter((t) => t <= parseFloat(document.getElementById("pendulum").getAttribute("data-t"))).length;
    const q = tr.q1.slice(0, played).concat(tr.q2.slice(0, played));
    return Math.max(...q) - Math.min(...q) > 0.01;
  });
  if (moves) movedPages += 1;
  check(!moves || before !== after, `${rel}: the links moved while playing (${before} → ${after})`);
  // scrub to a frame and compare with the downloadable trajectory at that time
  const max = parseInt(await page.$eval("#scrub", (s) => s.max), 10);
  const k = Math.floor(max * 0.6);
  await page.$eval("#scrub", (s, v) => { s.value = String(v); s.dispatchEvent(new Event("input")); }, k);
  const shown = await page.$eval("#pendulum", (s) => ["data-t", "data-q1", "data-q2"].map((a) => parseFloat(s.getAttribute(a))));
  const csvLink = await page.$eval("a[href$='_trajectory.csv']", (a) => a.href);
  const rows = fs.readFileSync(decodeURIComponent(new URL(csvLink).pathname), "utf8").trim().split("\n");
  check(rows[0] === "time,pos1,pos2,vel1,vel2,tau1,tau2", `${rel}: trajectory header ${rows[0]}`);
  const row = rows.slice(1).map((l) => l.split(",").map(Number)).find((r) => Math.abs(r[0] - shown[0]) < 5e-5);
  check(row !== undefined, `${rel}: a trajectory row at t = ${shown[0]}`);
  if (row) {
    check(Math.abs(row[1] - shown[1]) < 1e-3 && Math.abs(row[2] - shown[2]) < 1e-3,
      `${rel}: angles at t = ${shown[0]}: shown ${shown.slice(1)}, trace ${row.slice(1, 3)}`);
  }
  // and the drawing agrees with the angles
  const geo = await page.evaluate(() => {
    const tr = JSON.parse(document.getElementById("trace-data").textContent);
    const l = document.getElementById("link1");
    return { tr: { l1: tr.l1, l2: tr.l2 }, x2: parseFloat(l.getAttribute("x2")), y2: parseFloat(l.getAttribute("y2")) };
  });
  const scale = 130 / (geo.tr.l1 + geo.tr.l2);
  check(Math.abs(geo.x2 - (150 + scale * geo.tr.l1 * Math.sin(shown[1]))) < 0.02 &&
    Math.abs(geo.y2 - (150 + scale * geo.tr.l1 * Math.cos(shown[1]))) < 0.02, `${rel}: elbow drawn at q1`);
  if (shots && animated === 1) await page.screenshot({ path: path.join(shots, "controller.png"), fullPage: true });
  await page.close();
}
check(animated > 0, "at least one controller page has an animation");
check(movedPages > 0, "at least one animation shows motion");

await browser.close();
server.close();
console.log(`checked ${pages.length} pages (file:// and http), ${animated} animations; slowest load ${slowest.ms} ms (${slowest.page})`);
if (failures.length) { console.error(`${failures.length} failure(s)`); process.exit(1); }
