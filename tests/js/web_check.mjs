// Independent clients of brids_web (deploy/web) during a real distributed run, driven by ctest
// (tests/integration/web):
//
//   node web_check.mjs foxglove  --bin DIR --source DIR --scratch DIR --domain N
//       A lockstep run (brids_launch, a short config with a `web` node): the official
//       @foxglove/ws-protocol client connects, checks every BRIDS topic's channel (cdr, omgidl,
//       the IDL text of idl/wire/brids.idl, the fully qualified type), subscribes to brids/pose
//       and brids/scene, decodes poses with @foxglove/omgidl-serialization and compares them
//       with what an independent DDS reader (web_bus_reader, plain C) took off the bus; the
//       scene's robots sit where the bus had them. Without web.control the dashboard offers no
//       control and POST /api/control is refused.
//   node web_check.mjs dashboard --bin DIR --source DIR --scratch DIR --domain N --chromium EXE
//                                --shots DIR
//       A real-time run with web.control: headless Chromium (playwright-core) loads the
//       dashboard, sees the robots move and the episode table grow, saves dashboard.png to
//       --shots; clicking E-STOP latches the e-stop on the bus (the independent reader sees
//       brids/estop engaged by brids_web's source id) and the page shows it latched.
// Every wait has a deadline. Exit 0 when every check held; 1 (with the failed check) otherwise.
import assert from "node:assert/strict";
import { spawn } from "node:child_process";
import { mkdirSync, readFileSync, rmSync, writeFileSync } from "node:fs";
import { join } from "node:path";

import { parseIDL } from "@foxglove/omgidl-parser";
import { MessageReader } from "@foxglove/omgidl-serialization";
import wsProtocol from "@foxglove/ws-protocol";
import { chromium } from "playwright-core";
import { WebSocket } from "ws";

const { FoxgloveClient } = wsProtocol;  // a CommonJS package

// The topics of idl/dds/topics.hpp, written down here on purpose: the test equipment shares no
// code with the node.
const TOPICS = [
  "brids/pose", "brids/frame", "brids/truth", "brids/action", "brids/estop", "brids/episode",
  "brids/operator", "brids/episode_stats", "brids/qtable", "brids/qtable_merged",
  "brids/episode_record", "brids/telemetry", "brids/robot_truth",
];
const WEB_SOURCE_ID = 201;  // web.source_id's default
const AGENTS = 3;

function args() {
  const [mode, ...rest] = process.argv.slice(2);
  const a = { mode };
  for (let i = 0; i < rest.length; i += 2) a[rest[i].replace(/^--/, "")] = rest[i + 1];
  for (const k of ["bin", "source", "scratch", "domain"]) assert.ok(a[k], `--${k} is required`);
  return a;
}

function sleep(ms) {
  return new Promise((r) => setTimeout(r, ms));
}

async function until(what, ms, predicate) {
  const end = Date.now() + ms;
  for (;;) {
    const v = await predicate();
    if (v) return v;
    if (Date.now() > end) throw new Error(`timed out after ${ms} ms waiting for ${what}`);
    await sleep(50);
  }
}

const children = [];  // every child, so a failure or the deadline never leaves one running

// A child process whose output is kept (and written to a log when it exits) and can be waited on.
class Child {
  constructor(label, program, argv, logFile) {
    children.push(this);
    this.label = label;
    this.out = "";
    this.exit = null;
    this.proc = spawn(program, argv, { stdio: ["ignore", "pipe", "pipe"] });
    const take = (chunk) => {
      this.out += chunk.toString();
    };
    this.proc.stdout.on("data", take);
    this.proc.stderr.on("data", take);
    this.proc.on("exit", (code, signal) => {
      this.exit = { code, signal };
      writeFileSync(logFile, this.out);
    });
    this.proc.on("error", (e) => {
      this.out += `spawn failed: ${e.message}\n`;
      this.exit = { code: 127, signal: null };
    });
  }
  async line(what, regex, ms) {
    return until(`${this.label}: ${what}`, ms, () => {
      const m = this.out.match(regex);
      if (m) return m;
      if (this.exit) throw new Error(`${this.label} exited (${JSON.stringify(this.exit)}) before ${what}:\n${this.out.slice(-3000)}`);
      return null;
    });
  }
  async stop(ms = 15000) {
    if (!this.exit) this.proc.kill("SIGTERM");
    try {
      await until(`${this.label} to exit`, ms, () => this.exit);
    } catch (e) {
      this.proc.kill("SIGKILL");
      throw e;
    }
    return this.exit;
  }
}

