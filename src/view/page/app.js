// crater view: the page. Every picture comes from the server (/api/frame renders the step
// with the view below); this script only keeps the view's state, asks for frames, and
// draws the info, the pick and the plots. It is served from the crater binary itself.
'use strict';

const $ = (id) => document.getElementById(id);
const DEFAULT_CAMERA = { az: 30, el: 15, dist: 6 };
const POLL_MS = 1500;
const MAX_IN_FLIGHT = 2;

const state = {
  step: 0,
  count: 0,
  finished: false,
  follow: true,          // show the newest step as a live run grows, until the user scrubs back
  times: [],
  color: 'generation',
  show: 'all',
  mingen: 1,
  cut: true,
  chains: false,
  cutAngle: 0,
  ...DEFAULT_CAMERA,
  playing: false,
  pick: null,            // {x, y} in frame pixels, or null
  info: null,
  series: null,
};

// the page's id: the server lets this page's newer frame requests supersede its older ones
const clientId = Math.floor(Math.random() * 2 ** 52);

let seqSent = 0, seqShown = 0, inFlight = 0, pending = false, shownKey = '', shownUrl = null;
let frameSize = { w: 960, h: 540 };
// while the user drags or zooms, frames come at half size (a quarter of the pixels: about
// twice as fast on the server), and at full size once the hand stops
let draft = false, draftTimer = 0;
function requestSize() {
  return draft ? { w: frameSize.w / 2, h: frameSize.h / 2 } : frameSize;
}

function fmt(x, digits = 3) {
  if (x === null || x === undefined || !isFinite(x)) return '–';
  // the shortest text of x rounded to `digits` significant digits (200, 0.05, 1.5e-7)
  return String(parseFloat(Number(x).toPrecision(digits)));
}

function withUnit(x, unit, digits = 3) {
  if (x === null || x === undefined || !isFinite(x)) return '–';
  const prefixes = [[1e9, 'G'], [1e6, 'M'], [1e3, 'k'], [1, ''], [1e-3, 'm']];
  const a = Math.abs(x);
  for (const [scale, p] of prefixes) if (a >= scale || scale === 1e-3) return `${fmt(x / scale, digits)} ${p}${unit}`;
  return `${fmt(x, digits)} ${unit}`;
}

function viewParams() {
  const size = requestSize();
  const p = new URLSearchParams({
    step: outputStep(state.step), w: size.w, h: size.h, color: state.color,
    show: state.show === 'fragments' ? 'fragments' : 'all',
    cut: state.cut ? 1 : 0, cut_angle: state.cutAngle,
    az: state.az.toFixed(2), el: state.el.toFixed(2), dist: state.dist.toFixed(3),
  });
  if (state.show === 'mingen') p.set('mingen', state.mingen);
  if (state.chains) p.set('chains', 1);
  return p;
}

// the frame size follows the viewport, in steps of 16 px so resizing seldom makes the
// server rebuild its renderer
function measure() {
  const vp = $('viewport');
  let w = Math.max(320, Math.min(1920, Math.round(vp.clientWidth / 16) * 16));
  let h = Math.max(180, Math.min(1080, Math.round(vp.clientHeight / 16) * 16));
  frameSize = { w, h };
}

function setMessage(text) {
  const m = $('message');
  m.hidden = !text;
  m.textContent = text || '';
}

// data-ready tells when the picture shown is the view asked for (tests wait for it); a
// "rendering" note appears when the server takes a while
let busyTimer = 0;
function setReady(ready) {
  $('frame').dataset.ready = ready ? '1' : '0';
  clearTimeout(busyTimer);
  if (ready) $('busy').hidden = true;
  else busyTimer = setTimeout(() => { $('busy').hidden = false; }, 300);
}

