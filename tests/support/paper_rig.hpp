// The paper scenario's true rig, for tests that need physical numbers without a scenario file.
#pragma once

#include "vforce/model/rig_params.hpp"

namespace vforce::sim::testing {

inline model::ArmParams paper_true_arm() {
  model::ArmParams arm;
  arm.link1_length_m = 0.55;
  arm.link2_length_m = 0.405;
  arm.link1_mass_kg = 3.0;
  arm.link2_mass_kg = 2.4;
  return arm;
}

inline model::SurfaceParams paper_true_surface() { return {1.32, 0.225}; }

}  // namespace vforce::sim::testing
