// What a run's recorded channels mean, read from the run itself and never from a fixed list of
// the robot's names: the engine names each channel after the plant's coordinates (q.NAME,
// q_d.NAME, e_q.NAME), velocities (u.NAME, e_u.NAME) and inputs (tau.NAME), with its unit in
// run.series.units; the controller's states and diagnostics have no prefix (th0, th1, gamma,
// rho); declared planar points are point.NAME.x and point.NAME.y. The pose (which coordinates
// are the planar x, y and heading) comes from the run's resolved plant description, or is the
// robot's x, y, phi.

/** Names written with their Greek letter in labels; any other name is shown as it is. */
const GREEK = {
  phi: 'φ',
  psi: 'ψ',
  theta: 'θ',
  nu: 'ν',
  omega: 'ω',
  gamma: 'γ',
  rho: 'ρ',
};

/** The controller's adaptive states, as the paper writes them. */
const ADAPTIVE = { th0: 'θ̂_0', th1: 'θ̂_1', gamma: 'γ', rho: 'ρ' };

/** `name` as a label shows it: a Greek letter where it names one. */
export const pretty = (name) => GREEK[name] ?? name;

/** The robot of SPEC section 1, the plant of runs whose scenario names no other. */
const ROBOT_POSE = { x: 'x', y: 'y', heading: 'phi' };

/** True for runs of the paper's robot ("type": "wmr", or no plant type, as older runs store). */
export function isRobot(run) {
  const type = run.scenario?.plant?.type;
  return type == null || type === 'wmr';
}

/** The run's plant description (the resolved scenario holds it inline), or null. */
export function modelOf(run) {
  const model = run.scenario?.plant?.model;
  return model && typeof model === 'object' ? model : null;
}

/** The plant's name for a page: the description's name, or "wmr" for the robot. */
export function plantName(run) {
  return modelOf(run)?.name ?? (isRobot(run) ? 'wmr' : run.scenario?.plant?.type ?? '—');
}

/** {name -> unit} of every recorded channel of `run`. */
export function channelUnits(run) {
  const { channels = [], units = [] } = run.series ?? {};
  return new Map(channels.map((c, i) => [c, units[i] ?? '']));
}

/**
 * The time figures of `runs`, in the order of SPEC section 5's groups: [{id, title, charts:
 * [{column, label, unit}]}], each chart a channel recorded by at least one run, in the order the
 * first run recording it lists it (runs of different plants overlay where names match). The
 * robot's figures keep the paper's numbers and titles.
 */
export function timeFigures(runs) {
  const robot = runs.every(isRobot);
  const channels = new Map();
  for (const run of runs) {
    for (const [c, unit] of channelUnits(run)) if (!channels.has(c)) channels.set(c, unit);
  }
  const group = (prefix, label) =>
    [...channels]
      .filter(([c]) => c.startsWith(`${prefix}.`))
      .map(([column, unit]) => ({ column, label: label(column.slice(prefix.length + 1)), unit }));
  const inputLabel = (name) => `τ_${pretty(name.replace(/^tau_/, ''))}`;
  const adaptive = [...channels]
    .filter(([c]) => c in ADAPTIVE)
    .map(([column, unit]) => ({ column, label: ADAPTIVE[column], unit: unit || undefined }));
  const figures = [
    {
      id: 'fig2',
      title: robot ? 'Fig. 2 — position errors e_q' : 'Position errors e_q = q − q_d',
      charts: group('e_q', (n) => `e_${pretty(n)}`),
    },
    {
      id: 'fig3',
      title: robot ? 'Fig. 3 — velocity errors e_u' : 'Velocity errors e_u = u − u_d',
      charts: group('e_u', (n) => `e_${pretty(n)}`),
    },
    {
      id: 'fig4',
      title: robot ? 'Fig. 4 — wheel torques τ' : 'Inputs τ',
      charts: group('tau', inputLabel),
    },
    { id: 'gains', title: 'Adaptive gains of the single-stage controller', charts: adaptive },
    {
      id: 'xi',
      title: '|ξ|, the norm of ξ = [e_u; e_q; ė_q]',
      charts: channels.has('xi_norm') ? [{ column: 'xi_norm', label: '|ξ|' }] : [],
    },
  ];
  return figures.filter((f) => f.charts.length);
}

/**
 * What the path figure draws of `run`: {x, y, heading} the channels of its pose and {xd, yd,
 * headingd} of its reference, and points [{name, x, y}] its declared points' channels; null
 * when the run recorded no planar pose.
 */
export function planarChannels(run) {
  const pose = modelOf(run)?.pose ?? (isRobot(run) ? ROBOT_POSE : null);
  const units = channelUnits(run);
  if (!pose || !units.has(`q.${pose.x}`) || !units.has(`q.${pose.y}`)) return null;
  const points = [];
  for (const c of units.keys()) {
    const m = c.match(/^point\.(.+)\.x$/);
    if (m && units.has(`point.${m[1]}.y`)) points.push({ name: m[1], x: c, y: `point.${m[1]}.y` });
  }
  const has = (c) => (units.has(c) ? c : null);
  return {
    x: `q.${pose.x}`,
    y: `q.${pose.y}`,
    heading: has(`q.${pose.heading}`),
    xd: has(`q_d.${pose.x}`),
    yd: has(`q_d.${pose.y}`),
    headingd: has(`q_d.${pose.heading}`),
    unit: units.get(`q.${pose.x}`) || 'm',
    points,
  };
}

/** Every channel `planarChannels` names, without the missing ones. */
export function planarColumns(p) {
  const points = p.points.flatMap((q) => [q.x, q.y]);
  return [p.x, p.y, p.heading, p.xd, p.yd, p.headingd, ...points].filter(Boolean);
}
