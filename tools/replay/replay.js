'use strict';
// The replay player and its drawing (docs/REPLAY.md). The page embeds one swarm_sim run: the
// trace's columns, the bus frames and the DBC's message table. Everything shown is derived
// here, once, for the interactive page and for the video (tools/swarm_replay.py renders this
// same page headless, frame by frame).
(() => {
  const $ = (id) => document.getElementById(id);

  const MODE_COLOURS = {
    standby: '#9e9e9e', formation: '#1f77b4', avoidance: '#bcbd22', reshape: '#9467bd',
    queue: '#ff7f0e', turn_back: '#2ca02c', sense_avoid: '#17becf', failsafe: '#d62728',
  };
  const PHASE_COLOURS = {
    formation: '#d6e6f5', reshape: '#e4dbef', queue: '#ffe3c6', turn_back: '#d5eed5',
  };
  const SEVERITY_COLOURS = { info: '#546e7a', notice: '#1565c0', warn: '#ef6c00', fault: '#c62828' };
  const LINK_DASH = { v: [], temporary: [7, 4], turnback: [2, 3] };
  const LINK_TEXT = {
    v: 'V leader', temporary: 'temporary leader', turnback: 'turn-back to the leader',
  };
  // A leader message older than this no longer holds: 5 periods of the 100 ms ReshapeCommand
  // and GapReport.
  const STALE_S = 0.5;
  const EVENT_SHOW_S = 4;      // how long an instant event stays marked on the drawing
  const BURST_GAP_S = 1;       // rejections closer than this are one event
  const FRAMES_SHOWN = 8;      // "last frames it sent"
  const FOLLOW_WINDOW_S = 2;   // the follow camera keeps every agent of +-2 s in view
  const MIN_SPAN_M = 40;

  const R = { ready: false };  // the run, once loaded
  const P = {                  // the player
    k: 0, playing: false, speed: 10, simT: 0, lastWall: 0, view: 'follow', labels: true,
    trails: true, trailS: 8, selected: null, hover: null, render: null, drawnK: -1,
  };
  let drawn = null;            // what the last draw() put on the canvas (state() returns it)

  // ---------------------------------------------------------------------------------------
  // Loading

  async function inflate(b64, size) {
    if (typeof DecompressionStream === 'undefined') {
      throw new Error('this browser has no DecompressionStream (Chrome 80+, Firefox 113+, ' +
        'Safari 16.4+ have it)');
    }
    const bin = atob(b64);
    const u8 = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) u8[i] = bin.charCodeAt(i);
    const reader = new Blob([u8]).stream().pipeThrough(new DecompressionStream('deflate')).getReader();
    const out = new Uint8Array(size);
    let n = 0;
    for (;;) {
      const { done, value } = await reader.read();
      if (done) break;
      if (n + value.length > size) throw new Error('page data longer than its header says');
      out.set(value, n);
      n += value.length;
    }
    if (n !== size) throw new Error(`page data is ${n} bytes, its header says ${size}`);
    return out;
  }

  const TYPES = {
    u8: Uint8Array, i8: Int8Array, u16: Uint16Array, i16: Int16Array, u32: Uint32Array,
    i32: Int32Array,
  };

  function column(buf, spec) {
    const Ctor = TYPES[spec.type];
    let a;
    if (spec.sparse) {   // the nonzero entries only
      a = new Ctor(spec.n);
      const at = column(buf, spec.sparse.idx), val = column(buf, spec.sparse.val);
      for (let i = 0; i < at.length; i++) a[at[i]] = val[i];
    } else {
      const size = Ctor.BYTES_PER_ELEMENT, n = spec.n;
      const src = buf.subarray(spec.off, spec.off + n * size);
      const bytes = new Uint8Array(n * size);
      if (spec.shuffle) {
        for (let j = 0; j < size; j++) {
          const plane = j * n;
          for (let i = 0; i < n; i++) bytes[i * size + j] = src[plane + i];
        }
      } else {
        bytes.set(src);
      }
      a = new Ctor(bytes.buffer);
    }
    if (spec.delta) for (let i = 1; i < a.length; i++) a[i] += a[i - 1];
    return a;
  }

  function valueTable(message, signal) {
    const m = R.messages.find((x) => x.name === message);
    const s = m && m.signals.find((x) => x.name === signal);
    return (s && s.values) || {};
  }

  async function load() {
    const head = JSON.parse($('replay-data').textContent);
    if (head.format !== 1) throw new Error(`page data format ${head.format}, expected 1`);
    const buf = await inflate(head.blob, head.raw_bytes);
    Object.assign(R, {
      head, T: head.T, N: head.N, agents: head.agents, messages: head.messages,
      stepMs: head.run.step_ms, obstacles: head.obstacles, route: head.route,
    });
    const col = {};
    for (const [name, spec] of Object.entries(head.arrays)) col[name] = column(buf, spec);
    R.col = col;
    R.tick = col.tick;
    R.tms = col.tms;
    R.colOf = new Int16Array(128).fill(-1);
    R.agents.forEach((id, j) => { R.colOf[id] = j; });
    R.modeNames = valueTable('AgentMotion', 'Mode');
    R.roleNames = valueTable('AgentMotion', 'Role');
    R.phaseNames = valueTable('ReshapeCommand', 'Phase');
    R.caseNames = valueTable('ReshapeCommand', 'Case');
    R.mergeNames = valueTable('ReshapeCommand', 'Merge');
    R.msgByBase = new Map(R.messages.map((m) => [m.id, m]));
    loadFrames(head, col);
    leaderMessages();
    deriveEvents();
    followBoxes();
    R.modesSeen = new Set();
    if (col.mode) for (let i = 0; i < col.mode.length; i++) R.modesSeen.add(col.mode[i]);
    R.ready = true;
  }

  function loadFrames(head, col) {
    const n = head.frames;
    const F = { n };
    R.F = F;
    if (!n) return;
    F.t = new Float64Array(n);   // microseconds
    let t = 0;
    for (let i = 0; i < n; i++) { t += col.f_dt[i]; F.t[i] = t; }
    F.id = col.f_id;
    F.flags = col.f_flags;
    F.d = [0, 1, 2, 3, 4, 5, 6, 7].map((j) => col[`f_d${j}`]);
    // Frames by sender (the node ID in the identifier), in time order: a CSR index.
    const count = new Int32Array(129);
    for (let i = 0; i < n; i++) count[(F.id[i] & 0x7f) + 1]++;
    for (let s = 0; s < 128; s++) count[s + 1] += count[s];
    F.bySenderStart = count.slice();
    F.bySender = new Int32Array(n);
    const fill = count.slice();
    for (let i = 0; i < n; i++) F.bySender[fill[F.id[i] & 0x7f]++] = i;
  }

  function messageOf(i) {
    const F = R.F;
    if (!(F.flags[i] & 0x80)) return null;   // the swarm uses 29-bit identifiers only
    return R.msgByBase.get((F.id[i] & ~0x7f) >>> 0) || null;
  }

  // Signals of frame i through the DBC's table (little-endian, as every swarm message is).
  // No CRC or counter check: swarm_decode does that.
  function decodeFrame(i) {
    const F = R.F;
    const msg = messageOf(i);
    if (!msg) return null;
    let bits = 0n;
    for (let j = 7; j >= 0; j--) bits = (bits << 8n) | BigInt(F.d[j][i]);
    const sig = {};
    for (const s of msg.signals) {
      let raw = (bits >> BigInt(s.start)) & ((1n << BigInt(s.len)) - 1n);
      if (s.signed && ((raw >> BigInt(s.len - 1)) & 1n)) raw -= 1n << BigInt(s.len);
      const r = Number(raw);
      sig[s.name] = {
        raw: r, value: r * s.scale + s.offset, unit: s.unit,
        label: s.values ? s.values[String(r)] : undefined,
      };
    }
    return { msg, sig };
  }

  // The leader's ReshapeCommand (phase, case, merge, heading) and GapReport (centre, width).
  function leaderMessages() {
    const F = R.F;
    const rs = { t: [], phase: [], kase: [], merge: [], epoch: [], heading: [], sender: [] };
    const gap = { t: [], cx: [], cy: [], w: [], sender: [] };
    for (let i = 0; i < F.n; i++) {
      const m = messageOf(i);
      if (!m || (m.name !== 'ReshapeCommand' && m.name !== 'GapReport')) continue;
      const d = decodeFrame(i).sig;
      if (m.name === 'ReshapeCommand') {
        rs.t.push(F.t[i]); rs.phase.push(d.Phase.raw); rs.kase.push(d.Case.raw);
        rs.merge.push(d.Merge.raw); rs.epoch.push(d.Epoch.raw); rs.heading.push(d.Heading.value);
        rs.sender.push(F.id[i] & 0x7f);
      } else {
        gap.t.push(F.t[i]); gap.cx.push(d.CentreX.value); gap.cy.push(d.CentreY.value);
        gap.w.push(d.Width.value); gap.sender.push(F.id[i] & 0x7f);
      }
    }
    R.rs = rs;
    R.gap = gap;
  }

  // ---------------------------------------------------------------------------------------
  // Time and lookups

  const idx = (j, k) => j * R.T + k;
  const tOf = (k) => R.tms[k] / 1000;
  // Frames sent during tick k have timestamps before the next tick starts.
  const cutoffUs = (k) => (R.tms[k] + R.stepMs) * 1000;

  function lastBelow(arr, v) {  // last index with arr[i] < v, or -1
    let lo = 0, hi = arr.length;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (arr[mid] < v) lo = mid + 1; else hi = mid; }
    return lo - 1;
  }

  function indexAtTime(tS) {    // last tick index whose time is <= tS
    const ms = Math.round(tS * 1000 * 1000) / 1000;
    let lo = 0, hi = R.T;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (R.tms[mid] <= ms) lo = mid + 1; else hi = mid; }
    return Math.max(0, lo - 1);
  }

  function indexOfTick(tick) {  // first tick index >= tick
    let lo = 0, hi = R.T;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (R.tick[mid] < tick) lo = mid + 1; else hi = mid; }
    return Math.min(lo, R.T - 1);
  }

  const present = (j, k) => !R.col.present || R.col.present[idx(j, k)] === 1;
  const modeName = (v) => R.modeNames[String(v)] || `mode ${v}`;
  const roleName = (v) => R.roleNames[String(v)] || `role ${v}`;

  function vLeaderSlot(slot) {  // the slot a V slot follows: 2, 3 -> 1; k -> k - 2
    if (slot <= 1) return 0;
    return slot <= 3 ? 1 : slot - 2;
  }

  function leaderAgent(k) {     // the agent whose role is "leader" at tick k, or 0
    const role = R.col.role;
    if (!role) return R.agents[0];
    for (let j = 0; j < R.N; j++) if (role[idx(j, k)] === 1 && present(j, k)) return R.agents[j];
    return 0;
  }

  // Who each agent follows at tick k and how: the agent holding the V slot ahead of its own
  // slot is its V leader (solid). Following the swarm leader otherwise is Turn-Back: the
  // follower flies to its new slot relative to the leader (dotted; its mode may show
  // avoidance meanwhile). Anyone else is a temporary leader in the queue (dashed).
  function linksAt(k) {
    const col = R.col;
    const holder = new Int16Array(128);
    if (col.slot) {
      for (let j = 0; j < R.N; j++) {
        const s = col.slot[idx(j, k)];
        if (s > 0 && present(j, k)) holder[s] = R.agents[j];
      }
    }
    const links = [];
    for (let j = 0; j < R.N; j++) {
      if (!present(j, k)) continue;
      const b = col.leader[idx(j, k)];
      if (b === 0 || R.colOf[b] < 0 || !present(R.colOf[b], k)) continue;
      let style = 'temporary';
      const slot = col.slot ? col.slot[idx(j, k)] : 0;
      const vl = vLeaderSlot(slot);
      if (vl > 0 && holder[vl] === b) style = 'v';
      else if (col.role && col.role[idx(R.colOf[b], k)] === 1) style = 'turnback';
      links.push({ from: R.agents[j], to: b, style });
    }
    return links;
  }

  function phaseAt(k) {
    if (R.head.run.algorithm === 'sense_avoid') return { name: 'none (sense & avoid)', fresh: false };
    if (!R.F.n) {
      const l = leaderAgent(k);
      const m = l && R.col.mode ? modeName(R.col.mode[idx(R.colOf[l], k)]) : '?';
      return { name: `${m} (leader's mode; no frames)`, fresh: false };
    }
    const cut = cutoffUs(k);
    const i = lastBelow(R.rs.t, cut);
    if (i < 0 || cut - R.rs.t[i] > STALE_S * 1e6) return { name: 'formation', fresh: false };
    const name = R.phaseNames[String(R.rs.phase[i])] || `phase ${R.rs.phase[i]}`;
    return {
      name, fresh: true, i, kase: R.caseNames[String(R.rs.kase[i])],
      merge: R.mergeNames[String(R.rs.merge[i])], epoch: R.rs.epoch[i], heading: R.rs.heading[i],
    };
  }

  function gapAt(k) {
    if (!R.F.n) return null;
    const cut = cutoffUs(k);
    const i = lastBelow(R.gap.t, cut);
    if (i < 0 || cut - R.gap.t[i] > STALE_S * 1e6) return null;
    const ph = phaseAt(k);
    let heading = ph.fresh ? ph.heading : null;
    if (heading === null) {
      const j = R.colOf[R.gap.sender[i]];
      heading = j >= 0 && R.col.hd ? R.col.hd[idx(j, k)] / 10 : 0;
    }
    return { cx: R.gap.cx[i], cy: R.gap.cy[i], w: R.gap.w[i], heading, sender: R.gap.sender[i] };
  }

  // ---------------------------------------------------------------------------------------
  // Events: derived from the trace and the frames here, external ones from the page's data.

  function deriveEvents() {
    const ev = [];
    const add = (k, kind, severity, agents, text, durS) => ev.push({
      k, t: tOf(k), kind, severity, agents, text, durS: durS === undefined ? null : durS,
      source: 'derived',
    });
    const col = R.col;
    // Phase changes announced by the leader.
    if (R.F.n && R.head.run.algorithm !== 'sense_avoid') {
      let cur = 'formation', last = -Infinity, curCase = -1;
      for (let i = 0; i < R.rs.t.length; i++) {
        const t = R.rs.t[i];
        if (t - last > STALE_S * 1e6 && cur !== 'formation' && last > -Infinity) {
          cur = 'formation';
          add(indexAtTime((last + STALE_S * 1e6) / 1e6), 'phase', 'notice', [],
            'phase formation (no ReshapeCommand for 0.5 s)');
        }
        const name = R.phaseNames[String(R.rs.phase[i])] || `phase ${R.rs.phase[i]}`;
        const kase = R.caseNames[String(R.rs.kase[i])] || `case ${R.rs.kase[i]}`;
        const merge = (R.mergeNames[String(R.rs.merge[i])] || `${R.rs.merge[i]}`).replace(/_/g, ' ');
        if (name !== cur) {
          cur = name;
          curCase = R.rs.kase[i];
          let text = `phase ${name}`;
          if (name === 'reshape') text += ` (case ${kase}, ${merge}, epoch ${R.rs.epoch[i]})`;
          add(indexAtTime(t / 1e6), 'phase', 'notice', [], text);
        } else if (name === 'reshape' && R.rs.kase[i] !== curCase) {
          curCase = R.rs.kase[i];
          add(indexAtTime(t / 1e6), 'phase', 'info', [], `reshape case ${kase}, ${merge}`);
        }
        last = t;
      }
      const end = cutoffUs(R.T - 1);
      if (cur !== 'formation' && end - last > STALE_S * 1e6) {
        add(indexAtTime((last + STALE_S * 1e6) / 1e6), 'phase', 'notice', [],
          'phase formation (no ReshapeCommand for 0.5 s)');
      }
    }
    // Leader changes (the agent with role "leader"), failsafe, rejected and refused frames.
    if (col.role) {
      let prev = leaderAgent(0);
      for (let k = 1; k < R.T; k++) {
        const l = leaderAgent(k);
        if (l !== prev) {
          add(k, 'leader', 'warn', l ? [l] : [],
            l ? `UAV ${l} is the leader` + (prev ? ` (was UAV ${prev})` : '') : 'no leader');
          prev = l;
        }
      }
    }
    for (let j = 0; j < R.N; j++) {
      const id = R.agents[j];
      if (col.mode) {
        let was = false;
        for (let k = 0; k < R.T; k++) {
          const fs = modeName(col.mode[idx(j, k)]) === 'failsafe';
          if (fs !== was) {
            add(k, 'failsafe', fs ? 'fault' : 'notice', [id],
              fs ? `UAV ${id} in failsafe` : `UAV ${id} out of failsafe`);
            was = fs;
          }
        }
      }
      for (const [name, what] of [['rej', 'rejected'], ['ref', 'could not send']]) {
        const c = col[name];
        if (!c) continue;
        let start = -1, lastK = -1, total = 0;
        const flush = () => {
          if (start >= 0) {
            add(start, name === 'rej' ? 'rejected' : 'tx_refused', 'warn', [id],
              `UAV ${id} ${what} ${total} frame${total === 1 ? '' : 's'}`,
              Math.max(tOf(lastK) - tOf(start), 0) + EVENT_SHOW_S);
          }
        };
        for (let k = 1; k < R.T; k++) {
          const d = c[idx(j, k)] - c[idx(j, k - 1)];
          if (d <= 0) continue;
          if (start >= 0 && tOf(k) - tOf(lastK) > BURST_GAP_S) { flush(); start = -1; total = 0; }
          if (start < 0) start = k;
          lastK = k;
          total += d;
        }
        flush();
      }
    }
    // External events: metrics.json, events.json, --events, mission and safety instants.
    for (const e of R.head.events) {
      const k = e.tick !== undefined ? indexOfTick(e.tick) : indexAtTime(e.t_s);
      ev.push({
        k, t: e.tick !== undefined ? tOf(k) : e.t_s, kind: e.kind, severity: e.severity,
        agents: e.agents, text: e.text,
        durS: e.duration_s === undefined ? null : e.duration_s, source: e.source,
      });
    }
    ev.sort((a, b) => a.k - b.k || a.t - b.t);
    for (const e of ev) {
      const end = e.t + (e.durS === null ? EVENT_SHOW_S : Math.max(e.durS, 0.5));
      e.until = indexAtTime(end);
    }
    R.events = ev;
  }

  // ---------------------------------------------------------------------------------------
  // The camera

  function slidingExtreme(arr, w, better) {
    const n = arr.length, out = new Float64Array(n), dq = new Int32Array(n);
    let head = 0, tail = 0, next = 0;
    for (let k = 0; k < n; k++) {
      const hi = Math.min(n - 1, k + w);
      for (; next <= hi; next++) {
        while (tail > head && !better(arr[dq[tail - 1]], arr[next])) tail--;
        dq[tail++] = next;
      }
      while (dq[head] < k - w) head++;
      out[k] = arr[dq[head]];
    }
    return out;
  }

  function followBoxes() {
    const T = R.T, x = R.col.x, y = R.col.y;
    const x0 = new Float64Array(T).fill(Infinity), x1 = new Float64Array(T).fill(-Infinity);
    const y0 = new Float64Array(T).fill(Infinity), y1 = new Float64Array(T).fill(-Infinity);
    let gx0 = Infinity, gx1 = -Infinity, gy0 = Infinity, gy1 = -Infinity;
    for (let j = 0; j < R.N; j++) {
      for (let k = 0; k < T; k++) {
        if (!present(j, k)) continue;
        const px = x[idx(j, k)] / 1000, py = y[idx(j, k)] / 1000;
        if (px < x0[k]) x0[k] = px;
        if (px > x1[k]) x1[k] = px;
        if (py < y0[k]) y0[k] = py;
        if (py > y1[k]) y1[k] = py;
      }
    }
    for (let k = 0; k < T; k++) {
      if (x0[k] === Infinity) {   // nobody in the trace at this tick: keep the last box
        x0[k] = k ? x0[k - 1] : 0; x1[k] = k ? x1[k - 1] : 0;
        y0[k] = k ? y0[k - 1] : 0; y1[k] = k ? y1[k - 1] : 0;
      }
      gx0 = Math.min(gx0, x0[k]); gx1 = Math.max(gx1, x1[k]);
      gy0 = Math.min(gy0, y0[k]); gy1 = Math.max(gy1, y1[k]);
    }
    for (const o of R.obstacles) {
      for (const [px, py] of o.pts) {
        gx0 = Math.min(gx0, px); gx1 = Math.max(gx1, px);
        gy0 = Math.min(gy0, py); gy1 = Math.max(gy1, py);
      }
    }
    const w = Math.max(1, Math.round(FOLLOW_WINDOW_S * 1000 / R.stepMs));
    R.box = {
      x0: slidingExtreme(x0, w, (a, b) => a < b), x1: slidingExtreme(x1, w, (a, b) => a > b),
      y0: slidingExtreme(y0, w, (a, b) => a < b), y1: slidingExtreme(y1, w, (a, b) => a > b),
    };
    R.fitBox = { x0: gx0, x1: gx1, y0: gy0, y1: gy1 };
  }

  function viewFor(k, W, H, f) {
    const b = P.view === 'fit' ? R.fitBox :
      { x0: R.box.x0[k], x1: R.box.x1[k], y0: R.box.y0[k], y1: R.box.y1[k] };
    const top = 52 * f, bottom = 30 * f, side = 12 * f;
    let w = Math.max(b.x1 - b.x0, MIN_SPAN_M), h = Math.max(b.y1 - b.y0, MIN_SPAN_M);
    w = w * 1.08 + 12; h = h * 1.08 + 12;
    const s = Math.min((W - 2 * side) / w, (H - top - bottom) / h);
    const cx = (b.x0 + b.x1) / 2, cy = (b.y0 + b.y1) / 2;
    return { s, ox: W / 2 - cx * s, oy: top + (H - top - bottom) / 2 + cy * s, W, H, f };
  }

  // ---------------------------------------------------------------------------------------
  // Drawing: one function for the page and the video.

  function niceStep(target) {
    const p = Math.pow(10, Math.floor(Math.log10(target)));
    for (const m of [1, 2, 5, 10]) if (m * p >= target) return m * p;
    return 10 * p;
  }

  function draw(k) {
    const cv = $('view');
    const ctx = cv.getContext('2d');
    const W = cv.width, H = cv.height;
    const f = P.render ? H / 720 : (window.devicePixelRatio || 1);
    const v = viewFor(k, W, H, f);
    const X = (x) => v.ox + x * v.s, Y = (y) => v.oy - y * v.s;
    const col = R.col;
    const rec = {
      index: k, tick: R.tick[k], t_s: tOf(k), view: { s: v.s, ox: v.ox, oy: v.oy, width: W, height: H, mode: P.view },
      agents: [], links: [], gap: null, phase: null, caption: [], events: [],
    };
    ctx.save();
    ctx.setLineDash([]);
    ctx.fillStyle = '#ffffff';
    ctx.fillRect(0, 0, W, H);

    // grid, labelled in metres
    const step = niceStep(90 * f / v.s);
    ctx.strokeStyle = '#ececec';
    ctx.lineWidth = 1;
    ctx.fillStyle = '#9e9e9e';
    ctx.font = `${10 * f}px "DejaVu Sans", sans-serif`;
    const wx0 = -v.ox / v.s, wx1 = (W - v.ox) / v.s, wy0 = (v.oy - H) / v.s, wy1 = v.oy / v.s;
    ctx.beginPath();
    for (let gx = Math.ceil(wx0 / step) * step; gx <= wx1; gx += step) { ctx.moveTo(X(gx), 0); ctx.lineTo(X(gx), H); }
    for (let gy = Math.ceil(wy0 / step) * step; gy <= wy1; gy += step) { ctx.moveTo(0, Y(gy)); ctx.lineTo(W, Y(gy)); }
    ctx.stroke();
    ctx.textBaseline = 'bottom';
    for (let gx = Math.ceil(wx0 / step) * step; gx <= wx1; gx += step) ctx.fillText(`${+gx.toFixed(3)}`, X(gx) + 2, H - 26 * f);
    for (let gy = Math.ceil(wy0 / step) * step; gy <= wy1; gy += step) ctx.fillText(`${+gy.toFixed(3)}`, 2, Y(gy) - 1);

    // obstacles, route
    for (const o of R.obstacles) {
      ctx.beginPath();
      o.pts.forEach(([x, y], i) => (i ? ctx.lineTo(X(x), Y(y)) : ctx.moveTo(X(x), Y(y))));
      ctx.closePath();
      ctx.fillStyle = '#9a9a9a';
      ctx.fill();
      ctx.strokeStyle = '#555';
      ctx.lineWidth = 1.5 * f;
      ctx.stroke();
    }
    ctx.fillStyle = '#000';
    for (const [x, y] of R.route) star(ctx, X(x), Y(y), 7 * f);

    const r = Math.max(4 * f, Math.min(10 * f, 1.0 * v.s));
    const pos = (j) => [X(col.x[idx(j, k)] / 1000), Y(col.y[idx(j, k)] / 1000)];

    // trails: the last few seconds of each agent's path
    if (P.trails) {
      const span = Math.round(P.trailS * 1000 / R.stepMs), every = Math.max(1, Math.round(200 / R.stepMs));
      ctx.lineWidth = 1.2 * f;
      ctx.globalAlpha = 0.35;
      for (let j = 0; j < R.N; j++) {
        if (!present(j, k)) continue;
        ctx.strokeStyle = col.mode ? (MODE_COLOURS[modeName(col.mode[idx(j, k)])] || '#444') : '#444';
        ctx.beginPath();
        let first = true;
        for (let q = Math.max(0, k - span); q <= k; q += every) {
          if (!present(j, q)) { first = true; continue; }
          const px = X(col.x[idx(j, q)] / 1000), py = Y(col.y[idx(j, q)] / 1000);
          if (first) ctx.moveTo(px, py); else ctx.lineTo(px, py);
          first = false;
        }
        const [px, py] = pos(j);
        ctx.lineTo(px, py);
        ctx.stroke();
      }
      ctx.globalAlpha = 1;
    }

    // the leader's detected gap: a segment across the passage, its width long
    const gap = gapAt(k);
    if (gap) {
      const a = (gap.heading + 90) * Math.PI / 180;
      const dx = Math.cos(a) * gap.w / 2, dy = Math.sin(a) * gap.w / 2;
      const x1 = X(gap.cx - dx), y1 = Y(gap.cy - dy), x2 = X(gap.cx + dx), y2 = Y(gap.cy + dy);
      ctx.strokeStyle = '#e6007e';
      ctx.lineWidth = 3 * f;
      ctx.beginPath(); ctx.moveTo(x1, y1); ctx.lineTo(x2, y2); ctx.stroke();
      const ux = (x2 - x1) / Math.hypot(x2 - x1, y2 - y1 || 1e-9), uy = (y2 - y1) / Math.hypot(x2 - x1, y2 - y1 || 1e-9);
      ctx.lineWidth = 2 * f;
      ctx.beginPath();
      for (const [ex, ey] of [[x1, y1], [x2, y2]]) {   // end caps
        ctx.moveTo(ex - uy * 6 * f, ey + ux * 6 * f);
        ctx.lineTo(ex + uy * 6 * f, ey - ux * 6 * f);
      }
      ctx.stroke();
      ctx.fillStyle = '#e6007e';
      ctx.font = `bold ${11 * f}px "DejaVu Sans", sans-serif`;
      ctx.textBaseline = 'bottom';
      const [tx, ty] = y1 < y2 ? [x1, y1] : [x2, y2];   // above the upper end
      ctx.fillText(`gap ${gap.w.toFixed(2)} m`, tx + 6 * f, ty - 4 * f);
      rec.gap = { ...gap, px1: x1, py1: y1, px2: x2, py2: y2 };
    }

    // links: each agent to the agent it follows, the arrow at the followed end
    for (const l of linksAt(k)) {
      const [ax, ay] = pos(R.colOf[l.from]);
      const [bx, by] = pos(R.colOf[l.to]);
      const d = Math.hypot(bx - ax, by - ay);
      if (d < 1e-6) continue;
      const ux = (bx - ax) / d, uy = (by - ay) / d;
      const ex = bx - ux * (r + 2 * f), ey = by - uy * (r + 2 * f);
      ctx.strokeStyle = '#37474f';
      ctx.lineWidth = 1.6 * f;
      ctx.setLineDash(LINK_DASH[l.style].map((q) => q * f));
      ctx.beginPath(); ctx.moveTo(ax, ay); ctx.lineTo(ex, ey); ctx.stroke();
      const dash = ctx.getLineDash();
      ctx.setLineDash([]);
      ctx.fillStyle = '#37474f';
      ctx.beginPath();
      ctx.moveTo(ex, ey);
      ctx.lineTo(ex - ux * 7 * f - uy * 3.5 * f, ey - uy * 7 * f + ux * 3.5 * f);
      ctx.lineTo(ex - ux * 7 * f + uy * 3.5 * f, ey - uy * 7 * f - ux * 3.5 * f);
      ctx.closePath(); ctx.fill();
      rec.links.push({ ...l, px1: ax, py1: ay, px2: bx, py2: by, dash });
    }

    // events active now: rings around the agents they name
    const active = R.events.filter((e) => e.k <= k && k <= e.until);
    for (const e of active) {
      for (const a of e.agents) {
        const j = R.colOf[a];
        if (j < 0 || !present(j, k)) continue;
        const [px, py] = pos(j);
        ctx.strokeStyle = SEVERITY_COLOURS[e.severity] || '#000';
        ctx.lineWidth = 3 * f;
        ctx.beginPath(); ctx.arc(px, py, r + 6 * f, 0, 2 * Math.PI); ctx.stroke();
      }
    }
    for (const id of [P.selected, P.hover]) {
      const j = id ? R.colOf[id] : -1;
      if (j < 0 || !present(j, k)) continue;
      const [px, py] = pos(j);
      ctx.strokeStyle = '#000';
      ctx.lineWidth = 1.5 * f;
      ctx.setLineDash([3 * f, 2 * f]);
      ctx.beginPath(); ctx.arc(px, py, r + 10 * f, 0, 2 * Math.PI); ctx.stroke();
      ctx.setLineDash([]);
    }

    // IDs, under the agents so that a disc is never covered
    if (P.labels) {
      ctx.font = `bold ${11 * f}px "DejaVu Sans", sans-serif`;
      ctx.textBaseline = 'bottom';
      ctx.lineWidth = 3 * f;
      ctx.strokeStyle = 'rgba(255,255,255,0.85)';
      ctx.fillStyle = '#111';
      for (let j = 0; j < R.N; j++) {
        if (!present(j, k)) continue;
        const [px, py] = pos(j);
        ctx.strokeText(String(R.agents[j]), px + r + 1, py - r + 2 * f);
        ctx.fillText(String(R.agents[j]), px + r + 1, py - r + 2 * f);
      }
    }

    // agents: a disc in the colour of its mode, a notch for the heading, the leader ringed
    for (let j = 0; j < R.N; j++) {
      if (!present(j, k)) continue;
      const i = idx(j, k);
      const [px, py] = pos(j);
      const mode = col.mode ? modeName(col.mode[i]) : 'formation';
      const fill = MODE_COLOURS[mode] || '#000000';
      const role = col.role ? col.role[i] : 0;
      ctx.fillStyle = fill;
      ctx.beginPath(); ctx.arc(px, py, r, 0, 2 * Math.PI); ctx.fill();
      if (role === 1 || role === 2) {
        ctx.strokeStyle = '#000';
        ctx.lineWidth = (role === 1 ? 2.5 : 1.5) * f;
        ctx.setLineDash(role === 2 ? [3 * f, 2 * f] : []);
        ctx.beginPath(); ctx.arc(px, py, r + 1.5 * f, 0, 2 * Math.PI); ctx.stroke();
        ctx.setLineDash([]);
      }
      if (col.hd) {
        const a = col.hd[i] / 10 * Math.PI / 180;
        ctx.strokeStyle = '#fff';
        ctx.lineWidth = 1.5 * f;
        ctx.beginPath();
        ctx.moveTo(px + Math.cos(a) * r * 0.45, py - Math.sin(a) * r * 0.45);
        ctx.lineTo(px + Math.cos(a) * r, py - Math.sin(a) * r);
        ctx.stroke();
      }
      if (mode === 'failsafe') {
        ctx.strokeStyle = '#b71c1c';
        ctx.lineWidth = 2.5 * f;
        ctx.beginPath();
        for (const [sx, sy] of [[1, 1], [1, -1], [-1, 1], [-1, -1]]) {
          ctx.moveTo(px + sx * r * 0.9, py + sy * r * 0.9);
          ctx.lineTo(px + sx * r * 1.7, py + sy * r * 1.7);
        }
        ctx.stroke();
      }
      rec.agents.push({ id: R.agents[j], px, py, r, fill, mode, role });
    }

    // caption: title; time, tick, phase (and the speed-up in a video)
    const ph = phaseAt(k);
    rec.phase = ph.name;
    let phaseText = `phase ${ph.name}`;
    if (ph.fresh && ph.name === 'reshape') phaseText += ` · case ${ph.kase} · ${String(ph.merge).replace(/_/g, ' ')}`;
    const lines = [
      R.head.title,
      `t = ${tOf(k).toFixed(2)} s   tick ${R.tick[k]}   ${phaseText}` +
        (P.render && P.render.speed ? `   ${P.render.speed}× speed` : ''),
    ];
    rec.caption = lines;
    ctx.font = `bold ${13 * f}px "DejaVu Sans", sans-serif`;
    const cw = Math.max(...lines.map((s) => ctx.measureText(s).width)) + 16 * f;
    ctx.fillStyle = 'rgba(255,255,255,0.88)';
    ctx.fillRect(6 * f, 6 * f, cw, 40 * f);
    ctx.fillStyle = '#111';
    ctx.textBaseline = 'top';
    ctx.fillText(lines[0], 14 * f, 9 * f);
    ctx.font = `${13 * f}px "DejaVu Sans", sans-serif`;
    ctx.fillText(lines[1], 14 * f, 27 * f);

    // events banner, top right: the latest active ones
    const shown = active.slice(-6);
    ctx.font = `${12 * f}px "DejaVu Sans", sans-serif`;
    ctx.textBaseline = 'top';
    shown.forEach((e, n) => {
      const s = `${e.t.toFixed(1)} s  ${e.text}`;
      const w = ctx.measureText(s).width;
      ctx.fillStyle = 'rgba(255,255,255,0.88)';
      ctx.fillRect(W - w - 20 * f, 6 * f + n * 17 * f, w + 14 * f, 16 * f);
      ctx.fillStyle = SEVERITY_COLOURS[e.severity] || '#000';
      ctx.fillRect(W - w - 20 * f, 6 * f + n * 17 * f, 4 * f, 16 * f);
      ctx.fillText(s, W - w - 12 * f, 8 * f + n * 17 * f);
    });
    rec.events = active.map((e) => ({ t: e.t, kind: e.kind, text: e.text, agents: e.agents }));

    legend(ctx, W, H, f, v);
    ctx.restore();
    drawn = rec;
    return rec;
  }

  function star(ctx, x, y, r) {
    ctx.beginPath();
    for (let i = 0; i < 10; i++) {
      const a = -Math.PI / 2 + i * Math.PI / 5, q = i % 2 ? r * 0.45 : r;
      if (i) ctx.lineTo(x + q * Math.cos(a), y + q * Math.sin(a)); else ctx.moveTo(x + q * Math.cos(a), y + q * Math.sin(a));
    }
    ctx.closePath();
    ctx.fill();
  }

  function legend(ctx, W, H, f, v) {
    const y = H - 14 * f;
    let x = 8 * f;
    ctx.font = `${11 * f}px "DejaVu Sans", sans-serif`;
    ctx.textBaseline = 'middle';
    const items = [];
    for (const [value, name] of Object.entries(R.modeNames)) {
      if (R.modesSeen.has(Number(value))) items.push(['mode', name]);
    }
    for (const s of ['v', 'temporary', 'turnback']) items.push(['link', s]);
    if (R.gap.t && R.gap.t.length) items.push(['gap', 'gap']);
    const width = items.reduce((a, [kind, name]) => a + (kind === 'link' ? 26 * f : 14 * f) +
      ctx.measureText(kind === 'link' ? LINK_TEXT[name] : name.replace(/_/g, ' ')).width + 12 * f, 0);
    ctx.fillStyle = 'rgba(255,255,255,0.88)';
    ctx.fillRect(4 * f, y - 9 * f, width + 4 * f, 18 * f);
    for (const [kind, name] of items) {
      if (kind === 'mode') {
        ctx.fillStyle = MODE_COLOURS[name] || '#000';
        ctx.beginPath(); ctx.arc(x + 5 * f, y, 5 * f, 0, 2 * Math.PI); ctx.fill();
        x += 14 * f;
      } else {
        ctx.strokeStyle = kind === 'gap' ? '#e6007e' : '#37474f';
        ctx.lineWidth = (kind === 'gap' ? 3 : 1.6) * f;
        ctx.setLineDash(kind === 'link' ? LINK_DASH[name].map((q) => q * f) : []);
        ctx.beginPath(); ctx.moveTo(x, y); ctx.lineTo(x + (kind === 'gap' ? 10 : 20) * f, y); ctx.stroke();
        ctx.setLineDash([]);
        x += (kind === 'gap' ? 14 : 26) * f;
      }
      const label = kind === 'link' ? LINK_TEXT[name] : name.replace(/_/g, ' ');
      ctx.fillStyle = '#222';
      ctx.fillText(label, x, y);
      x += ctx.measureText(label).width + 12 * f;
    }
    // scale bar
    const m = niceStep(100 * f / v.s), len = m * v.s;
    ctx.fillStyle = 'rgba(255,255,255,0.88)';
    ctx.fillRect(W - len - 60 * f, y - 9 * f, len + 56 * f, 18 * f);
    ctx.strokeStyle = '#222';
    ctx.lineWidth = 2 * f;
    ctx.beginPath(); ctx.moveTo(W - len - 54 * f, y); ctx.lineTo(W - 54 * f, y); ctx.stroke();
    ctx.fillStyle = '#222';
    ctx.fillText(`${m} m`, W - 50 * f, y);
  }

  // ---------------------------------------------------------------------------------------
  // The side panel: details of one agent, the events, the timeline

  function fmt(v, nd = 2) { return Number.isFinite(v) ? v.toFixed(nd) : '—'; }

  function frameLine(i) {
    const F = R.F;
    const t = F.t[i];
    const dlc = F.flags[i] & 0x0f;
    const ext = F.flags[i] & 0x80;
    let hex = '';
    for (let j = 0; j < dlc; j++) hex += F.d[j][i].toString(16).toUpperCase().padStart(2, '0');
    const ts = `${String(Math.floor(t / 1e6)).padStart(10, '0')}.${String(t % 1e6).padStart(6, '0')}`;  // as candump -L
    const id = ext ? F.id[i].toString(16).toUpperCase().padStart(8, '0') : F.id[i].toString(16).toUpperCase().padStart(3, '0');
    const dec = decodeFrame(i);
    let text = dec ? dec.msg.name : '(not a swarm message)';
    if (dec) {
      for (const [name, s] of Object.entries(dec.sig)) {
        if (name === 'Crc') continue;
        const val = s.label !== undefined ? s.label : `${+s.value.toFixed(6)}${s.unit ? ' ' + s.unit : ''}`;
        text += ` ${name}=${val}`;
      }
    }
    return { t: t / 1e6, candump: `(${ts}) ${id}#${hex}`, text };
  }

  function lastFramesOf(id, k, count) {
    const F = R.F;
    if (!F.n) return [];
    const a = F.bySenderStart[id], b = F.bySenderStart[id + 1];
    const cut = cutoffUs(k);
    let lo = a, hi = b;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (F.t[F.bySender[mid]] < cut) lo = mid + 1; else hi = mid; }
    const out = [];
    for (let q = lo - 1; q >= a && out.length < count; q--) out.push(frameLine(F.bySender[q]));
    return out;
  }

  function agentInfo(id, k) {
    const j = R.colOf[id];
    if (j < 0) return null;
    const col = R.col, i = idx(j, k);
    const link = linksAt(k).find((l) => l.from === id);
    const g = (name, scale) => (col[name] ? col[name][i] / scale : NaN);
    const slot = col.slot ? col.slot[i] : 0;
    return {
      id, present: present(j, k),
      mode: col.mode ? modeName(col.mode[i]) : '—',
      role: col.role ? roleName(col.role[i]) : '—',
      follows: link ? link.to : 0,
      link: link ? link.style : null,
      slot,
      slot_error_m: g('err', 1000),
      x_m: g('x', 1000), y_m: g('y', 1000), vx: g('vx', 100), vy: g('vy', 100),
      heading_deg: g('hd', 10), spx: g('spx', 100), spy: g('spy', 100),
      rx_rejected: col.rej ? col.rej[i] : NaN, tx_refused: col.ref ? col.ref[i] : NaN,
      frames: lastFramesOf(id, k, FRAMES_SHOWN),
    };
  }

  function tipText(a) {
    return `UAV ${a.id}  ${a.mode}` + (a.follows ? `, follows UAV ${a.follows} (${LINK_TEXT[a.link]})` : '') +
      `\nslot ${a.slot}, slot error ${fmt(a.slot_error_m)} m` + '\nclick for details and its frames';
  }

  function esc(s) { return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;'); }

  function showDetails(k) {
    const id = P.selected || P.hover;
    const box = $('details');
    if (!id) {
      box.innerHTML = '<h2>Agent</h2><p class="hint">Hover over an agent for its state; click to keep it here.</p>';
      return;
    }
    const a = agentInfo(id, k);
    const rows = [
      ['mode', a.mode], ['role', a.role],
      ['follows', a.follows ? `UAV ${a.follows} (${LINK_TEXT[a.link]})` : 'nobody'],
      ['slot', a.slot], ['slot error', `${fmt(a.slot_error_m)} m`],
      ['position', `(${fmt(a.x_m)}, ${fmt(a.y_m)}) m`],
      ['velocity', `(${fmt(a.vx)}, ${fmt(a.vy)}) m/s, ${fmt(Math.hypot(a.vx, a.vy))} m/s`],
      ['heading', `${fmt(a.heading_deg, 1)}°`], ['setpoint', `(${fmt(a.spx)}, ${fmt(a.spy)}) m/s`],
      ['rx rejected', `${a.rx_rejected} (since start)`], ['tx refused', `${a.tx_refused}`],
    ];
    const note = (P.selected ? ' (selected)' : '') + (a.present ? '' : ' — not in the trace at this tick');
    let html = `<h2 id="agent-head">UAV ${a.id}${note}</h2><table id="agent-table">` +
      rows.map(([n, v]) => `<tr><td>${n}</td><td data-field="${n}">${esc(v)}</td></tr>`).join('') + '</table>';
    html += `<h2>Last frames it sent (t < ${fmt(cutoffUs(k) / 1e6, 3)} s)</h2><div class="frames" id="agent-frames">`;
    html += a.frames.length ? a.frames.map((fr) => `<div>${esc(fr.candump)}\n  ${esc(fr.text)}</div>`).join('') :
      (R.F.n ? 'none yet' : 'no frames in this page');
    html += '</div>';
    box.innerHTML = html;
  }

  function buildEventList() {
    const ol = $('events');
    ol.innerHTML = '';
    if (!R.events.length) { ol.innerHTML = '<li class="hint">none</li>'; return; }
    R.events.forEach((e, n) => {
      const li = document.createElement('li');
      li.className = `sev-${e.severity}`;
      li.dataset.n = n;
      li.title = `${e.kind}, from ${e.source}`;
      li.textContent = `${e.t.toFixed(2)} s  ${e.text}`;
      li.addEventListener('click', () => seek(e.k));
      ol.appendChild(li);
    });
  }

  function markEvents(k) {
    for (const li of $('events').children) {
      const e = R.events[li.dataset.n];
      if (e) li.classList.toggle('future', e.k > k);
    }
  }

  function drawTimeline(k) {
    const cv = $('timeline');
    const dpr = window.devicePixelRatio || 1;
    const W = Math.round(cv.clientWidth * dpr), H = Math.round(cv.clientHeight * dpr);
    if (cv.width !== W || cv.height !== H) { cv.width = W; cv.height = H; }
    const ctx = cv.getContext('2d');
    ctx.fillStyle = '#eee';
    ctx.fillRect(0, 0, W, H);
    const xOf = (q) => (R.T > 1 ? q / (R.T - 1) : 0) * (W - 1);
    if (!R.phaseBands) {
      R.phaseBands = [];
      let start = 0, cur = phaseAt(0).name;
      const every = Math.max(1, Math.floor(R.T / 2000));
      for (let q = every; q < R.T; q += every) {
        const p = phaseAt(q).name;
        if (p !== cur) { R.phaseBands.push([start, q, cur]); start = q; cur = p; }
      }
      R.phaseBands.push([start, R.T - 1, cur]);
    }
    for (const [a, b, name] of R.phaseBands) {
      ctx.fillStyle = PHASE_COLOURS[name] || '#e0e0e0';
      ctx.fillRect(xOf(a), 0, Math.max(1, xOf(b) - xOf(a)), H * 0.55);
    }
    for (const e of R.events) {
      ctx.fillStyle = SEVERITY_COLOURS[e.severity] || '#000';
      ctx.fillRect(xOf(e.k), H * 0.55, Math.max(1, dpr), H * 0.45);
    }
    ctx.fillStyle = '#000';
    ctx.fillRect(xOf(k) - dpr, 0, 2 * dpr, H);
    ctx.font = `${10 * dpr}px "DejaVu Sans", sans-serif`;
    ctx.textBaseline = 'top';
    for (const [a, , name] of R.phaseBands) ctx.fillText(name.replace(/_/g, ' '), xOf(a) + 3 * dpr, 2 * dpr);
  }

  // ---------------------------------------------------------------------------------------
  // The player

  function fitCanvas() {
    const cv = $('view');
    if (P.render) {   // the video's size exactly, whatever the window
      cv.width = P.render.width; cv.height = P.render.height;
      cv.style.width = `${P.render.width}px`; cv.style.height = `${P.render.height}px`;
      return;
    }
    const dpr = window.devicePixelRatio || 1;
    const W = Math.round(cv.clientWidth * dpr), H = Math.round(cv.clientHeight * dpr);
    if (cv.width !== W || cv.height !== H) { cv.width = W; cv.height = H; P.drawnK = -1; }
  }

  function refresh() {
    const k = P.k;
    fitCanvas();
    draw(k);
    P.drawnK = k;
    if (P.render) return;
    $('scrub').value = k;
    // not under the cursor of someone typing
    if (document.activeElement !== $('tick')) $('tick').value = R.tick[k];
    if (document.activeElement !== $('time')) $('time').value = tOf(k).toFixed(2);
    $('play').textContent = P.playing ? 'Pause' : 'Play';
    showDetails(k);
    markEvents(k);
    drawTimeline(k);
  }

  function seek(k) {
    P.k = Math.max(0, Math.min(R.T - 1, Math.round(k)));
    P.simT = tOf(P.k);
    refresh();
  }

  function setPlaying(on) {
    P.playing = on && R.T > 1;
    if (P.playing && P.k >= R.T - 1) seek(0);
    P.simT = tOf(P.k);
    P.lastWall = performance.now();
    refresh();
    if (P.playing) requestAnimationFrame(tick);
  }

  function tick(now) {
    if (!P.playing) return;
    P.simT += (now - P.lastWall) / 1000 * P.speed;
    P.lastWall = now;
    const k = indexAtTime(P.simT);
    if (k >= R.T - 1) { P.k = R.T - 1; P.playing = false; refresh(); return; }
    if (k !== P.k) { P.k = k; refresh(); }
    requestAnimationFrame(tick);
  }

  function agentAt(ev) {
    const cv = $('view');
    const rect = cv.getBoundingClientRect();
    const sx = cv.width / rect.width, sy = cv.height / rect.height;
    const x = (ev.clientX - rect.left) * sx, y = (ev.clientY - rect.top) * sy;
    let best = null, bd = Infinity;
    for (const a of (drawn ? drawn.agents : [])) {
      const d = Math.hypot(a.px - x, a.py - y);
      if (d < a.r + 6 * sx && d < bd) { best = a; bd = d; }
    }
    return best;
  }

  function wire() {
    $('scrub').max = R.T - 1;
    $('scrub').addEventListener('input', (e) => seek(Number(e.target.value)));
    // A typed tick or time seeks when it is a number (clearing the field does not).
    const typed = (el, to) => el.addEventListener('change', () => {
      if (el.value.trim() === '' || !Number.isFinite(Number(el.value))) return;
      seek(to(Number(el.value)));
      $('tick').value = R.tick[P.k];
      $('time').value = tOf(P.k).toFixed(2);
    });
    typed($('tick'), indexOfTick);
    typed($('time'), indexAtTime);
    $('play').addEventListener('click', () => setPlaying(!P.playing));
    const step = (dir, big) => seek(big ? indexAtTime(tOf(P.k) + dir) : P.k + dir);
    $('back').addEventListener('click', (e) => step(-1, e.shiftKey));
    $('fwd').addEventListener('click', (e) => step(1, e.shiftKey));
    $('speed').addEventListener('change', (e) => { P.speed = Number(e.target.value); P.lastWall = performance.now(); });
    $('viewmode').addEventListener('change', (e) => { P.view = e.target.value; refresh(); });
    $('labels').addEventListener('change', (e) => { P.labels = e.target.checked; refresh(); });
    $('trails').addEventListener('change', (e) => { P.trails = e.target.checked; refresh(); });
    document.addEventListener('keydown', (e) => {
      if (e.target.tagName === 'INPUT' && e.target.type !== 'range' && e.target.type !== 'checkbox') return;
      const keys = {
        ' ': () => setPlaying(!P.playing), ArrowLeft: () => step(-1, e.shiftKey),
        ArrowRight: () => step(1, e.shiftKey), Home: () => seek(0), End: () => seek(R.T - 1),
      };
      if (keys[e.key]) { e.preventDefault(); keys[e.key](); }
    });
    const cv = $('view');
    cv.addEventListener('mousemove', (e) => {
      const a = agentAt(e);
      const tip = $('tip');
      const id = a ? a.id : null;
      if (a) {
        tip.textContent = tipText(agentInfo(a.id, P.k));
        const rect = cv.getBoundingClientRect();
        tip.style.left = `${e.clientX - rect.left + 14}px`;
        tip.style.top = `${e.clientY - rect.top + 14}px`;
        tip.hidden = false;
      } else {
        tip.hidden = true;
      }
      if (id !== P.hover) { P.hover = id; refresh(); }
    });
    cv.addEventListener('mouseleave', () => { $('tip').hidden = true; if (P.hover) { P.hover = null; refresh(); } });
    cv.addEventListener('click', (e) => { const a = agentAt(e); P.selected = a ? a.id : null; refresh(); });
    $('timeline').addEventListener('click', (e) => {
      const rect = e.target.getBoundingClientRect();
      seek((e.clientX - rect.left) / rect.width * (R.T - 1));
    });
    window.addEventListener('resize', () => refresh());
  }

  function params() {
    const q = new URLSearchParams(location.hash.slice(1));
    return q;
  }

  async function start() {
    try {
      await load();
    } catch (err) {
      $('status').textContent = `cannot show the run: ${err.message}`;
      document.body.dataset.error = err.message;
      throw err;
    }
    const q = params();
    if (q.has('render')) {
      const [w, h] = q.get('render').split('x').map(Number);
      P.render = { width: w, height: h, speed: Number(q.get('speed') || 0) };
      document.body.classList.add('render');
    }
    if (q.has('view')) P.view = q.get('view') === 'fit' ? 'fit' : 'follow';
    if (q.get('labels') === '0') P.labels = false;
    if (q.get('trails') === '0') P.trails = false;
    const h = R.head;
    $('title').textContent = h.title;
    $('status').textContent = `${R.N} agents, ${R.T} ticks (${tOf(0).toFixed(2)}–${tOf(R.T - 1).toFixed(2)} s), ` +
      `${R.F.n} frames, ${R.events.length} events`;
    if (h.notes.length) {
      $('notesbox').hidden = false;
      $('notes').innerHTML = h.notes.map((n) => `<li>${esc(n)}</li>`).join('');
    }
    $('viewmode').value = P.view;
    $('labels').checked = P.labels;
    $('trails').checked = P.trails;
    $('speed').value = String(P.speed);
    buildEventList();
    wire();
    let k = 0;
    if (q.has('tick')) k = indexOfTick(Number(q.get('tick')));
    else if (q.has('t')) k = indexAtTime(Number(q.get('t')));
    seek(k);
    document.body.dataset.ready = '1';
  }

  // For tests and for the video renderer (tools/swarm_replay.py).
  window.replay = {
    get ready() { return R.ready && document.body.dataset.ready === '1'; },
    seek: (k) => seek(k),
    seekTick: (tick) => seek(indexOfTick(tick)),
    seekTime: (t) => seek(indexAtTime(t)),
    play: () => setPlaying(true),
    pause: () => setPlaying(false),
    setSpeed: (s) => { P.speed = s; $('speed').value = String(s); },
    state: () => ({
      index: P.k, tick: R.tick[P.k], t_s: tOf(P.k), T: R.T, playing: P.playing, speed: P.speed,
      selected: P.selected, drawn, frame_cutoff_s: cutoffUs(P.k) / 1e6,
      events: R.events.map((e) => ({ k: e.k, t: e.t, kind: e.kind, severity: e.severity, agents: e.agents, text: e.text })),
    }),
    agent: (id) => agentInfo(id, P.k),
    // Draws each tick and encodes it (PNG by default) as a data: URL. The encodings run
    // asynchronously, in parallel, while the next frame is drawn: the canvas is captured when
    // toBlob is called.
    renderFrames: (indices, mime) => {
      const cv = $('view');
      const blobs = indices.map((k) => {
        P.k = k; fitCanvas(); draw(k);
        return new Promise((ok, fail) => cv.toBlob((b) => (b ? ok(b) : fail(new Error('toBlob failed'))), mime || 'image/png'));
      });
      return Promise.all(blobs).then((bs) => Promise.all(bs.map((b) => new Promise((ok, fail) => {
        const r = new FileReader();
        r.onload = () => ok(r.result);
        r.onerror = () => fail(r.error);
        r.readAsDataURL(b);
      }))));
    },
  };

  start();
})();
