// Drives the console page in Debian's chromium (headless, playwright-core, kept off the
// network) the way a surgeon does: mouse drags on the box's TransformControls handle.
//
//   node drive_console.mjs check --url URL --screenshot PNG      the browser test's page side
//   node drive_console.mjs live --url URL --screenshot PNG    during a grinding run: plan, registration,
//                                                                 live tool, monitors shown; then STOP,
//                                                                 then re-arm (two presses)
//   node drive_console.mjs bench --url URL --edits N [--warmup 1] [--antialias 0]
//                                                                 edit -> surface drawn, p50/p99
//
// Prints one JSON line (the result) on stdout; exit 0 when every check passed, 1 otherwise,
// 2 for a bad command line. The DDS side of the checks (a BoundingBox and a StopCommand
// arrived) is the caller's: tests/console/console_browser_test.cpp.
import { chromium } from 'playwright-core';

const args = process.argv.slice(2);
const mode = args[0];
const opt = (name, fallback) => {
  const i = args.indexOf(`--${name}`);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : fallback;
};
const url = opt('url');
if (!['check', 'bench', 'live'].includes(mode) || !url || !/^http:\/\/(127\.0\.0\.1|localhost|\[::1\]):\d+\/$/.test(url)) {
  console.error('usage: drive_console.mjs check|bench --url http://127.0.0.1:PORT/ [--screenshot PNG] [--edits N]');
  console.error('(the URL must be on loopback)');
  process.exit(2);
}
const timeoutMs = Number(opt('timeout-s', '90')) * 1000;