// At most MAX_IN_FLIGHT requests at a time; a view asked for meanwhile waits as `pending`
// (only the newest matters). The server, for its part, answers 204 to a request of this
// page that a newer one overtook in its queue.
let lastSentKey = '';
async function requestFrame() {
  if (state.count === 0) return;
  const key = currentKey();
  if (key === shownKey || key === lastSentKey) {
    if (key === shownKey && inFlight === 0 && !draft) setReady(true);
    return;
  }
  if (inFlight >= MAX_IN_FLIGHT) {
    pending = true;
    return;
  }
  pending = false;
  const seq = ++seqSent;
  lastSentKey = key;
  inFlight++;
  setReady(false);
  try {
    const r = await fetch('/api/frame?' + key);
    if (r.status === 200) {
      const blob = await r.blob();
      if (seq > seqShown) {
        seqShown = seq;
        const url = URL.createObjectURL(blob);
        const img = $('frame');
        img.src = url;
        // decode() settles even when a newer frame replaces this one meanwhile (it then
        // rejects); an onload handler would be overwritten by the newer frame's and never
        // fire, leaving this request in flight for ever
        try { await img.decode(); } catch (e) { /* replaced, or not a picture */ }
        if (seqShown === seq) {
          if (shownUrl) URL.revokeObjectURL(shownUrl);
          shownUrl = url;
          shownKey = key;
          setMessage('');
          const info = r.headers.get('X-Crater-Step');
          if (info) showInfo(JSON.parse(info));
        } else {
          URL.revokeObjectURL(url);
        }
      }
    } else if (r.status !== 204) {
      setMessage(`frame: ${r.status} ${(await r.text()).trim()}`);
      shownKey = key; // do not ask again for a view the server refuses
    }
  } catch (e) {
    setMessage('frame: ' + e);
  } finally {
    inFlight--;
    if (lastSentKey === key) lastSentKey = '';
  }
  if (pending || currentKey() !== shownKey) {
    pending = false;
    requestFrame();
  } else if (inFlight === 0 && !draft) {
    setReady(true);
    if (state.playing) setTimeout(advancePlay, 60);
  }
}

function currentKey() {
  const p = viewParams();
  p.set('cid', clientId);
  return p.toString();
}

// the figures of the step in the picture come with the picture (X-Crater-Step)
function showInfo(info) {
  state.info = info;
  $('info-blow').textContent = info.blow > 0 ? `${info.blow} of ${info.blows} (drop ${fmt(info.drop_height)} m)` : `before the first (${info.blows} blows)`;
  $('info-time').textContent = `${fmt(info.time, 4)} s`;
  $('info-depth').textContent = `${fmt(info.crater_depth, 3)} m`;
  $('info-br').textContent = fmt(info.br, 3);
  $('info-particles').textContent = `${info.particles.toLocaleString('en')} (${info.fragments.toLocaleString('en')} fragments)`;
  drawPlots();
}

// the timeline runs over the snapshots; requests and labels use the run's output step
// numbers (frames/frame_N.png, snapshots/snapshot_N.vtp, crater render --step N)
function outputStep(position) {
  return state.numbers && position < state.numbers.length ? state.numbers[position] : position;
}

function updateTimeline() {
  const t = $('timeline');
  t.max = Math.max(0, state.count - 1);
  t.value = state.step;
  const time = state.times[state.step];
  $('step-label').textContent = state.count
    ? `step ${outputStep(state.step)} / ${outputStep(state.count - 1)}  t = ${fmt(time, 4)} s` : 'no steps yet';
  const s = $('status');
  s.textContent = state.finished ? 'finished' : 'live';
  s.classList.toggle('live', !state.finished);
}

function setStep(step, byUser) {
  step = Math.max(0, Math.min(state.count - 1, step));
  if (byUser) state.follow = step === state.count - 1;
  if (step === state.step && state.info) return;
  state.step = step;
  clearPick();
  updateTimeline();
  requestFrame();
}

async function pollSteps() {
  try {
    const r = await fetch('/api/steps');
    if (r.ok) {
      const s = await r.json();
      const grew = s.count !== state.count;
      const wasFinished = state.finished;
      state.count = s.count;
      state.times = s.times;
      state.numbers = s.steps;
      state.finished = s.finished;
      $('run-name').textContent = s.run;
      document.title = `crater view: ${s.run}`;
      updateTimeline();
      if (grew || !state.series || (!s.finished || !wasFinished)) loadSeries();
      if (grew && state.count > 0) {
        if (state.follow) setStep(state.count - 1, false);
        else if (!state.info) setStep(state.step, false);
      }
      if (state.count === 0) setMessage('no snapshots yet: waiting for the run');
    }
  } catch (e) {
    setMessage('the server does not answer');
  }
  if (!state.finished) setTimeout(pollSteps, POLL_MS);
}

