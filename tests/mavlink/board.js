// tests/mavlink/board.js - a real MAVLink client (node-mavlink 2.3.0, not ours)
// against the board image in QEMU, over the image's MAVLink UART (USART2 of
// netduinoplus2, QEMU's second -serial, bridged to UDP by QEMU's udp chardev).
// Usage:
//   node board.js qemu ELF            the standalone image (booted on its built-in
//                                     airframe, no IMU in QEMU): heartbeat, parameter
//                                     list, arm refused by the sensor checks
//   node board.js rc ELF              the standalone image with CRSF frames (our own
//                                     encoder, crsf.h's layout) on its RC UART (USART3,
//                                     QEMU's third -serial, also udp): its CRSF telemetry
//                                     comes back with good CRCs, the arm switch's request
//                                     is refused by the sensor checks (seen on MAVLink)
//   node board.js hitl ANYROTOR ELF   `anyrotor hitl --board netduinoplus2 --mavlink
//                                     udp:127.0.0.1:PORT`: the HITL flight streamed to
//                                     the ground station (watch-only), HITL still exits 0
// A raw dgram socket bound to 127.0.0.1:PORT; we answer the sender's port (QEMU's
// chardev binds a random one), as QGroundControl does. Every frame goes through
// node-mavlink's splitter (CRC with its CRC_EXTRA table; ESC_INFO, ESC_STATUS and
// PROTOCOL_VERSION with the c_library's 251, 10, 217) and parser.
// Prints "  ok    ..." / "  FAIL  ..." per check and "N passed, M failed".
'use strict';
const dgram = require('dgram');
const { spawn } = require('child_process');
const { PassThrough } = require('stream');
const m = require('node-mavlink');

const [mode, a1, a2] = process.argv.slice(2);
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
const got = {};
const last = {};
const texts = [];
const waiters = [];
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
  d._sys = p.header.sysid;
  last[id] = d;
  if (id === 253) texts.push(d.text);
  for (let i = waiters.length - 1; i >= 0; i--) {
    if (waiters[i].id === id && waiters[i].pred(d)) { const w = waiters[i]; waiters.splice(i, 1); w.resolve(d); }
  }
});
sock.on('message', (buf, rinfo) => { peer = rinfo; input.write(buf); });

function send(msg) {
  if (!peer) return;
  sock.send(proto.serialize(msg, seq++ & 255), peer.port, peer.address);
}
function waitFor(id, pred, ms) {
  return new Promise((resolve) => {
    const w = { id, pred: pred || (() => true), resolve };
    waiters.push(w);
    setTimeout(() => { const i = waiters.indexOf(w); if (i >= 0) { waiters.splice(i, 1); resolve(null); } }, ms);
  });
}
const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
function cmdLong(command, p) {
  const c = new m.common.CommandLong();
  c.targetSystem = 1; c.targetComponent = 1; c.command = command; c.confirmation = 0;
  for (let i = 0; i < 7; i++) c['_param' + (i + 1)] = p[i] || 0;
  return c;
}
const armedHb = (h) => (h.baseMode & 128) !== 0;

async function paramList() {
  const params = new Map();
  let count = -1, countOk = true;
  parser.on('data', (p) => {
    if (p.header.msgid !== 22) return;
    const d = p.protocol.data(p.payload, REG[22]);
    if (count < 0) count = d.paramCount;
    if (d.paramCount !== count) countOk = false;
    params.set(d.paramIndex, d);
  });
  const prl = new m.common.ParamRequestList(); prl.targetSystem = 1; prl.targetComponent = 1;
  send(prl);
  const t0 = Date.now();
  while (!(count >= 0 && params.size >= count) && Date.now() - t0 < 15000) await sleep(50);
  // QEMU's udp chardev sends a datagram per byte: on a loaded host the socket
  // can drop some, and a frame with a lost byte fails its CRC. A ground station
  // then asks for the missing indices one by one (QGroundControl does): so do we.
  const first = params.size;
  for (let round = 0; round < 3 && count > 0 && params.size < count; round++) {
    for (let i = 0; i < count; i++) {
      if (params.has(i)) continue;
      const rr = new m.common.ParamRequestRead(); rr.targetSystem = 1; rr.targetComponent = 1;
      rr.paramId = ''; rr.paramIndex = i;
      const w = waitFor(22, (d) => d.paramIndex === i, 2000);
      send(rr);
      await w;
    }
  }
  const idx = [...params.keys()].sort((a, b) => a - b);
  const names = new Set([...params.values()].map((d) => d.paramId));
  check(`PARAM_REQUEST_LIST over the UART: every index 0..count-1 once, one count (${first} of ${count} at once, ` +
    'the rest by index)', count > 30 && countOk && idx.length === count && idx[0] === 0 && idx[count - 1] === count - 1 &&
    names.size === count && first > count / 2, `count ${count}, got ${idx.length}`);
  return { names, params };
}

