// What the dashboard reads from a run's channels and a description's text, without a browser:
// the figures of the robot (the paper's titles and names) and of a described plant (its own
// names and units), the path's channels with the declared points, and where in a JSON text an
// error at a pointer and column is.
import assert from 'node:assert/strict';
import { describe, test } from 'node:test';
import { planarChannels, planarColumns, timeFigures } from '../../web/js/channels.js';
import { errorPlace, lineColumn, locate } from '../../web/js/json-locate.js';

/** A run as the API answers it, recording `channels` ([name, unit]) of `plant`. */
const runOf = (plant, channels) => ({
  scenario: { plant },
  series: {
    channels: ['t', ...channels.map(([c]) => c)],
    units: ['s', ...channels.map(([, u]) => u)],
  },
});

const ROBOT = runOf({ type: 'wmr', m: 3 }, [
  ['q.x', 'm'],
  ['q.y', 'm'],
  ['q.phi', 'rad'],
  ['q_d.x', 'm'],
  ['q_d.y', 'm'],
  ['q_d.phi', 'rad'],
  ['e_q.x', 'm'],
  ['e_q.y', 'm'],
  ['e_q.phi', 'rad'],
  ['e_u.nu', 'm/s'],
  ['e_u.omega', 'rad/s'],
  ['tau.r', 'N m'],
  ['tau.l', 'N m'],
  ['tau_d.x', 'N'],
  ['xi_norm', ''],
  ['th0', ''],
  ['th1', ''],
  ['gamma', ''],
  ['rho', ''],
]);

const TRAILER_MODEL = {
  name: 'tractor-trailer',
  pose: { x: 'x', y: 'y', heading: 'th0', speed: 'v', turn_rate: 'w' },
};
const TRAILER = runOf({ type: 'described', model: TRAILER_MODEL }, [
  ['q.x', 'm'],
  ['q.y', 'm'],
  ['q.th0', 'rad'],
  ['q.th1', 'rad'],
  ['q_d.x', 'm'],
  ['q_d.y', 'm'],
  ['q_d.th0', 'rad'],
  ['q_d.th1', 'rad'],
  ['e_q.x', 'm'],
  ['e_q.th1', 'rad'],
  ['e_u.v', 'm/s'],
  ['tau.tau_r', 'N m'],
  ['tau.tau_l', 'N m'],
  ['point.trailer axle.x', 'm'],
  ['point.trailer axle.y', 'm'],
  ['v_c.v', 'm/s'],
]);

const charts = (figures, id) => figures.find((f) => f.id === id)?.charts;

describe('channels', () => {
  test("the robot's figures keep the paper's titles and names", () => {
    const figures = timeFigures([ROBOT]);
    assert.deepEqual(
      figures.map((f) => f.id),
      ['fig2', 'fig3', 'fig4', 'gains', 'xi'],
    );
    assert.equal(figures[0].title, 'Fig. 2 — position errors e_q');
    assert.equal(figures[2].title, 'Fig. 4 — wheel torques τ');
    assert.deepEqual(charts(figures, 'fig2'), [
      { column: 'e_q.x', label: 'e_x', unit: 'm' },
      { column: 'e_q.y', label: 'e_y', unit: 'm' },
      { column: 'e_q.phi', label: 'e_φ', unit: 'rad' },
    ]);
    assert.deepEqual(
      charts(figures, 'fig4').map((c) => c.label),
      ['τ_r', 'τ_l'],
    );
    assert.deepEqual(
      charts(figures, 'gains').map((c) => c.label),
      ['θ̂_0', 'θ̂_1', 'γ', 'ρ'],
    );
  });

  test("a described plant's figures carry its own names and units; its coordinates th0, th1 are not the adaptive gains", () => {
    const figures = timeFigures([TRAILER]);
    assert.deepEqual(
      figures.map((f) => f.id),
      ['fig2', 'fig3', 'fig4'],
    );
    assert.equal(figures[0].title, 'Position errors e_q = q − q_d');
    assert.deepEqual(charts(figures, 'fig2')[1], {
      column: 'e_q.th1',
      label: 'e_th1',
      unit: 'rad',
    });
    assert.deepEqual(
      charts(figures, 'fig4').map((c) => [c.label, c.unit]),
      [
        ['τ_r', 'N m'],
        ['τ_l', 'N m'],
      ],
    );
  });

  test('runs of two plants overlay where the channel names match', () => {
    const fig2 = charts(timeFigures([ROBOT, TRAILER]), 'fig2');
    assert.deepEqual(
      fig2.map((c) => c.column),
      ['e_q.x', 'e_q.y', 'e_q.phi', 'e_q.th1'],
    );
  });

  test("the path's channels: the pose from the description, its reference, the declared points", () => {
    const p = planarChannels(TRAILER);
    assert.deepEqual(p, {
      x: 'q.x',
      y: 'q.y',
      heading: 'q.th0',
      xd: 'q_d.x',
      yd: 'q_d.y',
      headingd: 'q_d.th0',
      unit: 'm',
      points: [{ name: 'trailer axle', x: 'point.trailer axle.x', y: 'point.trailer axle.y' }],
    });
    assert.deepEqual(planarColumns(p), [
      'q.x',
      'q.y',
      'q.th0',
      'q_d.x',
      'q_d.y',
      'q_d.th0',
      'point.trailer axle.x',
      'point.trailer axle.y',
    ]);
    assert.equal(planarChannels(ROBOT).heading, 'q.phi');
    // A described plant without a pose has no path to draw.
    const unposed = runOf({ type: 'described', model: { name: 'arm' } }, [['q.x', 'm']]);
    assert.equal(planarChannels(unposed), null);
  });
});

describe('json-locate', () => {
  const doc = {
    name: 'p',
    null_space: [
      ['cos(th0)', '0'],
      ['0', 'sin(th0 - th1)/L1 + sinn(th0)'],
    ],
  };
  const text = JSON.stringify(doc, null, 2);

  test('every value has its pointer and place', () => {
    const places = locate(text);
    const at = (p) => text.slice(places.get(p).start, places.get(p).end);
    assert.equal(at('/name'), '"p"');
    assert.equal(at('/null_space/1/1'), '"sin(th0 - th1)/L1 + sinn(th0)"');
    assert.equal(JSON.parse(at('/null_space/0')).join(), 'cos(th0),0');
    assert.deepEqual(lineColumn('ab\ncd', 4), { line: 2, column: 2 });
  });

  test("an error at an expression's column is placed on that character, inline pointers too", () => {
    const places = locate(text);
    const column = 'sin(th0 - th1)/L1 + '.length + 1;
    for (const pointer of ['/null_space/1/1', '/plant/model/null_space/1/1']) {
      const message = `unknown name 'sinn' at column ${column}`;
      const place = errorPlace(text, places, { pointer, message });
      assert.equal(place.pointer, '/null_space/1/1');
      assert.equal(text.slice(place.offset, place.offset + 4), 'sinn');
      const line = text.split('\n')[place.line - 1];
      assert.equal(line.slice(place.column - 1, place.column + 3), 'sinn');
    }
    // A pointer below what the text holds lands on its nearest parent.
    const parent = errorPlace(text, places, { pointer: '/null_space/7/0', message: 'missing' });
    assert.equal(text.slice(parent.offset, parent.offset + 1), '[');
  });
});
