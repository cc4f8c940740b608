// Documents more than one browser test submits, in one place.

/**
 * A tuning ("optimize") of the paper's gains K_1 (single-stage, log scale in [1, 200]) and k_1
 * (double-stage, log scale in [0.04, 10]) by Subplex from seed 2, over a robot mass drawn
 * uniformly within +-20 % of the base's; `design` adds to or overrides the design (evaluations,
 * inner and validation samples, objective: by default e_q's Table I norm).
 */
export function paperTuning(name, base, design) {
  return {
    name,
    base,
    design: {
      type: 'optimize',
      algorithm: 'sbplx',
      seed: 2,
      objective: [{ metric: 'e_q.table_norm' }],
      ...design,
    },
    parameters: [
      { pointer: '/controllers/0/K/0', min: 1, max: 200, scale: 'log' },
      { pointer: '/controllers/1/k/0', min: 0.04, max: 10, scale: 'log' },
      {
        pointer: '/plant/m',
        relative_to: '/plant/m',
        distribution: { type: 'uniform', min: 0.8, max: 1.2 },
      },
    ],
  };
}