// CRSF by hand (firmware/rc/crsf.h's comment: TBS's layout): CRC-8 poly 0xD5 over type and payload
function crc8(b) {
  let c = 0;
  for (const x of b) { c ^= x; for (let i = 0; i < 8; i++) c = (c & 0x80) ? ((c << 1) ^ 0xD5) & 0xFF : (c << 1) & 0xFF; }
  return c;
}
function crsfChannels(us) { // 16 channels, microseconds -> 11-bit values LSB first
  const body = Buffer.alloc(23);
  body[0] = 0x16;
  let acc = 0, bits = 0, k = 1;
  for (let i = 0; i < 16; i++) {
    const v = Math.round(172 + ((us[i] - 988) * 1639) / 1024);
    acc |= v << bits; bits += 11;
    while (bits >= 8) { body[k++] = acc & 0xFF; acc >>>= 8; bits -= 8; }
  }
  return Buffer.concat([Buffer.from([0xC8, 24]), body, Buffer.from([crc8(body)])]);
}
const rcSock = dgram.createSocket('udp4');
let rcPeer = null;
const tlm = { good: 0, bad: 0, types: new Set(), modes: [] };
let rcBuf = Buffer.alloc(0);
rcSock.on('message', (b, rinfo) => {
  rcPeer = rinfo;
  rcBuf = Buffer.concat([rcBuf, b]);
  for (;;) {
    const i = rcBuf.indexOf(0xC8);
    if (i < 0) { rcBuf = Buffer.alloc(0); return; }
    if (rcBuf.length < i + 2) return;
    const len = rcBuf[i + 1];
    if (len < 2 || len > 62) { rcBuf = rcBuf.subarray(i + 1); continue; }
    if (rcBuf.length < i + 2 + len) return;
    const body = rcBuf.subarray(i + 2, i + 1 + len);
    if (crc8(body) === rcBuf[i + 1 + len]) {
      tlm.good++; tlm.types.add(body[0]);
      if (body[0] === 0x21) tlm.modes.push(body.subarray(1).toString('latin1').replace(/\0.*$/, ''));
      rcBuf = rcBuf.subarray(i + 2 + len); }
    else { tlm.bad++; rcBuf = rcBuf.subarray(i + 1); }
  }
});

async function rcExchange() {
  const t0 = Date.now();
  while (!rcPeer && Date.now() - t0 < 5000) await sleep(20);
  await sleep(1000); // a few telemetry slots (20 ms each: battery, attitude, flight mode in turn)
  check('CRSF telemetry from the image\'s RC UART, good CRCs (battery, attitude, flight mode)',
    tlm.good >= 3 && tlm.types.has(0x08) && tlm.types.has(0x1E) && tlm.types.has(0x21),
    JSON.stringify({ good: tlm.good, bad: tlm.bad, types: [...tlm.types] }));
  if (!rcPeer) return;
  const ch = new Array(16).fill(1500);
  ch[2] = 1000; // throttle low
  ch[4] = 1000; // AUX1 arm switch off
  const n0 = texts.length, m0 = tlm.modes.length;
  const sendFor = async (ms) => { const e = Date.now() + ms; while (Date.now() < e) { rcSock.send(crsfChannels(ch), rcPeer.port, rcPeer.address); await sleep(7); } };
  await sendFor(1500);
  const before = tlm.modes.slice(0, m0), after = tlm.modes.slice(-3);
  check('the receiver decodes our CRSF frames on the image: its flight-mode telemetry goes from failsafe ' +
    '("!FS!*", no signal) to the angle mode ("ANGL*", * = disarmed)',
    before.length > 0 && before.every((t) => t === '!FS!*') && after.length === 3 && after.every((t) => t === 'ANGL*'),
    JSON.stringify({ before: [...new Set(before)], after }));
  ch[4] = 2000; // the arm switch on, throttle low
  await sendFor(2500);
  const why = texts.slice(n0);
  if (process.env.BOARD_DEBUG) console.log(JSON.stringify(why));
  check('the RC receiver\'s events reach the ground station (STATUSTEXT)', why.length > 0, JSON.stringify(why));
  const hb = await waitFor(0, () => true, 3000);
  check('the arm switch does not arm it: no IMU in QEMU, the sensor checks refuse (HEARTBEAT disarmed)',
    hb && !armedHb(hb) && tlm.modes.slice(-1)[0] === 'ANGL*', tlm.modes.slice(-1)[0]);
}