// Off the network: no proxy, every host name but loopback unresolvable, no background
// services. --no-sandbox because tests run as root.
const browser = await chromium.launch({
  executablePath: opt('chromium', '/usr/bin/chromium'),
  headless: true,
  args: ['--no-sandbox', '--no-proxy-server', '--host-resolver-rules=MAP * ~NOTFOUND , EXCLUDE 127.0.0.1',
    '--disable-background-networking', '--disable-component-update', '--no-first-run', '--disable-sync',
    '--disable-default-apps', '--disable-extensions', '--metrics-recording-only', '--use-angle=swiftshader',
    '--enable-unsafe-swiftshader'],
});
const result = { mode, ok: false, checks: {} };
const fail = (why) => { throw new Error(why); };
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
  const pageErrors = [];    // uncaught exceptions in the page: a defect, the run fails
  const consoleErrors = [];  // console.error lines (e.g. a refused reconnect): reported only
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') consoleErrors.push(m.text()); });
  // Nothing but the console itself may be fetched.
  const origin = new URL(url).origin;
  await page.route('**/*', (route) => (route.request().url().startsWith(origin) ? route.continue() : route.abort()));
  await page.goto(url + (opt('antialias') === '0' ? '?antialias=0' : ''));
  const L = (expr, arg) => page.evaluate(expr, arg);
  const waitFor = (fn, arg, what, ms = timeoutMs) =>
    page.waitForFunction(fn, arg, { timeout: ms, polling: 50 }).catch(() => fail(`timed out waiting for ${what}`));

  if (mode === 'live') {
    // The arm is grinding: everything the surgeon watches must be on the page.
    await waitFor(() => {
      const l = window.lamina;
      return l && l.connected && l.pathVersion > 0 && l.plan && l.plan.verified && l.registration && l.registration.valid &&
        l.robot && l.robot.program_running && l.robot.tip_image_mm && l.robot.current_waypoint > 0 &&
        l.monitors && Object.values(l.monitors).length >= 2 && Object.values(l.monitors).every((m) => m.armed) &&
        l.surfaceVersion > 0 && l.pairsVersion > 0;
    }, null, 'plan, registration, live tool, armed monitors, surface and points').catch(async (e) => {
      const seen = await L(() => ({ path: window.lamina.pathVersion, plan: window.lamina.plan, registration: window.lamina.registration,
        robot: window.lamina.robot, motion: window.lamina.motion, monitors: window.lamina.monitors, surface: window.lamina.surfaceVersion,
        pairs: window.lamina.pairsVersion }));
      throw new Error(`${e.message}; the page had ${JSON.stringify(seen)}`);
    });
    result.checks.live = await L(() => ({ plan: window.lamina.plan, registration: window.lamina.registration,
      robot: window.lamina.robot, monitors: Object.keys(window.lamina.monitors) }));
    // STOP at once (the run is short), then the pictures: the page still shows the plan, the
    // tool where it stopped, the monitors and the events.
    await page.click('#stop');
    const shot = opt('screenshot');
    // The console hears its own stop back on lamina/safety/stop, and the arm stops.
    await waitFor(() => window.lamina.events.some((e) => e.kind === 'stop' && e.channel === 'operator'), null, 'the operator stop on DDS', 10000);
    await waitFor(() => window.lamina.motion && window.lamina.motion.state === 'stopped', null, 'the motion to be stopped', 20000);
    result.checks.motion = await L(() => window.lamina.motion);
    // Re-arm is explicit: one press sends nothing (the button asks to be pressed again within
    // 3 s and then falls back); two presses send an OperatorCommand, and on every safety
    // channel the page shows a monitor answers on lamina/safety/event (armed, or refused with its
    // reason; monitors sharing a channel are heard through its strongest writer).
    const rearmAcks = () => L(() => window.lamina.commandAcks.filter((a) => a.command === 'rearm').length);
    await page.click('#rearm');
    await page.waitForTimeout(3500);
    if ((await rearmAcks()) !== 0) fail('one press of re-arm sent a command');
    const channels = await L(() => Object.values(window.lamina.monitors).map((m) => m.channel));
    const answersBefore = await L(() => window.lamina.events.filter((e) => e.rule === 'operator_rearm').length);
    await page.click('#rearm');
    await page.click('#rearm');
    await waitFor(() => window.lamina.commandAcks.some((a) => a.command === 'rearm' && a.sent && a.readers > 0), null,
      'the re-arm command to be sent', 10000);
    await waitFor(({ n, want }) => {
      const got = new Set(window.lamina.events.filter((e) => e.rule === 'operator_rearm').slice(n).map((e) => e.channel));
      return want.every((c) => got.has(c));
    }, { n: answersBefore, want: channels }, `an operator_rearm answer on every safety channel (${channels})`, 15000);
    result.checks.rearm = await L((n) => window.lamina.events.filter((e) => e.rule === 'operator_rearm').slice(n)
      .map((e) => ({ channel: e.channel, armed: e.armed, message: e.message })), answersBefore);
    if ((await rearmAcks()) !== 1) fail('two presses of re-arm must send exactly one command');
    if (shot) await page.screenshot({ path: shot });
    if (pageErrors.length) fail(`uncaught errors in the page: ${pageErrors.join(' | ')}`);
    result.ok = true;
    await browser.close();
    console.log(JSON.stringify(result));
    process.exit(0);
  }
  await waitFor(() => window.lamina && window.lamina.connected && window.lamina.boxReceived, null, 'the page to connect and show the box');
  await waitFor(() => Object.values(window.lamina.slicesDrawn).every((n) => n > 0), null, 'the three slices');
  result.checks.slices = await L(() => window.lamina.slicesDrawn);

  // One drag of the box's centre handle (TransformControls, translate mode) by dx pixels;
  // returns the edit's latency (ms) from the page once the surface of its revision is drawn.
  const drag = async (dx, what = 'position') => {
    const probe = what === 'size' ? () => window.lamina.boxSize()
      : what === 'rotation' ? () => window.lamina.boxQuaternion() : () => window.lamina.boxPosition();
    const before = await L(({ p }) => ({
      pos: p === 'size' ? window.lamina.boxSize() : p === 'rotation' ? window.lamina.boxQuaternion() : window.lamina.boxPosition(),
      lat: window.lamina.latencies.length, v: window.lamina.surfaceVersion }), { p: what });
    // Find a spot on the X arrow that the gizmo itself reports as hovered.
    let h = null;
    for (const f of [1.0, 0.8, 1.3, 0.6, 1.6]) {
      const p = await L((k) => window.lamina.handleOnScreen('X', k), f);
      if (!p) fail('the box has no X handle on the screen');
      await page.mouse.move(p.x, p.y);
      if ((await L(() => window.lamina.hoveredAxis())) === 'X') { h = p; break; }
    }
    if (!h) fail('no point of the X arrow hovers it');
    await page.mouse.down();
    await page.mouse.move(h.x + h.dir.x * dx / 2, h.y + h.dir.y * dx / 2, { steps: 2 });
    await page.mouse.move(h.x + h.dir.x * dx, h.y + h.dir.y * dx, { steps: 2 });
    await page.mouse.up();
    const after = await L(probe);
    // mm for a position or a size; for a rotation, the angle between the quaternions in degrees.
    const moved = what === 'rotation'
      ? 2 * Math.acos(Math.min(1, Math.abs(after.reduce((acc, v, i) => acc + v * before.pos[i], 0)))) * 180 / Math.PI
      : Math.hypot(after[0] - before.pos[0], after[1] - before.pos[1], after[2] - before.pos[2]);
    if (!(moved > 0.2)) fail(`the drag did not change the box's ${what} (by ${moved} mm)`);
    // The drag's last edit is the one with the highest edit id; wait until its surface is drawn.
    await waitFor((n) => window.lamina.edits.size === 0 && window.lamina.latencies.length > n, before.lat,
      'the surface of the edited box');
    const last = await L(() => {
      const l = window.lamina;
      const e = l.latencies.reduce((a, b) => (b.edit_id > a.edit_id ? b : a));
      return { ...e, surfaceVersion: l.surfaceVersion, surfaceRevision: l.surfaceRevision, triangles: l.surfaceTriangles };
    });
    return { moved_mm: moved, surface_version_before: before.v, ...last };
  };

  if (mode === 'check') {
    // Bad input gets a clear error back and the page stays connected.
    const errorsBefore = await L(() => window.lamina.errors.length);
    await L(() => window.lamina.sendRaw('{"type":"box","edit_id":1,"box_id":"x","bounds_mm":[5,-5,0,1,0,1],"T_image_box":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]}'));
    await L(() => window.lamina.sendRaw('this is not json'));
    await waitFor((n) => window.lamina.errors.length >= n + 2, errorsBefore, 'the errors for two bad messages', 10000);
    result.checks.bad_input_errors = await L((n) => window.lamina.errors.slice(n), errorsBefore);
    if (!result.checks.bad_input_errors.some((e) => e.startsWith('box:'))) fail(`no box error: ${result.checks.bad_input_errors}`);

    const d = await drag(60);
    result.checks.drag = d;
    if (d.surfaceVersion <= d.surface_version_before) fail('the surface was not re-rendered');
    if (d.surfaceRevision < d.revision) fail(`surface of revision ${d.surfaceRevision} drawn, edit was ${d.revision}`);
    if (!(d.triangles > 100)) fail(`surface has ${d.triangles} triangles`);
    result.checks.box_revision = d.revision;
    // Resize: the scale handles (TransformControls in scale mode), the X one dragged outwards.
    await page.click('#mode-scale');
    const sizeBefore = await L(() => window.lamina.boxSize());
    const r = await drag(50, 'size');
    const sizeAfter = await L(() => window.lamina.boxSize());
    result.checks.resize = { before: sizeBefore, after: sizeAfter, revision: r.revision, surfaceRevision: r.surfaceRevision };
    if (!(Math.abs(sizeAfter[0] - sizeBefore[0]) > 0.2)) fail(`the scale drag did not resize x (${sizeBefore} -> ${sizeAfter})`);
    if (r.surfaceRevision < r.revision) fail('the surface of the resized box was not drawn');
    result.checks.resize_revision = r.revision;
    // Rotate: the ring around the box's X axis, dragged along its tangent.
    await page.click('#mode-rotate');
    const t = await drag(60, 'rotation');
    result.checks.rotate = { degrees: t.moved_mm, revision: t.revision, surfaceRevision: t.surfaceRevision,
      quaternion: await L(() => window.lamina.boxQuaternion()) };
    if (!(t.moved_mm > 2)) fail(`the rotate drag turned the box by ${t.moved_mm} degrees only`);
    if (t.surfaceRevision < t.revision) fail('the surface of the rotated box was not drawn');
    result.checks.rotate_revision = t.revision;
    const shot = opt('screenshot');
    if (shot) {
      await page.screenshot({ path: shot });
      result.checks.screenshot = shot;
    }
    await page.click('#stop');
    await waitFor(() => window.lamina.stopAcks.length > 0, null, 'the stop acknowledgement', 10000);
    const ack = await L(() => window.lamina.stopAcks[0]);
    result.checks.stop_ack = ack;
    if (!ack.sent) fail('the console could not write the StopCommand');
    if (!(await L(() => window.lamina.connected))) fail('the page lost its connection');
  } else {
    const edits = Number(opt('edits', '30'));
    // Not counted: the first surface compiles the shaders (the baseline skips its first too).
    for (let i = 0, n = Number(opt('warmup', '1')); i < n; ++i) await drag(i % 2 === 0 ? -40 : 40);
    const samples = [];
    const parts = [];
    for (let i = 0; i < edits; ++i) {
      const d = await drag(i % 2 === 0 ? 40 : -40);
      samples.push(d.ms);
      parts.push(d);
    }
    samples.sort((a, b) => a - b);
    const q = (p) => samples[Math.min(samples.length - 1, Math.ceil(p * samples.length) - 1)];
    result.edits = edits;
    result.latency_ms = { p50: q(0.5), p99: q(0.99), min: samples[0], max: samples[samples.length - 1] };
    result.samples_ms = samples;
    // Where the time goes (p50 of each part): to the console's acknowledgement, to the mesh's
    // arrival in the page, and from arrival to the frame in which it is drawn.
    const med = (k) => { const v = parts.map((p) => p[k]).sort((a, b) => a - b); return v[Math.floor((v.length - 1) / 2)]; };
    result.render_call_p50_ms = await L(() => { const v = [...window.lamina.renderMs].sort((a, b) => a - b); return v[Math.floor((v.length - 1) / 2)]; });
    result.parts_p50_ms = { to_ack: med('to_ack_ms'), to_mesh: med('to_mesh_ms'), mesh_to_drawn: med('mesh_to_drawn_ms') };
  }
  if (consoleErrors.length) result.console_errors = consoleErrors;
  if (pageErrors.length) fail(`uncaught errors in the page: ${pageErrors.join(' | ')}`);
  result.ok = true;
} catch (e) {
  result.error = String(e.message || e);
} finally {
  await browser.close();
}
console.log(JSON.stringify(result));
process.exit(result.ok ? 0 : 1);
