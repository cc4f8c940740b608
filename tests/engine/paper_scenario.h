#pragma once
// The paper's Section V scenario as structs: the defaults of engine/scenario.h are the paper's
// values, so the scenario is the defaults with both controllers.
#include "engine/scenario/scenario.h"

namespace nonholo {

inline Scenario PaperScenario() {
  Scenario s;
  s.name = "paper-cdc2022";
  s.controllers = {{"proposed single-stage", SingleStageConfig{}},
                   {"Fierro-Lewis double-stage", DoubleStageConfig{}}};
  return s;
}

}  // namespace nonholo