async function loadSeries() {
  try {
    const r = await fetch('/api/series');
    if (r.ok) {
      state.series = await r.json();
      drawPlots();
    }
  } catch (e) { /* next poll */ }
}

// ---- picking ----
function clearPick() {
  state.pick = null;
  $('marker').hidden = true;
  const p = $('pick-info');
  p.textContent = 'click a particle to see its data';
  delete p.dataset.id;
}

// where the frame's pixels are on screen (the image keeps its aspect inside the viewport)
function frameBox() {
  const img = $('frame');
  const cw = img.clientWidth, ch = img.clientHeight;
  const scale = Math.min(cw / frameSize.w, ch / frameSize.h);
  return { scale, left: (cw - frameSize.w * scale) / 2, top: (ch - frameSize.h * scale) / 2 };
}

async function pickAt(clientX, clientY) {
  const rect = $('frame').getBoundingClientRect();
  const box = frameBox();
  const x = (clientX - rect.left - box.left) / box.scale, y = (clientY - rect.top - box.top) / box.scale;
  if (x < 0 || y < 0 || x > frameSize.w || y > frameSize.h) return;
  draft = false;
  const params = viewParams();
  params.set('x', x.toFixed(1));
  params.set('y', y.toFixed(1));
  const marker = $('marker');
  marker.style.left = `${clientX - rect.left}px`;
  marker.style.top = `${clientY - rect.top}px`;
  marker.hidden = false;
  const p = $('pick-info');
  try {
    const r = await fetch('/api/pick?' + params);
    if (!r.ok) {
      p.textContent = `pick: ${r.status} ${(await r.text()).trim()}`;
      return;
    }
    const h = await r.json();
    if (h.hit === 'particle') {
      p.dataset.id = h.id;
      const rows = [
        ['id', h.id], ['generation', h.generation === 0 ? '0 (original grain)' : h.generation],
        ['parent', h.parent < 0 ? '–' : h.parent], ['diameter', `${fmt(h.diameter * 1000, 4)} mm`],
        ['mean stress p', withUnit(h.stress, 'Pa')], ['criticality F/F_lim', fmt(h.criticality, 3)],
        ['speed', `${fmt(h.speed, 3)} m/s`], ['displacement', `${fmt(h.displacement, 3)} m`],
      ];
      p.innerHTML = '';
      const t = document.createElement('table');
      for (const [k, v] of rows) {
        const tr = t.insertRow();
        const th = document.createElement('th');
        th.textContent = k;
        tr.appendChild(th);
        tr.insertCell().textContent = v;
      }
      p.appendChild(t);
    } else {
      delete p.dataset.id;
      p.textContent = h.hit === 'hammer' ? 'the hammer' : 'no particle there';
    }
  } catch (e) {
    p.textContent = 'pick: ' + e;
  }
}

// ---- plots (plain SVG) ----
const SVG = 'http://www.w3.org/2000/svg';
function el(name, attrs, text) {
  const e = document.createElementNS(SVG, name);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (text !== undefined) e.textContent = text;
  return e;
}

function niceTicks(lo, hi, n = 4) {
  if (!(hi > lo)) hi = lo + 1;
  const raw = (hi - lo) / n, mag = 10 ** Math.floor(Math.log10(raw));
  const step = [1, 2, 2.5, 5, 10].map((f) => f * mag).find((s) => s >= raw);
  const ticks = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) ticks.push(+v.toPrecision(12));
  return ticks;
}

