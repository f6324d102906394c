#include "vforce/setup/path_extent.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>

namespace vforce::setup {

std::string path_extent_error(const Scenario& scenario,
                              const std::vector<Eigen::Vector2d>& path_px) {
  if (path_px.size() < 2) return "";
  const auto [lowest, highest] = std::minmax_element(
      path_px.begin(), path_px.end(),
      [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a(0) < b(0); });
  const double u_min_px = (*lowest)(0);
  const double u_max_px = (*highest)(0);
  const TaskParams& t = scenario.task;
  const bool laps = has_laps(t);
  const double omega_rad_s = laps ? 2.0 * std::numbers::pi / t.xd_lap_period_s : 0.0;
  const double amplitude_px = laps ? t.xd_lap_amplitude_px : 0.0;
  const double step_s = std::min(t.control_period_s, 1e-3);
  const auto steps = static_cast<std::int64_t>(std::ceil(t.duration_s / step_s));
  for (std::int64_t k = 0; k <= steps; ++k) {
    const double t_s = std::min(static_cast<double>(k) * step_s, t.duration_s);
    const double u_px = t.start_pixel_px[0] + t.xd_rate_px_s * t_s +
                        amplitude_px * (1.0 - std::cos(omega_rad_s * t_s));
    if (u_px >= u_min_px && u_px <= u_max_px) continue;
    char text[512];
    std::snprintf(
        text, sizeof text,
        "task.duration_s = %g: the desired image feature leaves the image path at t = %.3f s "
        "(u_d = %.2f px; the path the true camera sees of the surface over "
        "task.image_path_r1_range_m spans u = %.2f ... %.2f px, ending where it leaves the "
        "range or the image): shorten the task or change task.xd_* / task.start_pixel_px",
        t.duration_s, t_s, u_px, u_min_px, u_max_px);
    return text;
  }
  return "";
}

}  // namespace vforce::setup
