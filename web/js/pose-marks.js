// What the path figure marks at one instant chosen with its time slider: each run's pose as an
// arrow along its heading, every declared point of the plant (a trailer's axle, an arm's tip)
// joined to the pose by a line (the drawbar, the arm), and the reference pose as a hollow arrow,
// so that moving the slider (or pressing play) shows the vehicle move along its path.
import { LAYER } from './figure-export.js';
import { h } from './dom.js';

const { uPlot } = window;

/** Arrow length and half width, in CSS pixels. */
const ARROW = { length: 18, half: 6 };
/** How long play takes from the start to the end of the runs, in ms. */
const PLAY_MS = 8000;

/** Index of the sample of sorted `ts` nearest to `t` (-1 when `ts` is empty). */
export function nearestIndex(ts, t) {
  if (!ts.length) return -1;
  let lo = 0;
  let hi = ts.length - 1;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (ts[mid] <= t) lo = mid;
    else hi = mid;
  }
  return Math.abs(ts[hi] - t) < Math.abs(ts[lo] - t) ? hi : lo;
}

/** An arrow at pixel (X, Y) pointing at `angle` (rad, counter-clockwise in the plane). */
function arrow(ctx, X, Y, angle, scale) {
  const c = Math.cos(angle);
  const s = -Math.sin(angle); // canvas y points down
  const L = ARROW.length * scale;
  const W = ARROW.half * scale;
  ctx.beginPath();
  ctx.moveTo(X + c * L * 0.6, Y + s * L * 0.6);
  ctx.lineTo(X - c * L * 0.4 - s * W, Y - s * L * 0.4 + c * W);
  ctx.lineTo(X - c * L * 0.25, Y - s * L * 0.25);
  ctx.lineTo(X - c * L * 0.4 + s * W, Y - s * L * 0.4 - c * W);
  ctx.closePath();
}

/**
 * The marks at the slider's time. `poses` [{color, shown(), sample(t)}], `sample(t)` giving
 * {x, y, heading, points: [{x, y}]} at the recorded instant nearest t (heading null when not
 * recorded), or null; `references` the same for the reference poses (hollow arrows).
 */
export class PoseMarks {
  constructor({ poses, references }) {
    this.poses = poses;
    this.references = references;
    this.t = 0;
  }

  /** The marks at t, in data coordinates: [{kind: 'pose' | 'reference', color, ...sample}]. */
  at(t) {
    const marks = [];
    for (const [kind, list] of [
      ['reference', this.references],
      ['pose', this.poses],
    ]) {
      for (const p of list) {
        const s = p.shown() && p.sample(t);
        if (s) marks.push({ kind, color: p.color, ...s });
      }
    }
    return marks;
  }

  draw(u) {
    const { ctx } = u;
    const px = uPlot.pxRatio;
    ctx.save();
    for (const m of this.at(this.t)) {
      const X = u.valToPos(m.x, 'x', true);
      const Y = u.valToPos(m.y, 'y', true);
      ctx.strokeStyle = m.color;
      ctx.lineWidth = 2.5 * px;
      for (const p of m.points ?? []) {
        const PX = u.valToPos(p.x, 'x', true);
        const PY = u.valToPos(p.y, 'y', true);
        ctx.beginPath();
        ctx.moveTo(X, Y);
        ctx.lineTo(PX, PY);
        ctx.stroke();
        ctx.beginPath();
        ctx.arc(PX, PY, 4.5 * px, 0, 2 * Math.PI);
        ctx.fillStyle = '#ffffff';
        ctx.fill();
        ctx.stroke();
      }
      ctx.lineWidth = 1.5 * px;
      if (m.heading == null) {
        ctx.beginPath();
        ctx.arc(X, Y, 5 * px, 0, 2 * Math.PI);
      } else {
        arrow(ctx, X, Y, m.heading, px);
      }
      ctx.fillStyle = m.kind === 'pose' ? m.color : '#ffffff';
      ctx.strokeStyle = m.kind === 'pose' ? '#ffffff' : m.color;
      ctx.fill();
      ctx.stroke();
    }
    ctx.restore();
  }

  /** The marks as exported layers: the links and points as lines and dots, the poses as dots. */
  layers() {
    return this.at(this.t).flatMap((m) => [
      ...(m.points ?? []).map((p) => ({
        type: LAYER.line,
        x: [m.x, p.x],
        y: [m.y, p.y],
        color: m.color,
        width: 2.5,
      })),
      {
        type: LAYER.points,
        x: [m.x, ...(m.points ?? []).map((p) => p.x)],
        y: [m.y, ...(m.points ?? []).map((p) => p.y)],
        color: m.color,
        r: 4,
        opacity: 1,
      },
    ]);
  }
}

/**
 * The slider (and play button) choosing the time of `marks` over [0, end] s; `changed()` is
 * called when it moves. The element carries data-t, the time shown, and data-marks, the marks
 * drawn (JSON of PoseMarks.at) for whoever reads the page.
 */
export function timeSlider(marks, end, changed) {
  const step = end > 0 ? end / 1000 : 'any';
  const input = h('input', {
    type: 'range',
    min: 0,
    max: end,
    step,
    value: 0,
    'aria-label': 'time shown on the path (s)',
    'data-path-time': true,
  });
  const out = h('output', { class: 'path-time-value' });
  const el = h('div', { class: 'path-time' });
  const set = (t, notify = true) => {
    marks.t = Math.min(Math.max(t, 0), end);
    input.value = String(marks.t);
    out.textContent = `t = ${marks.t.toFixed(3)} s`;
    el.dataset.t = marks.t.toFixed(4);
    el.dataset.marks = JSON.stringify(marks.at(marks.t));
    if (notify) changed();
  };
  let frame = null;
  const play = h('button', { type: 'button', class: 'path-play', 'aria-pressed': 'false' }, 'Play');
  const stop = () => {
    if (frame != null) cancelAnimationFrame(frame);
    frame = null;
    play.textContent = 'Play';
    play.setAttribute('aria-pressed', 'false');
  };
  play.onclick = () => {
    if (frame != null) {
      stop();
      return;
    }
    const t0 = marks.t >= end ? 0 : marks.t;
    const start = performance.now();
    play.textContent = 'Pause';
    play.setAttribute('aria-pressed', 'true');
    const tick = (now) => {
      const t = t0 + ((now - start) / PLAY_MS) * end;
      set(t);
      frame = t < end ? requestAnimationFrame(tick) : null;
      if (frame == null) stop();
    };
    frame = requestAnimationFrame(tick);
  };
  input.oninput = () => {
    stop();
    set(Number(input.value));
  };
  el.append(play, h('label', {}, 'time ', input), out);
  // The chart draws the marks at 0 with its first drawing.
  set(0, false);
  return { el, set, stop };
}