function writeConfig(a, { realTime, control }) {
  const base = join(a.source, "deploy", "config", realTime ? "sim_realtime.pbtxt" : "sim_local.pbtxt");
  const episode = realTime
    ? `episode { iterations: 100 episodes: 30 agents: ${AGENTS} }`
    : `episode { iterations: 300 episodes: 8 agents: ${AGENTS} }`;
  const runtime = realTime ? "mode: REAL_TIME frame_period_s: 0.02 decision_period_s: 0.02 auto_start: true" : "";
  const text = `base: ${JSON.stringify(base)}
${episode}
run { seed: 3 out_dir: ${JSON.stringify(join(a.scratch, "out"))} }
runtime {
  domain_id: ${a.domain}
  observers: 1
  ${runtime}
  launch {
    grace_period_s: 3
    node { kind: "simulator" essential: true }
    node { kind: "agent" }
    node { kind: "coordinator" essential: true exit_ends_run: true }
    node { kind: "web" }
  }
}
web { port: 0 control: ${control} }
`;
  const file = join(a.scratch, "web_test.pbtxt");
  writeFileSync(file, text);
  return file;
}

async function startRun(a, options) {
  const config = writeConfig(a, options);
  const launch = new Child("brids_launch", join(a.bin, "brids_launch"), ["--config", config],
                           join(a.scratch, "launch.log"));
  const m = await launch.line("brids_web serving", /serving http:\/\/127\.0\.0\.1:(\d+)\//, 30000);
  return { launch, port: Number(m[1]) };
}

function busReader(a, argv, name) {
  return new Child(name, join(a.bin, "web_bus_reader"), argv, join(a.scratch, `${name}.log`));
}

async function foxglove(a) {
  const posesFile = join(a.scratch, "bus_poses.jsonl");
  const reader = busReader(a, ["poses", a.domain, posesFile, "50"], "bus_poses");
  await reader.line("ready", /ready/, 10000);
  // Real time at 50 Hz: the run lasts as long as the test needs whatever the machine's speed (a
  // lockstep run on an idle machine ended before brids_web's 20 ms polls had seen 300 poses).
  const { launch, port } = await startRun(a, { realTime: true, control: false });
  const base = `http://127.0.0.1:${port}`;

  // No control without web.control: the page says so, the endpoint refuses.
  const page = await fetch(`${base}/`);
  assert.equal(page.status, 200);
  assert.match(await page.text(), /BRIDS live run/);
  const state = await (await fetch(`${base}/api/state`)).json();
  assert.equal(state.control, false, "web.control is off: the dashboard must not offer control");
  const refused = await fetch(`${base}/api/control?key=e`, { method: "POST" });
  assert.equal(refused.status, 403, "POST /api/control must be refused without web.control");

  const idl = readFileSync(join(a.source, "idl", "wire", "brids.idl"), "utf8");
  const client = new FoxgloveClient({
    ws: new WebSocket(`ws://127.0.0.1:${port}`, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]),
  });
  let serverInfo = null;
  let channels = null;
  const errors = [];
  client.on("serverInfo", (i) => { serverInfo = i; });
  client.on("advertise", (c) => { channels = c; });
  client.on("error", (e) => errors.push(String(e)));
  client.on("status", (s) => { if (s.level >= 1) errors.push(`status: ${s.message}`); });
  await until("serverInfo and advertise", 10000, () => serverInfo && channels);

  for (const topic of TOPICS) {
    const c = channels.find((x) => x.topic === topic);
    assert.ok(c, `no channel for ${topic}`);
    assert.equal(c.encoding, "cdr", topic);
    assert.equal(c.schemaEncoding, "omgidl", topic);
    assert.equal(c.schema, idl, `${topic}: the schema is not idl/wire/brids.idl`);
    assert.match(c.schemaName, /^brids::wire::[A-Za-z]+$/, topic);
    assert.ok(parseIDL(c.schema).some((d) => d.name === c.schemaName), `${topic}: ${c.schemaName} not in the IDL`);
  }
  const pose = channels.find((x) => x.topic === "brids/pose");
  assert.equal(pose.schemaName, "brids::wire::Pose");
  const scene = channels.find((x) => x.topic === "brids/scene");
  assert.ok(scene, "no brids/scene channel");
  assert.equal(scene.schemaName, "foxglove.SceneUpdate");
  assert.equal(scene.encoding, "json");
  assert.equal(scene.schemaEncoding, "jsonschema");
  assert.equal(JSON.parse(scene.schema).title, "foxglove.SceneUpdate");

  const poseReader = new MessageReader("brids::wire::Pose", parseIDL(pose.schema));
  const poses = [];
  const scenes = [];
  const poseSub = client.subscribe(pose.id);
  const sceneSub = client.subscribe(scene.id);
  client.on("message", ({ subscriptionId, data }) => {
    const bytes = new Uint8Array(data.buffer, data.byteOffset, data.byteLength);
    if (subscriptionId === poseSub) poses.push(poseReader.readMessage(bytes));
    if (subscriptionId === sceneSub) scenes.push(JSON.parse(new TextDecoder().decode(bytes)));
  });
  await until("300 poses and 5 scenes from brids_web", 40000, () => {
    if (launch.exit) throw new Error(`the run ended early: ${JSON.stringify(launch.exit)}\n${launch.out.slice(-2000)}`);
    return poses.length >= 300 && scenes.length >= 5;
  });
  client.close();
  await launch.stop();
  await reader.stop();
  assert.deepEqual(errors, [], "client errors or warnings");

  const bus = new Map();
  for (const line of readFileSync(posesFile, "utf8").split("\n")) {
    if (!line) continue;
    const p = JSON.parse(line);
    bus.set(`${p.entity_id}/${p.episode}/${p.frame}`, p);
  }
  assert.ok(bus.size >= 300, `the independent reader took only ${bus.size} poses`);
  let compared = 0;
  for (const p of poses) {
    const key = `${p.entity_id}/${p.episode}/${p.frame}`;
    if (p.episode === 0) continue;  // before the first episode: nothing to compare with
    const b = bus.get(key);
    assert.ok(b, `brids_web sent pose ${key}, which the bus never carried`);
    assert.deepEqual({ x: p.x_mm, y: p.y_mm, theta: p.theta_rad, kind: p.kind },
                     { x: b.x_mm, y: b.y_mm, theta: b.theta_rad, kind: b.kind }, `pose ${key}`);
    ++compared;
  }
  assert.ok(compared >= 250, `only ${compared} poses compared`);

  // The scene: every entity, and each robot where the bus had that robot at some frame.
  const last = scenes[scenes.length - 1];
  const ids = new Set(last.entities.map((e) => e.id));
  for (const id of ["arena", "goal", "beetle", "trail", ...Array.from({ length: AGENTS }, (_, k) => `robot-${k + 1}`)]) {
    assert.ok(ids.has(id), `scene entity ${id} missing: ${[...ids]}`);
  }
  const busOf = (entity) => [...bus.values()].filter((p) => p.entity_id === entity);
  for (let id = 1; id <= AGENTS; ++id) {
    const e = last.entities.find((x) => x.id === `robot-${id}`);
    const at = e.cylinders[0].pose.position;
    assert.ok(e.arrows.length === 1 && e.texts[0].text === String(id), `robot-${id}: heading and id`);
    assert.ok(busOf(id).some((p) => Math.abs(p.x_mm - at.x * 1000) < 1e-6 && Math.abs(p.y_mm - at.y * 1000) < 1e-6),
              `robot-${id} drawn at (${at.x}, ${at.y}) m, where the bus never had it`);
  }
  const trail = last.entities.find((x) => x.id === "trail");
  assert.ok(trail.lines.length === 1 && trail.lines[0].points.length >= 2, "the beetle's trail");
  console.log(`foxglove: ${poses.length} poses from brids_web, ${compared} equal to the bus's ` +
              `(${bus.size} on the bus), ${scenes.length} scenes`);
}