async function main() {
  await new Promise((r) => sock.bind(0, '127.0.0.1', r));
  await new Promise((r) => rcSock.bind(0, '127.0.0.1', r));
  const port = sock.address().port;
  const url = 'udp:127.0.0.1:' + port;
  let child, out = '';
  if (mode === 'qemu' || mode === 'rc') {
    const rcUrl = mode === 'rc' ? 'udp:127.0.0.1:' + rcSock.address().port : 'null';
    child = spawn('timeout', ['-s', 'KILL', '90', 'qemu-system-arm', '-M', 'netduinoplus2', '-nographic', '-monitor', 'none',
      '-serial', 'null', '-serial', url, '-serial', rcUrl, '-kernel', a1], { stdio: ['ignore', 'pipe', 'pipe'], detached: true });
  } else {
    child = spawn(a1, ['hitl', '--board', 'netduinoplus2', '--elf', a2, '--airframe', 'firmware/airframes/quad_x.af',
      '--scenario', 'takeoff-land', '--duration', '8', '--seed', '7', '--timeout', '100', '--mavlink', url],
      { stdio: ['ignore', 'pipe', 'pipe'], detached: true });
  }
  child.stdout.on('data', (b) => { out += b; });
  child.stderr.on('data', (b) => { out += b; });
  const exited = new Promise((r) => child.on('exit', (code) => r(code)));
  try {
    const hb = await waitFor(0, () => true, 20000);
    check('HEARTBEAT from the image\'s UART decodes (quadrotor, generic autopilot, MAVLink 2, disarmed)',
      hb && hb.type === 2 && hb.autopilot === 0 && hb.mavlinkVersion === 3 && !armedHb(hb),
      hb && JSON.stringify([hb.type, hb.autopilot, hb.mavlinkVersion, hb.baseMode]));
    if (!hb) return;
    send(new m.minimal.Heartbeat()); // we are a ground station
    if (mode === 'rc') {
      await rcExchange();
    } else if (mode === 'qemu') {
      const { names } = await paramList();
      check('parameter names at most 16 characters, the airframe\'s and the vehicle\'s present',
        [...names].every((n) => n.length <= 16) && names.has('AF_MASS') && names.has('MAV_TKOFF_ALT'));
      const rr = new m.common.ParamRequestRead(); rr.targetSystem = 1; rr.targetComponent = 1;
      rr.paramId = 'AF_MASS'; rr.paramIndex = -1;
      const w = waitFor(22, (d) => d.paramId === 'AF_MASS', 5000);
      send(rr);
      const mass = await w;
      check('PARAM_REQUEST_READ AF_MASS: the built-in quad_x airframe\'s mass (1.0 kg)',
        mass && Math.abs(mass.paramValue - 1.0) < 1e-6, mass && mass.paramValue);
      const t0 = texts.length;
      const ack = waitFor(77, (a) => a.command === 400, 8000);
      send(cmdLong(400, [1]));
      const a = await ack;
      check('ARM refused (no IMU in QEMU): COMMAND_ACK DENIED or TEMPORARILY_REJECTED',
        a && (a.result === 2 || a.result === 1), a && a.result);
      await sleep(500);
      const why = texts.slice(t0);
      check('and a STATUSTEXT says why', why.length > 0 && why.some((t) => /arm|imu|sensor|gyro|accel/i.test(t)),
        JSON.stringify(why));
      const hb2 = await waitFor(0, () => true, 3000);
      check('HEARTBEAT: still disarmed', hb2 && !armedHb(hb2));
    } else {
      const hbA = await waitFor(0, armedHb, 30000);
      check('HITL: the scenario arms the board, the ground station sees it (HEARTBEAT armed)', !!hbA);
      const ack = waitFor(77, (a) => a.command === 400, 5000);
      send(cmdLong(400, [0]));
      const a = await ack;
      check('HITL: a DISARM from the ground station is not flown (watch-only: TEMPORARILY_REJECTED)',
        a && a.result === 1, a && a.result);
      const att = await waitFor(30, () => true, 5000);
      check('HITL: ATTITUDE streamed', !!att);
      const code = await exited;
      check('HITL with the bridge: anyrotor hitl exits 0 (ESC stream bit-identical to SITL)', code === 0,
        code + ' ' + out.split('\n').slice(-4).join(' | '));
    }
  } finally {
    try { process.kill(-child.pid, 'SIGKILL'); } catch (e) { /* gone */ } // its group: timeout and QEMU
    sock.close();
    if (process.env.BOARD_DEBUG) console.log(JSON.stringify(got), JSON.stringify(texts));
    console.log(`${pass} passed, ${fail} failed`);
    process.exit(fail ? 1 : 0); // nothing left to wait for (pending timers of unanswered waits)
  }
}
main();