function plot(svg, xs, ys, opt) {
  svg.replaceChildren();
  const W = 320, H = 135, L = 46, R = 10, T = 8, B = 28;
  if (!xs.length) {
    svg.appendChild(el('text', { x: W / 2, y: H / 2, 'text-anchor': 'middle', class: 'empty' }, opt.empty));
    return;
  }
  let x0 = opt.xmin ?? Math.min(...xs), x1 = opt.xmax ?? Math.max(...xs);
  let y0 = Math.min(0, ...ys), y1 = Math.max(...ys);
  if (!(x1 > x0)) x1 = x0 + 1;
  if (!(y1 > y0)) y1 = y0 + 1;
  const yt = niceTicks(y0, y1), xt = niceTicks(x0, x1, 5);
  y1 = Math.max(y1, yt[yt.length - 1]);
  const sx = (x) => L + ((x - x0) / (x1 - x0)) * (W - L - R);
  const sy = (y) => H - B - ((y - y0) / (y1 - y0)) * (H - T - B);
  for (const t of yt) {
    svg.appendChild(el('line', { x1: L, x2: W - R, y1: sy(t), y2: sy(t), class: 'grid' }));
    svg.appendChild(el('text', { x: L - 4, y: sy(t) + 3, 'text-anchor': 'end' }, fmt(t * opt.yscale, 3)));
  }
  for (const t of xt) {
    if (t < x0 || t > x1 || (opt.integerX && !Number.isInteger(t))) continue;
    svg.appendChild(el('text', { x: sx(t), y: H - B + 12, 'text-anchor': 'middle' }, fmt(t, 3)));
  }
  svg.appendChild(el('line', { x1: L, x2: L, y1: T, y2: H - B, class: 'axis' }));
  svg.appendChild(el('line', { x1: L, x2: W - R, y1: H - B, y2: H - B, class: 'axis' }));
  svg.appendChild(el('text', { x: (L + W - R) / 2, y: H - 4, 'text-anchor': 'middle' }, opt.xlabel));
  svg.appendChild(el('text', { x: 10, y: (T + H - B) / 2, 'text-anchor': 'middle', transform: `rotate(-90 10 ${(T + H - B) / 2})` }, opt.ylabel));
  const pts = xs.map((x, i) => `${sx(x).toFixed(1)},${sy(ys[i]).toFixed(1)}`).join(' ');
  svg.appendChild(el('polyline', { points: pts, class: 'line' }));
  if (opt.dots) for (let i = opt.firstDot || 0; i < xs.length; i++) svg.appendChild(el('circle', { cx: sx(xs[i]), cy: sy(ys[i]), r: 2.5, class: 'dot' }));
  if (opt.now !== undefined && opt.now >= x0 && opt.now <= x1)
    svg.appendChild(el('line', { x1: sx(opt.now), x2: sx(opt.now), y1: T, y2: H - B, class: 'now' }));
}

function drawPlots() {
  const s = state.series;
  if (!s) return;
  const blows = s.blows.filter((b) => b.blow !== null && b.crater_depth !== null);
  // the crater starts at depth 0 before the first blow
  const depthX = blows.length ? [0, ...blows.map((b) => b.blow)] : [];
  const depthY = blows.length ? [0, ...blows.map((b) => b.crater_depth)] : [];
  plot($('plot-depth'), depthX, depthY, {
    xlabel: 'blow', ylabel: 'crater depth (m)', yscale: 1, dots: true, firstDot: 1, integerX: true, xmin: 0,
    xmax: Math.max(1, state.info ? state.info.blows : 0, ...blows.map((b) => b.blow)),
    empty: 'no finished blow yet', now: state.info && state.info.blow > 0 ? state.info.blow : undefined,
  });
  const peak = Math.max(0, ...s.stress.v.filter((v) => v !== null));
  const [scale, unit] = peak >= 1e6 ? [1e-6, 'MPa'] : [1e-3, 'kPa'];
  plot($('plot-stress'), s.stress.t, s.stress.v.map((v) => v ?? 0), {
    xlabel: 'time (s)', ylabel: `impact stress (${unit})`, yscale: scale,
    empty: 'no time series yet', now: state.info ? state.info.time : undefined,
  });
}

