// SPDX-License-Identifier: Apache-2.0
// The view page in a real browser (Debian's Chromium, headless, driven by
// playwright-core): against a running sim graph, the page must receive at
// least 100 messages, show the EECP numbers the same run wrote to its CSV
// (same sequence number), draw the arm (non-blank canvas) and list every
// node in its statistics table. Saves a screenshot. With ARM `any`, ROBOT
// is an arm other than the paper's, simulated by sim_arm: the page must
// name its frame and chart its own joints.
//
//   node view_browser.mjs STRAINFLOW ROBOT WORKDIR SCREENSHOT.png [paper|any]
import { spawn } from "node:child_process";
import fs from "node:fs";
import path from "node:path";
import { chromium } from "playwright-core";

const [exe, robot, work, shot, arm = "paper"] = process.argv.slice(2);
const fail = (msg) => { console.error("FAIL:", msg); process.exit(1); };
const browserPath = ["/usr/bin/chromium", "/usr/bin/chromium-headless-shell"].find((p) => fs.existsSync(p))
  || fail("no Chromium (Debian package chromium)");

fs.rmSync(work, { recursive: true, force: true });
fs.mkdirSync(work, { recursive: true });
const csvPath = path.join(work, "estimate.csv"), urlFile = path.join(work, "url");
const graph = path.join(work, "graph.yaml");
const paperNodes = `
  acquire:   {plugin: sim, rate_hz: 1000, motion: sine, shoulder: 0.3, elbow: -0.6, payload: 5}
  filter:    {plugin: condition, input: acquire}
  shape:     {plugin: lagrange, input: filter}
  rbme:      {plugin: chain, input: shape}
  transform: {plugin: global, input: rbme}
  csv:       {plugin: csv, input: transform, path: ${csvPath}}
  view:      {plugin: view, input: transform, port: 0, url_file: ${urlFile}}
`;
const anyNodes = `
  acquire:   {plugin: sim_arm, rate_hz: 1000, motion: sine, amplitude: 0.6, frequency: 0.25, payload: 2}
  shape:     {plugin: lagrange, input: acquire}
  rbme:      {plugin: chain, input: shape, variant: exact}
  csv:       {plugin: csv, input: rbme, path: ${csvPath}}
  view:      {plugin: view, input: rbme, port: 0, url_file: ${urlFile}}
`;
const nodeNames = arm === "any" ? ["acquire", "shape", "rbme", "csv", "view"]
  : ["acquire", "filter", "shape", "rbme", "transform", "csv", "view"];
fs.writeFileSync(graph, `robot: ${robot}\nnodes:${arm === "any" ? anyNodes : paperNodes}`);
const log = [];
const run = spawn(exe, ["run", graph, "--quiet", "--duration", "25"], { stdio: ["ignore", "pipe", "pipe"] });
run.stdout.on("data", (d) => log.push(String(d)));
run.stderr.on("data", (d) => log.push(String(d)));
const exited = new Promise((res) => run.on("exit", (code, sig) => res({ code, sig })));

const t0 = Date.now();
while (!(fs.existsSync(urlFile) && fs.readFileSync(urlFile, "utf8").endsWith("\n"))) {
  if (Date.now() - t0 > 20000) fail(`the view never came up: ${log.join("")}`);
  await new Promise((r) => setTimeout(r, 50));
}
const url = fs.readFileSync(urlFile, "utf8").trim();

