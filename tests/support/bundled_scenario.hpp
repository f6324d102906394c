// A scenario shipped in host_sim/scenarios/, by name, for the tests that run one (the target
// defines VFORCE_SCENARIO_DIR). A file that does not load fails the test and gives the defaults.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "vforce/setup/scenario.hpp"

namespace vforce::sim::testing {

inline setup::Scenario bundled_scenario(const std::string& name) {
  const setup::ScenarioLoad load = setup::load_scenario_file(std::string(VFORCE_SCENARIO_DIR) + "/" + name + ".yaml");
  EXPECT_TRUE(load.scenario.has_value()) << name << ": " << load.error;
  return load.scenario.value_or(setup::Scenario{});
}

}  // namespace vforce::sim::testing
