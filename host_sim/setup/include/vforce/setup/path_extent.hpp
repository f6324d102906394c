// Whether the task's x_d(t) stays on the desired image path for the whole scenario. The firmware's
// task stops, named (TickStatus::kPathEnded), at the first tick whose x_d lies beyond the path;
// the host refuses such a scenario before it runs, saying when and where x_d would leave it.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "vforce/setup/scenario.hpp"

namespace vforce::setup {

// "" when u_d(t) of task.xd_* stays within the path's u range over [0, task.duration_s] (checked
// at every control tick, or every millisecond when the period is longer); otherwise the error,
// naming the keys. An empty path is left to the task's own set-up check.
[[nodiscard]] std::string path_extent_error(const Scenario& scenario,
                                            const std::vector<Eigen::Vector2d>& path_px);

}  // namespace vforce::setup
