// tests/mavlink/interop.js - a real MAVLink client (node-mavlink 2.3.0, not
// ours) against `anyrotor fly --scenario gcs --mavlink udp:127.0.0.1:PORT`.
// Usage: node interop.js ANYROTOR AIRFRAME SPEED PARAMS_FILE [readback]
// (readback: a second run on the same parameter file only reads MAV_ACC_RAD
// back: a stored parameter survives the restart)
// A raw dgram socket bound to 127.0.0.1:PORT (the vehicle sends there and we
// answer its sender port, as QGroundControl does). Every frame the vehicle
// sends goes through node-mavlink's splitter (CRC checked with its own
// CRC_EXTRA table; ESC_INFO, ESC_STATUS and PROTOCOL_VERSION, which its
// registry lacks, with the c_library's CRC_EXTRA 251, 10, 217) and its parser.
// Prints "  ok    ..." / "  FAIL  ..." per check and "N passed, M failed".
'use strict';
const dgram = require('dgram');
const { spawn } = require('child_process');
const { PassThrough } = require('stream');
const m = require('node-mavlink');

const [bin, airframe, speedArg, paramsFile, mode] = process.argv.slice(2);
const SPEED = Number(speedArg || 5);
const REG = Object.assign({}, m.minimal.REGISTRY, m.common.REGISTRY, m.standard.REGISTRY);
const MAGIC = Object.assign({}, m.MSG_ID_MAGIC_NUMBER, { 290: 251, 291: 10, 300: 217 });

let pass = 0, fail = 0;
function check(what, cond, info) {
  if (cond) { pass++; console.log('  ok    ' + what); }
  else { fail++; console.log('  FAIL  ' + what + (info !== undefined ? ' (' + info + ')' : '')); }
}

const sock = dgram.createSocket('udp4');
const proto = new m.MavLinkProtocolV2(255, 190);
let seq = 0, peer = null;
const got = {};             // msgid -> count
const last = {};            // msgid -> last decoded data
const waiters = [];         // {pred, resolve}
let vehicleSys = 0;

const input = new PassThrough();
const splitter = new m.MavLinkPacketSplitter({}, { magicNumbers: MAGIC });
const parser = new m.MavLinkPacketParser();
input.pipe(splitter).pipe(parser);
parser.on('data', (p) => {
  const id = p.header.msgid;
  got[id] = (got[id] || 0) + 1;
  const clazz = REG[id];
  if (!clazz) return;
  const d = p.protocol.data(p.payload, clazz);
  d._sys = p.header.sysid; d._comp = p.header.compid;
  last[id] = d;
  if (id === 0 && !vehicleSys) vehicleSys = p.header.sysid;
  for (let i = waiters.length - 1; i >= 0; i--) {
    if (waiters[i].id === id && waiters[i].pred(d)) { const w = waiters[i]; waiters.splice(i, 1); w.resolve(d); }
  }
});
sock.on('message', (buf, rinfo) => { peer = rinfo; input.write(buf); });

