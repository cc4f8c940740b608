// What a TypeScript client of the API writes, against the types openapi-typescript generates
// from the served OpenAPI document (openapi_test.sh compiles it with tsc --strict). The lines
// marked as expected errors must fail to compile: the types are exact, not `any`.
import type { components, paths } from './openapi';

type Schemas = components['schemas'];
type Scenario = Schemas['Scenario'];

export const scenario: Scenario = {
  name: 'paper-cdc2022',
  plant: { type: 'wmr', m: 3, Ic: 5.625, friction: [0.05, 0.08, 0.065] },
  initial: { q: [2.5, -1.5, 0.5], qdot: [0, 0, 0.6] },
  reference: { type: 'circle', center: [0, 0], radius: 2, rate: 1 },
  disturbance: { enabled: false },
  controllers: [
    { type: 'single_stage', label: 'proposed', K: [14.5, 145], Tbar: 0.3 },
    { type: 'double_stage', knowledge: 'exact' },
  ],
  simulation: { duration: 4, integrator: 'rk4', dt: 1e-4 },
};

// @ts-expect-error plant.type is required
export const noPlantType: Scenario = { ...scenario, plant: { m: 3 } };
// @ts-expect-error unknown fields are refused
export const unknownField: Scenario = { ...scenario, colour: 'red' };
// @ts-expect-error a circle has no wavelength (each reference type has its own fields)
export const otherTypesField: Scenario = { ...scenario, reference: { type: 'circle', wavelength: 3 } };
// @ts-expect-error knowledge is nominal or exact
export const badEnum: Scenario = { ...scenario, controllers: [{ type: 'double_stage', knowledge: 'psychic' }] };
// @ts-expect-error the mass is a number
export const badType: Scenario = { ...scenario, plant: { type: 'wmr', m: 'heavy' } };
// @ts-expect-error integrators are dopri5 and rk4
export const badIntegrator: Scenario = { ...scenario, simulation: { integrator: 'euler' } };
// A plant described as data: by name (or inline), its parameters by name.
export const trailer: Scenario = {
  ...scenario,
  plant: { type: 'described', model: 'tractor-trailer', parameters: { m1: 2 } },
  nominal: { parameters: { R: 0.15 } },
  initial: { q: [2.5, -1.5, 0.5, 0.5], qdot: [0, 0, 0.6, 0] },
};
// @ts-expect-error a described plant's parameters are numbers
export const badParameter: Scenario = { ...scenario, plant: { type: 'described', model: 'tractor-trailer', parameters: { m1: 'heavy' } } };
// @ts-expect-error a described plant has no wmr fields
export const describedMass: Scenario = { ...scenario, plant: { type: 'described', model: 'tractor-trailer', m: 3 } };

type CreateRuns = paths['/api/runs']['post'];
type Job = CreateRuns['responses'][202]['content']['application/json'];
type Unprocessable = CreateRuns['responses'][422]['content']['application/problem+json'];
type Run = paths['/api/runs/{id}']['get']['responses'][200]['content']['application/json'];

export const firstRun = (job: Job): number => job.run_ids[0];
export const positionNorm = (run: Run): number | null => run.metrics?.table1.e_q ?? null;
export const holds = (run: Run): boolean | null | undefined => run.assumptions?.assumption2_holds;
export const mass = (run: Run): number | undefined => (run.scenario.plant.type === 'wmr' ? run.scenario.plant.m : undefined);
export const failedFields = (p: Unprocessable): string[] =>
  (p.errors ?? []).map((e) => ('pointer' in e ? e.pointer : e.parameter));
// @ts-expect-error POST /api/runs never answers 418
export type Teapot = CreateRuns['responses'][418];
// @ts-expect-error a run's status is one of six
export const badStatus: Run['status'] = 'done';