async function dashboard(a) {
  assert.ok(a.chromium && a.shots, "--chromium and --shots are required");
  const { launch, port } = await startRun(a, { realTime: true, control: true });
  const browser = await chromium.launch({
    executablePath: a.chromium, headless: true, timeout: 30000,
    args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
  });
  let estop = null;
  try {
    const page = await browser.newPage({ viewport: { width: 1280, height: 820 } });
    await page.goto(`http://127.0.0.1:${port}/`, { timeout: 15000 });
    await page.waitForFunction((n) => document.querySelectorAll("#arena g.robot").length >= n,
                               AGENTS, { timeout: 20000 });
    const robot = '#arena g.robot[data-id="1"]';
    const start = await page.$eval(robot, (e) => [e.dataset.x, e.dataset.y]);
    await page.waitForFunction(([sel, x, y]) => {
      const e = document.querySelector(sel);
      return e && (e.dataset.x !== x || e.dataset.y !== y);
    }, [robot, ...start], { timeout: 15000 });
    const rows = () => page.$$eval("#episodes tbody tr", (r) => r.length);
    await page.waitForFunction(() => document.querySelectorAll("#episodes tbody tr").length >= 1,
                               null, { timeout: 30000 });
    const before = await rows();
    await page.waitForFunction((n) => document.querySelectorAll("#episodes tbody tr").length > n,
                               before, { timeout: 30000 });
    const after = await rows();
    await page.waitForFunction(() => document.querySelectorAll("#arrival-plot .arrival-point").length >= 2,
                               null, { timeout: 10000 });
    assert.equal(await page.$eval("#estop-state", (e) => e.textContent), "clear");
    assert.equal(await page.$eval("#controls", (e) => e.hidden), false, "web.control: the controls show");
    mkdirSync(a.shots, { recursive: true });
    const shot = join(a.shots, "dashboard.png");
    await page.screenshot({ path: shot });

    estop = busReader(a, ["estop", a.domain, String(WEB_SOURCE_ID), "20"], "bus_estop");
    await estop.line("ready", /ready/, 10000);
    await page.click("#btn-estop");
    const engaged = await estop.line("the e-stop engaged on the bus", /engaged (\d+): (.*)/, 10000);
    assert.equal(Number(engaged[1]), WEB_SOURCE_ID);
    await page.waitForFunction(() => document.querySelector("#estop-state").textContent === "LATCHED",
                               null, { timeout: 10000 });
    console.log(`dashboard: robots moved, episode table ${before} -> ${after} rows, screenshot ${shot}; ` +
                `e-stop on the bus: "${engaged[2]}"`);
  } finally {
    await browser.close();
    await launch.stop();
    if (estop) await estop.stop();
  }
}

const a = args();
rmSync(a.scratch, { recursive: true, force: true });
mkdirSync(a.scratch, { recursive: true });
function killAll() {
  for (const c of children) if (!c.exit) c.proc.kill("SIGKILL");
}
const watchdog = setTimeout(() => {
  console.error("web_check: 55 s deadline passed");
  for (const c of children) if (!c.exit) c.proc.kill("SIGTERM");
  setTimeout(() => { killAll(); process.exit(1); }, 3000);
}, 55000);
try {
  if (a.mode === "foxglove") await foxglove(a);
  else if (a.mode === "dashboard") await dashboard(a);
  else throw new Error(`unknown mode ${a.mode} (foxglove | dashboard)`);
  clearTimeout(watchdog);
  process.exit(0);
} catch (e) {
  console.error(`web_check ${a.mode}: FAILED: ${e.stack || e}`);
  for (const c of children) if (!c.exit) c.proc.kill("SIGTERM");
  await sleep(3000);
  killAll();
  process.exit(1);
}