function send(msg) {
  if (!peer) return;
  const b = proto.serialize(msg, seq++ & 255);
  sock.send(b, peer.port, peer.address);
}
function sendRaw(b) { if (peer) sock.send(b, peer.port, peer.address); }
function waitFor(id, pred, ms) {
  return new Promise((resolve) => {
    const w = { id, pred: pred || (() => true), resolve };
    waiters.push(w);
    setTimeout(() => { const i = waiters.indexOf(w); if (i >= 0) { waiters.splice(i, 1); resolve(null); } }, ms);
  });
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
const simMs = (s) => Math.ceil((s * 1000) / SPEED) + 500; // simulated seconds -> wall ms (+ slack)

function cmdLong(command, p) {
  const c = new m.common.CommandLong();
  c.targetSystem = 1; c.targetComponent = 1; c.command = command; c.confirmation = 0;
  for (let i = 0; i < 7; i++) c['_param' + (i + 1)] = p[i] || 0;
  return c;
}
async function command(command, p, ms) {
  const w = waitFor(77, (a) => a.command === command, ms || 3000);
  send(cmdLong(command, p));
  return w;
}
const armedHb = (h) => (h.baseMode & 128) !== 0;

async function main() {
  await new Promise((r) => sock.bind(0, '127.0.0.1', r));
  const port = sock.address().port;
  const child = spawn(bin, ['fly', '--airframe', airframe, '--scenario', 'gcs', '--mavlink',
    'udp:127.0.0.1:' + port, '--speed', String(SPEED), '--duration', '600', '--params', paramsFile], { stdio: ['ignore', 'pipe', 'pipe'] });
  let out = '', err = '';
  child.stdout.on('data', (d) => { out += d; });
  child.stderr.on('data', (d) => { err += d; });
  const exited = new Promise((r) => { child.on('exit', (code) => r(code)); child.on('error', (e) => { err += e; r(-1); }); });
  // our heartbeat, as a ground station (sysid 255, MAV_TYPE_GCS)
  const hbTimer = setInterval(() => {
    const h = new m.minimal.Heartbeat();
    h.type = 6; h.autopilot = 8; h.baseMode = 0; h.customMode = 0; h.systemStatus = 4; h.mavlinkVersion = 3;
    send(h);
  }, 200);

  try {
    const hb = await waitFor(0, () => true, 5000);
    check('HEARTBEAT from the vehicle (sysid 1, compid 1)', hb && hb._sys === 1 && hb._comp === 1);
    check('HEARTBEAT: quadrotor, generic autopilot, MAVLink 3, custom mode, disarmed',
      hb && hb.type === 2 && hb.autopilot === 0 && hb.mavlinkVersion === 3 && (hb.baseMode & 1) && !armedHb(hb),
      hb && JSON.stringify([hb.type, hb.autopilot, hb.mavlinkVersion, hb.baseMode]));
    await sleep(300); // peer known, first telemetry in
    if (mode === 'readback') {
      const rb = new m.common.ParamRequestRead(); rb.targetSystem = 1; rb.targetComponent = 1;
      rb.paramId = 'MAV_ACC_RAD'; rb.paramIndex = -1;
      const wr = waitFor(22, (d) => d.paramId === 'MAV_ACC_RAD', 3000);
      send(rb);
      const v = await wr;
      check('restarted on the parameter file: MAV_ACC_RAD still 0.25', v && Math.abs(v.paramValue - 0.25) < 1e-6,
        v && v.paramValue);
      throw null;
    }

    // what QGroundControl asks first
    const av = waitFor(148, () => true, 3000);
    const a1 = await command(512, [148]);
    const ver = await av;
    check('REQUEST_MESSAGE(AUTOPILOT_VERSION): ACK accepted', a1 && a1.result === 0, a1 && a1.result);
    const caps = ver ? BigInt(ver.capabilities) : 0n;
    const need = 2n | 4n | 8n | 64n | 128n | 8192n;
    check('AUTOPILOT_VERSION: PARAM_FLOAT, MISSION_INT, COMMAND_INT, SET_ATTITUDE/POSITION_TARGET, MAVLINK2',
      ver && (caps & need) === need, ver && caps.toString());
    const pv0 = got[300] || 0;
    const a2 = await command(512, [300]);
    await sleep(300);
    check('REQUEST_MESSAGE(PROTOCOL_VERSION): accepted, frame with a valid CRC', a2 && a2.result === 0 && (got[300] || 0) > pv0);
    const a3 = await command(9999, []);
    check('unknown command: COMMAND_ACK UNSUPPORTED', a3 && a3.result === 3, a3 && a3.result);

    // parameters
    const params = new Map();
    let count = -1, countOk = true;
    const done = new Promise((resolve) => {
      const t0 = Date.now();
      const poll = setInterval(() => {
        if ((count >= 0 && params.size >= count) || Date.now() - t0 > 8000) { clearInterval(poll); resolve(); }
      }, 50);
    });
    parser.on('data', (p) => {
      if (p.header.msgid !== 22) return;
      const d = p.protocol.data(p.payload, REG[22]);
      if (count < 0) count = d.paramCount;
      if (d.paramCount !== count) countOk = false;
      params.set(d.paramIndex, d);
    });
    const prl = new m.common.ParamRequestList(); prl.targetSystem = 1; prl.targetComponent = 1;
    send(prl);
    await done;
    const idx = [...params.keys()].sort((a, b) => a - b);
    const names = new Set([...params.values()].map((d) => d.paramId));
    check('PARAM_REQUEST_LIST: every index 0..count-1 once, one count', count > 30 && countOk && idx.length === count &&
      idx[0] === 0 && idx[count - 1] === count - 1 && names.size === count, `count ${count}, got ${idx.length}`);
    check('parameter names at most 16 characters, the documented ones present',
      [...names].every((n) => n.length <= 16) && names.has('AF_MASS') && names.has('CTL_KPOS_XY') &&
      names.has('FS_LINK_TO_S') && names.has('MAV_TKOFF_ALT') && names.has('AF_R1_PX'));
    const ps = new m.common.ParamSet(); ps.targetSystem = 1; ps.targetComponent = 1;
    ps.paramId = 'MAV_ACC_RAD'; ps.paramValue = 0.25; ps.paramType = 9;
    let w = waitFor(22, (d) => d.paramId === 'MAV_ACC_RAD', 3000);
    send(ps);
    let pvv = await w;
    check('PARAM_SET answered by PARAM_VALUE with the new value', pvv && Math.abs(pvv.paramValue - 0.25) < 1e-6,
      pvv && pvv.paramValue);
    const rr = new m.common.ParamRequestRead(); rr.targetSystem = 1; rr.targetComponent = 1;
    rr.paramId = 'MAV_ACC_RAD'; rr.paramIndex = -1;
    w = waitFor(22, (d) => d.paramId === 'MAV_ACC_RAD', 3000);
    send(rr);
    pvv = await w;
    check('PARAM_REQUEST_READ reads it back', pvv && Math.abs(pvv.paramValue - 0.25) < 1e-6);
    const mass0 = [...params.values()].find((d) => d.paramId === 'AF_MASS').paramValue;
    ps.paramId = 'AF_MASS'; ps.paramValue = -3;
    w = waitFor(22, (d) => d.paramId === 'AF_MASS', 3000);
    send(ps);
    pvv = await w;
    check('PARAM_SET out of the parser\'s range: refused, PARAM_VALUE with the current value',
      pvv && pvv.paramValue === mass0, pvv && pvv.paramValue);

    // a MAVLink 1 frame and a signed MAVLink 2 frame (node-mavlink's signing) are taken
    const p1 = new m.MavLinkProtocolV1(255, 190);
    rr.paramId = 'MAV_TKOFF_ALT';
    w = waitFor(22, (d) => d.paramId === 'MAV_TKOFF_ALT', 3000);
    sendRaw(p1.serialize(rr, seq++ & 255));
    check('MAVLink 1 PARAM_REQUEST_READ answered', !!(await w));
    const ps2 = new m.MavLinkProtocolV2(255, 190, m.MavLinkProtocolV2.IFLAG_SIGNED);
    rr.paramId = 'MAV_OFFB_TO_S';
    const key = Buffer.alloc(32, 7);
    const signed = ps2.sign(ps2.serialize(rr, seq++ & 255), 1, key, Date.now());
    w = waitFor(22, (d) => d.paramId === 'MAV_OFFB_TO_S', 3000);
    sendRaw(signed);
    check('signed MAVLink 2 frame (13-byte signature) accepted, no key kept', signed[2] === 1 && !!(await w));

    // malformed and wrong-CRC frames are ignored
    const bad = Buffer.from(proto.serialize(cmdLong(400, [1]), seq++ & 255));
    bad[bad.length - 1] ^= 0x5a;
    const noAck = waitFor(77, (a) => a.command === 400, simMs(1.5));
    sendRaw(bad);
    sendRaw(Buffer.from([0xfd, 0x20, 0x00, 0x00, 0x01, 0xff, 0xbe, 0x4c, 0x00, 0x00, 0x01])); // cut short
    sendRaw(Buffer.from([0xfd, 0xfd, 0xfe, 0x00, 0x13, 0x37, 0xfd, 0x05, 0x80]));          // garbage
    const shouldBeNull = await noAck;
    const hbBad = await waitFor(0, () => true, 3000);
    check('a wrong-CRC ARM and malformed frames: ignored (no ACK, still disarmed)',
      shouldBeNull === null && hbBad && !armedHb(hbBad));

    // arm, takeoff to 2 m, a position target, land, disarm
    const arm = await command(400, [1], simMs(3));
    check('ARM: COMMAND_ACK accepted', arm && arm.result === 0, arm && arm.result);
    const hbA = await waitFor(0, armedHb, 3000);
    check('HEARTBEAT: armed', !!hbA);
    const to = await command(22, [0, 0, 0, 0, 0, 0, 2], 3000);
    check('TAKEOFF 2 m: accepted', to && to.result === 0, to && to.result);
    let lp = await waitFor(32, (p) => Math.abs(p.z + 2) < 0.15 && Math.abs(p.vz) < 0.2, simMs(12));
    check('LOCAL_POSITION_NED at 2 m (z = -2 NED)', !!lp, last[32] && last[32].z);
    const es = await waitFor(245, (e) => e.landedState === 2, simMs(2));
    check('EXTENDED_SYS_STATE: in air', !!es);
    const gp = await waitFor(33, () => true, simMs(1));
    check('GLOBAL_POSITION_INT: relative altitude 2 m around the origin', gp &&
      Math.abs(gp.relativeAlt - 2000) < 200 && Math.abs(gp.lat - 473977420) < 100, gp && [gp.lat, gp.relativeAlt]);
    const sp = new m.common.SetPositionTargetLocalNed();
    sp.targetSystem = 1; sp.targetComponent = 1; sp.coordinateFrame = 1;
    sp.typeMask = 0x0DF8; // position only (velocity, acceleration, yaw, yaw rate ignored)
    sp.x = 1.0; sp.y = -1.0; sp.z = -2.5;
    send(sp);
    lp = await waitFor(32, (p) => Math.hypot(p.x - 1, p.y + 1, p.z + 2.5) < 0.2, simMs(12));
    check('SET_POSITION_TARGET_LOCAL_NED (1, -1, -2.5): reached', !!lp,
      last[32] && [last[32].x, last[32].y, last[32].z].map((v) => v.toFixed(2)).join(','));
    await sleep(simMs(2));
    const att = last[30], aq = last[31];
    check('ATTITUDE and ATTITUDE_QUATERNION decode, level in hover', att && aq && Math.abs(att.roll) < 0.1 &&
      Math.abs(att.pitch) < 0.1 && Math.abs(aq.q1 * aq.q1 + aq.q2 * aq.q2 + aq.q3 * aq.q3 + aq.q4 * aq.q4 - 1) < 1e-3,
      att && JSON.stringify([att.roll, att.pitch, att.yaw]));
    const land = await command(21, [], 3000);
    check('LAND: accepted', land && land.result === 0, land && land.result);
    const hbD = await waitFor(0, (h) => !armedHb(h), simMs(15));
    check('landed and disarmed (HEARTBEAT)', !!hbD && last[32] && last[32].z > -0.1, last[32] && last[32].z);

    // a streamed setpoint that stops: the failsafe holds, lands, disarms
    const arm2 = await command(22, [0, 0, 0, 0, 0, 0, 1.5], simMs(3));
    check('TAKEOFF again (arms): accepted', arm2 && arm2.result === 0, arm2 && arm2.result);
    await waitFor(32, (p) => Math.abs(p.z + 1.5) < 0.15, simMs(10));
    const vt = new m.common.SetPositionTargetLocalNed();
    vt.targetSystem = 1; vt.targetComponent = 1; vt.coordinateFrame = 1;
    vt.typeMask = 0x0DC7; vt.vx = 0.5; // velocity only: a stream
    const texts = [];
    const onText = (p) => { if (p.header.msgid === 253) texts.push(p.protocol.data(p.payload, REG[253]).text); };
    parser.on('data', onText);
    for (let k = 0; k < 10; k++) { send(vt); await sleep(simMs(0.1) - 500 > 20 ? simMs(0.1) - 500 : 20); }
    const hbHold = await waitFor(0, (h) => h.systemStatus === 5, simMs(3));
    check('velocity stream stops: failsafe HOLD (HEARTBEAT system_status CRITICAL)', !!hbHold);
    const hbDown = await waitFor(0, (h) => !armedHb(h), simMs(15));
    parser.removeListener('data', onText);
    check('then LAND and disarm, each a STATUSTEXT', !!hbDown && texts.some((t) => /hold/.test(t)) &&
      texts.some((t) => /land/.test(t)) && texts.some((t) => /disarmed/.test(t)), texts.join(' | '));

    // a mission: upload, download identical, fly
    const items = [
      { command: 22, frame: 3, x: 0, y: 0, z: 1.5, p: [0, 0, 0, NaN] },                 // takeoff 1.5 m
      { command: 16, frame: 1, x: 15000, y: 5000, z: -1.5, p: [0, 0.3, 0, 0] },         // local NED (1.5, 0.5)
      { command: 16, frame: 6, x: 473977420 + 90, y: 85455940, z: 2, p: [0.5, 0.3, 0, 0] }, // ~1 m north, 2 m
      { command: 21, frame: 3, x: 0, y: 0, z: 0, p: [0, 0, 0, NaN] },                   // land here
    ];
    const mkItem = (it, s) => {
      const mi = new m.common.MissionItemInt();
      mi.targetSystem = 1; mi.targetComponent = 1; mi.seq = s; mi.frame = it.frame; mi.command = it.command;
      mi.current = 0; mi.autocontinue = 1; mi.param1 = it.p[0]; mi.param2 = it.p[1]; mi.param3 = it.p[2];
      mi.param4 = it.p[3]; mi.x = it.x; mi.y = it.y; mi.z = it.z; mi.missionType = 0;
      return mi;
    };
    const reqs = [];
    const onReq = (p) => {
      if (p.header.msgid !== 51) return;
      const r = p.protocol.data(p.payload, REG[51]);
      reqs.push(r.seq);
      if (r.seq < items.length) send(mkItem(items[r.seq], r.seq));
    };
    parser.on('data', onReq);
    const mc = new m.common.MissionCount(); mc.targetSystem = 1; mc.targetComponent = 1; mc.count = items.length;
    mc.missionType = 0;
    const macK = waitFor(47, () => true, 5000);
    send(mc);
    const mack = await macK;
    parser.removeListener('data', onReq);
    check('mission upload: MISSION_REQUEST_INT for each item, MISSION_ACK accepted',
      mack && mack.type === 0 && reqs.join(',') === '0,1,2,3', (mack && mack.type) + ' ' + reqs.join(','));
    const rl = new m.common.MissionRequestList(); rl.targetSystem = 1; rl.targetComponent = 1; rl.missionType = 0;
    const cntW = waitFor(44, () => true, 3000);
    send(rl);
    const cnt = await cntW;
    let same = cnt && cnt.count === items.length;
    for (let s = 0; same && s < items.length; s++) {
      const rq = new m.common.MissionRequestInt(); rq.targetSystem = 1; rq.targetComponent = 1; rq.seq = s; rq.missionType = 0;
      const iw = waitFor(73, (d) => d.seq === s, 3000);
      send(rq);
      const d = await iw;
      const it = items[s];
      const eqf = (a, b) => (Number.isNaN(a) && Number.isNaN(b)) || Math.fround(a) === Math.fround(b);
      same = d && d.command === it.command && d.frame === it.frame && d.x === it.x && d.y === it.y &&
        eqf(d.z, it.z) && eqf(d.param1, it.p[0]) && eqf(d.param2, it.p[1]) && eqf(d.param4, it.p[3]);
    }
    const ack = new m.common.MissionAck(); ack.targetSystem = 1; ack.targetComponent = 1; ack.type = 0; ack.missionType = 0;
    send(ack);
    check('mission download: the same items', !!same);
    const reached = [];
    const onReach = (p) => {
      if (p.header.msgid === 46) reached.push(p.protocol.data(p.payload, REG[46]).seq);
    };
    parser.on('data', onReach);
    const st = await command(300, [0, 3], simMs(3));
    check('MISSION_START (disarmed: arms and flies): accepted', st && st.result === 0, st && st.result);
    const hbM = await waitFor(0, (h) => armedHb(h) && h.customMode === 4, simMs(3));
    check('HEARTBEAT: armed, custom_mode 4 (MISSION)', !!hbM);
    const cur = await waitFor(42, (c) => c.seq >= 1, simMs(15));
    check('MISSION_CURRENT advances', !!cur);
    const hbEnd = await waitFor(0, (h) => !armedHb(h), simMs(40));
    parser.removeListener('data', onReach);
    check('mission flown: items 0, 1, 2 reached, landed and disarmed', !!hbEnd && reached.join(',') === '0,1,2',
      reached.join(','));
    const lpEnd = last[32];
    check('landed near the last waypoint (about 1 m north)', lpEnd && Math.abs(lpEnd.x - 1.0) < 0.4 &&
      Math.abs(lpEnd.y) < 0.4 && lpEnd.z > -0.1, lpEnd && [lpEnd.x, lpEnd.y, lpEnd.z].map((v) => v.toFixed(2)).join(','));

    // what we saw, all with valid CRCs
    const want = [0, 1, 22, 30, 31, 32, 33, 36, 42, 46, 47, 73, 77, 147, 148, 242, 245, 253, 290, 291, 300];
    const missing = want.filter((id) => !got[id]);
    check('messages seen: ' + want.join(' '), missing.length === 0, 'missing ' + missing.join(' '));
    check('every frame from the vehicle has a valid CRC (node-mavlink splitter)',
      splitter.invalidPackages === 0 && splitter.unknownPackagesCount === 0 && splitter.validPackages > 100,
      `${splitter.validPackages} valid, ${splitter.invalidPackages} invalid, ${splitter.unknownPackagesCount} unknown`);
    const txt = last[253];
    check('STATUSTEXT of the flight stack\'s events', txt && typeof txt.text === 'string' && txt.text.length > 0,
      txt && txt.text);
  } catch (e) {
    if (e !== null) check('no exception: ' + e.stack, false);
  }
  clearInterval(hbTimer);
  // silent now: the gcs scenario ends by itself
  const code = await Promise.race([exited, sleep(simMs(8) + 5000).then(() => 'timeout')]);
  if (code === 'timeout') child.kill('SIGKILL');
  check('the vehicle ends the run after the ground station falls silent (exit 0)', code === 0, code + ' ' + err.slice(-300));
  check('fly printed its summary', /fly .* gcs:/.test(out), out.slice(0, 200));
  if (mode !== 'readback') {
    const txt = require('fs').existsSync(paramsFile) ? require('fs').readFileSync(paramsFile, 'utf8') : '';
    check('accepted PARAM_SET stored in the parameter file', /^MAV_ACC_RAD 0\.25$/m.test(txt) && /^AF_MASS /m.test(txt));
  }
  sock.close();
  console.log(`${pass} passed, ${fail} failed`);
  process.exit(fail ? 1 : 0);
}
main();
