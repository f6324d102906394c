#include "vforce/model/camera_model.hpp"

#include <cmath>
#include <cstdint>

namespace vforce::model {
namespace {

// Newton on the radial factor stops well before this; the cap only bounds a pathological k1.
constexpr int kMaxNewtonIterations = 50;
// Sampling tolerance for the path's end point: r0 + i·spacing may land a few ulps past r1_max.
constexpr double kPathEndToleranceM = 1e-12;

Eigen::Vector2d principal_point_px(const CameraParams& params) {
  return {params.principal_point_px[0], params.principal_point_px[1]};
}

// f·k is the focal length in pixels: the unit of the normalised radius ρ.
double focal_length_px(const CameraParams& params) {
  return params.focal_length_m * params.pixel_density_px_m;
}

// diag(1, −1)·Rot(θc): the v axis points down, hence the flipped second row. It is a reflection,
// so it is its own inverse, which offset_for uses to invert the map without a matrix inverse.
Eigen::Matrix2d reflected_rotation(const CameraParams& params) {
  const double c = std::cos(params.rotation_rad);
  const double s = std::sin(params.rotation_rad);
  Eigen::Matrix2d map;
  map << c, -s, -s, -c;
  return map;
}

// (f·k/Z)·diag(1, −1)·Rot(θc) [px/m].
Eigen::Matrix2d linear_map_px_m(const CameraParams& params) {
  return (focal_length_px(params) / params.depth_m) * reflected_rotation(params);
}

// The inverse of linear_map_px_m [m/px].
Eigen::Matrix2d inverse_linear_map_m_px(const CameraParams& params) {
  return (params.depth_m / focal_length_px(params)) * reflected_rotation(params);
}

// k1/(f·k)²: the radial factor is 1 + k1·ρ² = 1 + this·|d|² for a displacement d [px] from c.
double distortion_px2(const CameraParams& params) {
  const double focal_px = focal_length_px(params);
  return params.radial_k1 / (focal_px * focal_px);
}

// Solves s·(1 + η·s²) = 1 for the undistorted-to-distorted length ratio s, where η = k1·ρd² is
// the distortion at the *distorted* radius. From s = 1 Newton approaches the root monotonically
// for either sign of k1, because the residual there (η) and the curvature (6η·s) share a sign; that
// holds wherever the distortion is still monotonic (1 + 3η·s² > 0), which a usable lens satisfies.
double undistort_ratio(double eta) {
  double ratio = 1.0;
  for (int i = 0; i < kMaxNewtonIterations; ++i) {
    const double residual = ratio * (1.0 + eta * ratio * ratio) - 1.0;
    const double slope = 1.0 + 3.0 * eta * ratio * ratio;
    const double step = residual / slope;
    ratio -= step;
    // Quadratic convergence: once a step is this small the remaining error is below an ulp.
    if (std::abs(step) <= 1e-12) {
      break;
    }
  }
  return ratio;
}

}  // namespace

CameraModel::CameraModel(const CameraParams& params, const Eigen::Vector2d& offset_m)
    : params_(params), offset_m_(offset_m), linear_px_m_(linear_map_px_m(params)) {}

Eigen::Vector2d CameraModel::offset_for(const CameraParams& params, const Eigen::Vector2d& point_m,
                                        const Eigen::Vector2d& pixel_px) {
  const Eigen::Vector2d distorted_px = pixel_px - principal_point_px(params);
  // The radial distortion only scales d, so the undistorted displacement is parallel to the
  // distorted one and the inversion reduces to one scalar equation.
  Eigen::Vector2d undistorted_px = distorted_px;
  if (params.radial_k1 != 0.0) {
    undistorted_px *= undistort_ratio(distortion_px2(params) * distorted_px.squaredNorm());
  }
  return point_m - inverse_linear_map_m_px(params) * undistorted_px;
}

Eigen::Vector2d CameraModel::project(const Eigen::Vector2d& r_m) const {
  const Eigen::Vector2d linear_px = linear_px_m_ * (r_m - offset_m_);
  const double radial_factor = 1.0 + distortion_px2(params_) * linear_px.squaredNorm();
  return principal_point_px(params_) + radial_factor * linear_px;
}

Eigen::Matrix2d CameraModel::image_jacobian(const Eigen::Vector2d& r_m) const {
  if (params_.radial_k1 == 0.0) {
    return linear_px_m_;
  }
  // x = c + d·(1 + q·|d|²) with d = L·(r − o): ∂x/∂d = (1 + q·|d|²)·I + 2q·d·dᵀ, then ·L.
  const Eigen::Vector2d linear_px = linear_px_m_ * (r_m - offset_m_);
  const double q_1_px2 = distortion_px2(params_);
  const Eigen::Matrix2d distortion_jacobian =
      (1.0 + q_1_px2 * linear_px.squaredNorm()) * Eigen::Matrix2d::Identity() +
      2.0 * q_1_px2 * linear_px * linear_px.transpose();
  return distortion_jacobian * linear_px_m_;
}

bool CameraModel::in_image(const Eigen::Vector2d& x_px) const {
  return x_px.x() >= 0.0 && x_px.x() < params_.image_size_px[0] && x_px.y() >= 0.0 &&
         x_px.y() < params_.image_size_px[1];
}

std::vector<Eigen::Vector2d> image_path_px(const CameraModel& camera, const SurfaceParams& surface,
                                           const std::array<double, 2>& r1_range_m,
                                           double spacing_m) {
  std::vector<Eigen::Vector2d> path_px;
  const double start_m = r1_range_m[0];
  const double end_m = r1_range_m[1];
  if (!(spacing_m > 0.0) || !(end_m + kPathEndToleranceM >= start_m)) {
    return path_px;
  }
  // An integer sample index keeps r1 = r0 + i·spacing free of accumulated rounding.
  const auto last_index =
      static_cast<std::int64_t>(std::floor((end_m - start_m + kPathEndToleranceM) / spacing_m));
  path_px.reserve(static_cast<std::size_t>(last_index + 1));
  for (std::int64_t i = 0; i <= last_index; ++i) {
    const double r1_m = start_m + static_cast<double>(i) * spacing_m;
    if (r1_m > end_m + kPathEndToleranceM) {
      break;  // the floor() above rounded up by an ulp
    }
    const Eigen::Vector2d r_m(r1_m, std::sin(surface.a_1_m * r1_m + surface.b_rad));
    const Eigen::Vector2d x_px = camera.project(r_m);
    if (camera.in_image(x_px)) {
      path_px.push_back(x_px);
    }
  }
  return path_px;
}

}  // namespace vforce::model
