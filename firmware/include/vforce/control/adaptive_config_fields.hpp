// Every field of AdaptiveConfig by its key, for code that must treat all of them alike: the
// conversion between scalar types (a board running float from a configuration written in double)
// and vforce-record, which writes a configuration out as C++. One list, so the two cannot
// disagree; a field added to AdaptiveConfig is added here.
#pragma once

#include <Eigen/Core>
#include <type_traits>

#include "vforce/control/adaptive_config.hpp"

namespace vforce::control {

// Calls visit(key, field_of_a, field_of_b) for every field, a and b being configurations of any
// scalar types (or the same one twice). Bounds are visited as their two scalars.
template <typename ConfigA, typename ConfigB, typename Visitor>
void visit_config_fields(ConfigA& a, ConfigB& b, Visitor&& visit) {
  visit("alpha", a.alpha, b.alpha);
  visit("beta", a.beta, b.beta);
  visit("gamma", a.gamma, b.gamma);
  visit("kappa", a.kappa, b.kappa);
  visit("kp", a.kp, b.kp);
  visit("kv", a.kv, b.kv);
  visit("k1", a.k1, b.k1);
  visit("k2", a.k2, b.k2);
  visit("k3", a.k3, b.k3);
  visit("k4", a.k4, b.k4);
  visit("l_d", a.l_d, b.l_d);
  visit("l_m", a.l_m, b.l_m);
  visit("l_x", a.l_x, b.l_x);
  visit("l_f", a.l_f, b.l_f);
  visit("leakage_target", a.leakage_target, b.leakage_target);
  visit("update_direction", a.update_direction, b.update_direction);
  visit("km_bar", a.km_bar, b.km_bar);
  visit("kf", a.kf, b.kf);
  visit("switching", a.switching, b.switching);
  visit("switching_boundary", a.switching_boundary, b.switching_boundary);
  visit("rotation", a.rotation, b.rotation);
  visit("rotation_boundary", a.rotation_boundary, b.rotation_boundary);
  visit("rbf_grid", a.rbf_grid, b.rbf_grid);
  visit("rbf_lower_rad", a.rbf_lower_rad, b.rbf_lower_rad);
  visit("rbf_upper_rad", a.rbf_upper_rad, b.rbf_upper_rad);
  visit("rbf_width", a.rbf_width, b.rbf_width);
  visit("bounds_m.lower", a.bounds_m.lower, b.bounds_m.lower);
  visit("bounds_m.upper", a.bounds_m.upper, b.bounds_m.upper);
  visit("bounds_x.lower", a.bounds_x.lower, b.bounds_x.lower);
  visit("bounds_x.upper", a.bounds_x.upper, b.bounds_x.upper);
  visit("bounds_f.lower", a.bounds_f.lower, b.bounds_f.lower);
  visit("bounds_f.upper", a.bounds_f.upper, b.bounds_f.upper);
  visit("bounds_d.lower", a.bounds_d.lower, b.bounds_d.lower);
  visit("bounds_d.upper", a.bounds_d.upper, b.bounds_d.upper);
  visit("ddq_r_filter_hz", a.ddq_r_filter_hz, b.ddq_r_filter_hz);
  visit("feature_max_age_ns", a.feature_max_age_ns, b.feature_max_age_ns);
  visit("dt_max_s", a.dt_max_s, b.dt_max_s);
  visit("torque_limit_nm", a.torque_limit_nm, b.torque_limit_nm);
  visit("singularity_threshold", a.singularity_threshold, b.singularity_threshold);
}

// The configuration in another scalar type, each value rounded to it.
template <typename To, typename From, int Joints, int Features>
[[nodiscard]] AdaptiveConfig<To, Joints, Features> config_cast(const AdaptiveConfig<From, Joints, Features>& from) {
  AdaptiveConfig<To, Joints, Features> to;
  visit_config_fields(to, from, [](const char*, auto& out, const auto& in) {
    using Out = std::remove_reference_t<decltype(out)>;
    if constexpr (std::is_base_of_v<Eigen::MatrixBase<Out>, Out>) {
      out = in.template cast<typename Out::Scalar>();
    } else {
      out = static_cast<Out>(in);
    }
  });
  return to;
}

}  // namespace vforce::control