// ---- play ----
function advancePlay() {
  if (!state.playing) return;
  if (state.step >= state.count - 1) {
    if (state.finished) setPlaying(false);
    else setTimeout(advancePlay, 500); // a live run: wait for the next step
    return;
  }
  setStep(state.step + 1, true);
}

function setPlaying(on) {
  state.playing = on;
  $('play').innerHTML = on ? '&#10074;&#10074;' : '&#9654;';
  if (on) {
    if (state.step >= state.count - 1 && state.finished) setStep(0, true);
    else advancePlay();
  }
}

// ---- interaction ----
function setupControls() {
  $('color').addEventListener('change', (e) => { state.color = e.target.value; requestFrame(); });
  $('cut').addEventListener('change', (e) => { state.cut = e.target.checked; clearPick(); requestFrame(); });
  $('chains').addEventListener('change', (e) => { state.chains = e.target.checked; clearPick(); requestFrame(); });
  $('cut-angle').addEventListener('input', (e) => {
    state.cutAngle = +e.target.value;
    $('cut-angle-value').textContent = `${state.cutAngle}°`;
    clearPick();
    requestFrame();
  });
  $('show').addEventListener('change', (e) => {
    state.show = e.target.value;
    $('mingen-label').hidden = state.show !== 'mingen';
    clearPick();
    requestFrame();
  });
  $('mingen').addEventListener('input', (e) => {
    const k = Math.round(+e.target.value);
    if (k >= 1 && k <= 64) { state.mingen = k; clearPick(); requestFrame(); }
  });
  $('reset-camera').addEventListener('click', () => { Object.assign(state, DEFAULT_CAMERA); clearPick(); requestFrame(); });
  $('timeline').addEventListener('input', (e) => setStep(+e.target.value, true));
  $('play').addEventListener('click', () => setPlaying(!state.playing));

  const vp = $('viewport');
  let drag = null;
  vp.addEventListener('pointerdown', (e) => {
    if (e.button !== 0) return;
    drag = { x: e.clientX, y: e.clientY, az: state.az, el: state.el, moved: false };
    vp.setPointerCapture(e.pointerId);
  });
  vp.addEventListener('pointermove', (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    if (!drag.moved && Math.hypot(dx, dy) < 4) return;
    if (!drag.moved) { drag.moved = true; draft = true; vp.classList.add('dragging'); clearPick(); }
    state.az = ((drag.az - dx * 0.4) % 360 + 540) % 360 - 180;
    state.el = Math.max(-10, Math.min(89, drag.el + dy * 0.3));
    requestFrame();
  });
  const end = (e) => {
    if (!drag) return;
    const clicked = !drag.moved;
    drag = null;
    vp.classList.remove('dragging');
    if (clicked && e.type === 'pointerup') pickAt(e.clientX, e.clientY);
    else {
      draft = false;
      requestFrame();
    }
  };
  vp.addEventListener('pointerup', end);
  vp.addEventListener('pointercancel', end);
  vp.addEventListener('wheel', (e) => {
    e.preventDefault();
    state.dist = Math.max(0.5, Math.min(100, state.dist * Math.exp(e.deltaY * 0.001)));
    clearPick();
    draft = true;
    clearTimeout(draftTimer);
    draftTimer = setTimeout(() => { draft = false; requestFrame(); }, 250);
    requestFrame();
  }, { passive: false });
  let resizeTimer = 0;
  window.addEventListener('resize', () => {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(() => { measure(); clearPick(); requestFrame(); }, 150);
  });
  document.addEventListener('keydown', (e) => {
    if (e.target.tagName === 'INPUT' || e.target.tagName === 'SELECT') return;
    if (e.key === 'ArrowRight') setStep(state.step + 1, true);
    else if (e.key === 'ArrowLeft') setStep(state.step - 1, true);
    else if (e.key === ' ') { e.preventDefault(); setPlaying(!state.playing); }
  });
}

// the view as the tests (and curious users) can read it
window.craterView = { state, frameSize: () => frameSize, currentKey, debug: () => ({ inFlight, pending, seqSent, seqShown, shownKey }) };

measure();
setupControls();
pollSteps();
