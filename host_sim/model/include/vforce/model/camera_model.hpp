// The virtual camera's geometry: the pinhole model of the rig, radial distortion, image bounds, and
// the desired image path as the camera sees the true surface.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "vforce/model/rig_params.hpp"

namespace vforce::model {

class CameraModel {
 public:
  // offset_m is o in x = c + (f·k/Z)·diag(1, −1)·Rot(θc)·(r − o).
  CameraModel(const CameraParams& params, const Eigen::Vector2d& offset_m);

  // The offset o that makes point_m project (after distortion) exactly onto pixel_px.
  [[nodiscard]] static Eigen::Vector2d offset_for(const CameraParams& params,
                                                  const Eigen::Vector2d& point_m,
                                                  const Eigen::Vector2d& pixel_px);

  // Image feature [px] of a point r [m] in the arm's plane (with distortion, no noise).
  [[nodiscard]] Eigen::Vector2d project(const Eigen::Vector2d& r_m) const;
  // ∂x/∂r [px/m] at r, distortion included.
  [[nodiscard]] Eigen::Matrix2d image_jacobian(const Eigen::Vector2d& r_m) const;
  // 0 ≤ u < width and 0 ≤ v < height.
  [[nodiscard]] bool in_image(const Eigen::Vector2d& x_px) const;

  [[nodiscard]] const CameraParams& params() const { return params_; }
  [[nodiscard]] const Eigen::Vector2d& offset_m() const { return offset_m_; }

 private:
  CameraParams params_;
  Eigen::Vector2d offset_m_;
  Eigen::Matrix2d linear_px_m_;  // (f·k/Z)·diag(1, −1)·Rot(θc)
};

// The true surface Ψ = 0 as the camera sees it: points r = (r1, sin(a·r1 + b)) for r1 sampled
// every spacing_m over r1_range_m, projected; only points inside the image are kept, in order of
// increasing r1. The controller gets the path only in this form.
[[nodiscard]] std::vector<Eigen::Vector2d> image_path_px(const CameraModel& camera,
                                                         const SurfaceParams& surface,
                                                         const std::array<double, 2>& r1_range_m,
                                                         double spacing_m);

}  // namespace vforce::model