const browser = await chromium.launch({
  executablePath: browserPath, headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--use-angle=swiftshader", "--enable-unsafe-swiftshader"],
});
let seen;
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
  const errors = [];
  page.on("pageerror", (e) => errors.push(String(e)));
  page.on("console", (m) => { if (m.type() === "error") errors.push(m.text()); });
  await page.goto(url);
  await page.waitForFunction(() => window.strainflowView && window.strainflowView.messages >= 100, null, { timeout: 30000 });
  await page.waitForFunction(() => document.querySelectorAll("#stats tbody tr").length > 0, null, { timeout: 10000 });
  await page.waitForTimeout(500);  // a few frames drawn
  // One task: the numbers shown together are one scan's.
  seen = await page.evaluate(() => {
    const text = (id) => document.getElementById(id).textContent;
    const c = document.getElementById("arm");
    const t = document.createElement("canvas");
    t.width = c.width; t.height = c.height;
    const g = t.getContext("2d");
    g.drawImage(c, 0, 0);
    const px = g.getImageData(0, 0, t.width, t.height).data;
    const bg = [px[0], px[1], px[2]];
    let differ = 0;
    for (let i = 0; i < px.length; i += 4)
      if (Math.abs(px[i] - bg[0]) + Math.abs(px[i + 1] - bg[1]) + Math.abs(px[i + 2] - bg[2]) > 30) differ++;
    return {
      seq: Number(text("eecp-seq")), x: text("eecp-x"), y: text("eecp-y"), z: text("eecp-z"),
      dx: text("eecp-dx"), dy: text("eecp-dy"), dz: text("eecp-dz"),
      messages: window.strainflowView.messages, renderer: text("renderer"), frame: text("eecp-frame"),
      joints: window.strainflowView.joints.map((j) => j.name),
      canvas: { w: t.width, h: t.height, differ },
      nodes: [...document.querySelectorAll("#stats tbody tr")].map((r) => [...r.children].map((td) => td.textContent)),
    };
  });
  await page.screenshot({ path: shot, fullPage: true });
  if (errors.length) fail(`the page logged errors: ${errors.join("; ")}`);
} finally {
  await browser.close();
}
run.kill("SIGINT");
const { code } = await exited;
if (code !== 130 && code !== 0) fail(`strainflow exited ${code}: ${log.join("")}`);

// The CSV row with the page's sequence number.
const lines = fs.readFileSync(csvPath, "utf8").trim().split("\n");
const head = lines[0].split(",");
const row = lines.slice(1).map((l) => l.split(",")).find((r) => Number(r[0]) === seen.seq);
if (!row) fail(`seq ${seen.seq} shown on the page is not in the CSV`);
const col = (name) => Number(row[head.indexOf(name)]);
for (const [k, scale, digits] of [["x", 1, 6], ["y", 1, 6], ["z", 1, 6], ["dx", 1e3, 4], ["dy", 1e3, 4], ["dz", 1e3, 4]]) {
  const want = col(k) * scale, got = Number(seen[k]);
  if (!(Math.abs(got - want) <= 0.5 * 10 ** -digits + 1e-12)) fail(`seq ${seen.seq} ${k}: page ${seen[k]}, CSV ${want}`);
}
const names = seen.nodes.map((r) => r[0]);
for (const n of nodeNames)
  if (!names.includes(n)) fail(`node ${n} missing from the page's table (${names})`);
const wantFrame = arm === "any" ? "bench" : "G", wantJoints = arm === "any" ? "shoulder,elbow" : "yaw,shoulder,elbow";
if (seen.frame !== wantFrame) fail(`the EECP panel names frame ${seen.frame}, expected ${wantFrame}`);
if (String(seen.joints) !== wantJoints) fail(`the joints chart shows ${seen.joints}, expected ${wantJoints}`);
const acq = seen.nodes.find((r) => r[0] === "acquire");
if (!(Number(acq[4]) > 0)) fail(`the table shows no scans out for acquire: ${acq}`);
const share = seen.canvas.differ / (seen.canvas.w * seen.canvas.h);
if (seen.canvas.w < 100 || share < 0.002) fail(`the arm canvas looks blank: ${JSON.stringify(seen.canvas)}`);
console.log(`browser (${arm} arm): ${seen.messages} messages; seq ${seen.seq} shown as in the CSV (x ${seen.x} m); ` +
  `${(100 * share).toFixed(1)}% of the canvas drawn (${seen.renderer}); ${names.length} nodes in the table; ${shot}`);
