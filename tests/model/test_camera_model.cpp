// The camera model's geometry, through CameraModel's public API only. Expected values are worked
// out by hand from x = c + (f·k/Z)·diag(1, −1)·Rot(θc)·(r − o) (plus distortion), not from the
// implementation's matrices.
#include "vforce/model/camera_model.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <limits>
#include <numbers>
#include <vector>

namespace vforce::model {
namespace {

// Projections are ~500 px values built from a handful of products: a few ulps (1e-13 px each).
constexpr double kRoundingTolPx = 1e-10;

// The customer's reference camera: f·k/Z = 0.012·1e5/1.2 = 1000 px/m, i.e. 1 px per mm.
CameraParams reference_camera(double rotation_rad) {
  CameraParams params;
  params.focal_length_m = 0.012;
  params.pixel_density_px_m = 1e5;
  params.depth_m = 1.2;
  params.rotation_rad = rotation_rad;
  params.principal_point_px = {320.0, 240.0};
  params.image_size_px = {640.0, 480.0};
  params.radial_k1 = 0.0;
  return params;
}

// The true camera of scenarios/paper.yaml: f·k/Z = 0.0138·1e5/1.2 = 1150 px/m.
CameraParams paper_true_camera() {
  CameraParams params = reference_camera(0.255);
  params.focal_length_m = 0.0138;
  return params;
}

SurfaceParams paper_true_surface() {
  SurfaceParams surface;
  surface.a_1_m = 1.32;
  surface.b_rad = 0.225;
  return surface;
}

Eigen::Vector2d surface_point_m(const SurfaceParams& surface, double r1_m) {
  return {r1_m, std::sin(surface.a_1_m * r1_m + surface.b_rad)};
}

// The paper's start: r1 = 0.20 on the true surface, seen at pixel (520, 199).
Eigen::Vector2d paper_start_point_m() {
  return surface_point_m(paper_true_surface(), 0.20);
}
const Eigen::Vector2d kPaperStartPixelPx{520.0, 199.0};

CameraModel paper_camera_model(const CameraParams& params) {
  return CameraModel(params,
                     CameraModel::offset_for(params, paper_start_point_m(), kPaperStartPixelPx));
}

// Undoes an undistorted projection: r = o + J⁻¹·(x − c), with J the constant linear map.
Eigen::Vector2d unproject_m(const CameraModel& camera, const Eigen::Vector2d& x_px) {
  const Eigen::Vector2d c_px(camera.params().principal_point_px[0],
                             camera.params().principal_point_px[1]);
  const Eigen::Matrix2d jacobian_px_m = camera.image_jacobian(camera.offset_m());
  return camera.offset_m() + jacobian_px_m.inverse() * (x_px - c_px);
}

double max_abs(const Eigen::Matrix2d& m) {
  return m.cwiseAbs().maxCoeff();
}

// ∂x/∂r by central differences. project is at most cubic in r, so the truncation error is
// h²/6·|x'''| ≲ 1e-10 px/m here and rounding is ~ε·|x|/h ≈ 1e-7 px/m: both far below 1e-6 relative
// of a ~1000 px/m Jacobian.
Eigen::Matrix2d central_difference_jacobian(const CameraModel& camera, const Eigen::Vector2d& r_m) {
  constexpr double kStepM = 1e-6;
  Eigen::Matrix2d jacobian_px_m;
  for (Eigen::Index axis = 0; axis < 2; ++axis) {
    const Eigen::Vector2d step_m = kStepM * Eigen::Vector2d::Unit(axis);
    jacobian_px_m.col(axis) =
        (camera.project(r_m + step_m) - camera.project(r_m - step_m)) / (2.0 * kStepM);
  }
  return jacobian_px_m;
}

TEST(CameraModel, OffsetPointMapsToPrincipalPoint) {
  const Eigen::Vector2d offset_m(0.31, -0.07);
  const CameraModel camera(reference_camera(0.3), offset_m);
  const Eigen::Vector2d x_px = camera.project(offset_m);
  EXPECT_NEAR(x_px.x(), 320.0, kRoundingTolPx);
  EXPECT_NEAR(x_px.y(), 240.0, kRoundingTolPx);
}

TEST(CameraModel, ReferenceCameraMovesOnePixelPerMillimetre) {
  const Eigen::Vector2d offset_m(0.25, 0.4);
  const CameraModel camera(reference_camera(0.0), offset_m);
  const Eigen::Vector2d along_r1_px = camera.project(offset_m + Eigen::Vector2d(1e-3, 0.0));
  EXPECT_NEAR(along_r1_px.x(), 321.0, kRoundingTolPx);
  EXPECT_NEAR(along_r1_px.y(), 240.0, kRoundingTolPx);
  // v points down the image while r2 points up the plane.
  const Eigen::Vector2d along_r2_px = camera.project(offset_m + Eigen::Vector2d(0.0, 1e-3));
  EXPECT_NEAR(along_r2_px.x(), 320.0, kRoundingTolPx);
  EXPECT_NEAR(along_r2_px.y(), 239.0, kRoundingTolPx);
}

TEST(CameraModel, RotatedCameraMatchesHandFormula) {
  const Eigen::Vector2d offset_m(0.1, 0.2);
  const CameraModel camera(reference_camera(0.3), offset_m);
  const double dr1_m = 0.02;
  const double dr2_m = -0.01;
  const Eigen::Vector2d x_px = camera.project(offset_m + Eigen::Vector2d(dr1_m, dr2_m));
  // u = c_u + 1000·(cos θ·Δr1 − sin θ·Δr2), v = c_v − 1000·(sin θ·Δr1 + cos θ·Δr2).
  const double c = std::cos(0.3);
  const double s = std::sin(0.3);
  EXPECT_NEAR(x_px.x(), 320.0 + 1000.0 * (c * dr1_m - s * dr2_m), kRoundingTolPx);
  EXPECT_NEAR(x_px.y(), 240.0 - 1000.0 * (s * dr1_m + c * dr2_m), kRoundingTolPx);
  // The same numbers evaluated once by hand (cos 0.3 = 0.955336…, sin 0.3 = 0.295520…).
  EXPECT_NEAR(x_px.x(), 342.06193184912553, 1e-9);
  EXPECT_NEAR(x_px.y(), 243.64296075802926, 1e-9);
}

TEST(CameraModel, PositiveRotationTurnsCounterClockwiseInThePlane) {
  // Rot(π/2)·(1, 0) = (0, 1): a step along r1 looks like a step along r2, i.e. up the image.
  const Eigen::Vector2d offset_m(0.0, 0.0);
  const CameraModel camera(reference_camera(std::numbers::pi / 2.0), offset_m);
  const Eigen::Vector2d x_px = camera.project(Eigen::Vector2d(2e-3, 0.0));
  EXPECT_NEAR(x_px.x(), 320.0, kRoundingTolPx);
  EXPECT_NEAR(x_px.y(), 238.0, kRoundingTolPx);
}

TEST(CameraModel, ScaleIsFocalLengthTimesPixelDensityOverDepth) {
  CameraParams params = paper_true_camera();
  params.rotation_rad = 0.0;
  const Eigen::Vector2d offset_m(0.0, 0.0);
  const CameraModel camera(params, offset_m);
  // 0.0138 m · 1e5 px/m / 1.2 m = 1150 px/m.
  const Eigen::Vector2d x_px = camera.project(Eigen::Vector2d(0.1, -0.05));
  EXPECT_NEAR(x_px.x(), 320.0 + 115.0, kRoundingTolPx);
  EXPECT_NEAR(x_px.y(), 240.0 + 57.5, kRoundingTolPx);
}

TEST(CameraModel, RadialDistortionMatchesHandValue) {
  CameraParams params = reference_camera(0.0);
  params.radial_k1 = 0.05;
  const Eigen::Vector2d offset_m(0.0, 0.0);
  const CameraModel camera(params, offset_m);
  // Linear image: 100 px right of c. ρ = 100 / (f·k = 1200 px) → 1 + k1·ρ² = 1 + 0.05/144. The
  // normalisation is by f·k, not by f·k/Z (which would give 1 + 0.05/100).
  const Eigen::Vector2d x_px = camera.project(Eigen::Vector2d(0.1, 0.0));
  EXPECT_NEAR(x_px.x(), 320.0 + 100.0 * (1.0 + 0.05 / 144.0), kRoundingTolPx);
  EXPECT_NEAR(x_px.y(), 240.0, kRoundingTolPx);
  // Off-axis: the displacement is scaled radially, both components by the same factor.
  const Eigen::Vector2d diagonal_px = camera.project(Eigen::Vector2d(0.06, -0.08));
  const double factor = 1.0 + 0.05 * (100.0 * 100.0) / (1200.0 * 1200.0);
  EXPECT_NEAR(diagonal_px.x(), 320.0 + 60.0 * factor, kRoundingTolPx);
  EXPECT_NEAR(diagonal_px.y(), 240.0 + 80.0 * factor, kRoundingTolPx);
}

TEST(CameraModel, OffsetForPutsPaperStartPointOnStartPixel) {
  const CameraModel camera = paper_camera_model(paper_true_camera());
  const Eigen::Vector2d x_px = camera.project(paper_start_point_m());
  EXPECT_NEAR(x_px.x(), 520.0, 1e-9);
  EXPECT_NEAR(x_px.y(), 199.0, 1e-9);
}

TEST(CameraModel, OffsetForInvertsRadialDistortion) {
  const std::vector<Eigen::Vector2d> pixels_px{
      {520.0, 199.0}, {320.0, 240.0}, {5.0, 470.0}, {639.0, 1.0}, {100.0, 240.0}};
  for (const double k1 : {0.05, -0.05, 0.2}) {
    CameraParams params = paper_true_camera();
    params.radial_k1 = k1;
    for (const Eigen::Vector2d& pixel_px : pixels_px) {
      SCOPED_TRACE(testing::Message() << "k1 = " << k1 << ", pixel = " << pixel_px.transpose());
      const Eigen::Vector2d point_m = paper_start_point_m();
      const CameraModel camera(params, CameraModel::offset_for(params, point_m, pixel_px));
      const Eigen::Vector2d x_px = camera.project(point_m);
      EXPECT_NEAR(x_px.x(), pixel_px.x(), kRoundingTolPx);
      EXPECT_NEAR(x_px.y(), pixel_px.y(), kRoundingTolPx);
    }
  }
}

TEST(CameraModel, OffsetForDependsOnDistortion) {
  // Guards the test above against an offset_for that ignores k1 while project ignores it too:
  // the distorted and undistorted offsets for a corner pixel must differ.
  CameraParams distorted = paper_true_camera();
  distorted.radial_k1 = 0.05;
  const Eigen::Vector2d pixel_px(5.0, 470.0);
  const Eigen::Vector2d plain_m =
      CameraModel::offset_for(paper_true_camera(), paper_start_point_m(), pixel_px);
  const Eigen::Vector2d distorted_m =
      CameraModel::offset_for(distorted, paper_start_point_m(), pixel_px);
  // ρ ≈ 386 px / 1380 px, so k1·ρ² ≈ 4e-3 of a ~0.34 m displacement: ~1 mm.
  EXPECT_GT((plain_m - distorted_m).norm(), 5e-4);
}

TEST(CameraModel, UndistortedJacobianIsTheLinearMap) {
  const CameraParams params = paper_true_camera();
  const CameraModel camera = paper_camera_model(params);
  const double c = std::cos(0.255);
  const double s = std::sin(0.255);
  Eigen::Matrix2d expected_px_m;
  expected_px_m << 1150.0 * c, -1150.0 * s, -1150.0 * s, -1150.0 * c;
  const Eigen::Matrix2d jacobian_px_m = camera.image_jacobian(paper_start_point_m());
  EXPECT_LE(max_abs(jacobian_px_m - expected_px_m), 1e-12 * max_abs(expected_px_m));
}

TEST(CameraModel, ImageJacobianMatchesCentralDifferences) {
  const std::vector<Eigen::Vector2d> points_m{
      paper_start_point_m(), {0.05, 0.35}, {0.45, 0.75}, {-0.10, 0.10}, {0.30, 0.20}};
  for (const double k1 : {0.0, 0.05, -0.05}) {
    CameraParams params = paper_true_camera();
    params.radial_k1 = k1;
    const CameraModel camera = paper_camera_model(params);
    for (const Eigen::Vector2d& r_m : points_m) {
      SCOPED_TRACE(testing::Message() << "k1 = " << k1 << ", r = " << r_m.transpose());
      const Eigen::Matrix2d analytic_px_m = camera.image_jacobian(r_m);
      const Eigen::Matrix2d numeric_px_m = central_difference_jacobian(camera, r_m);
      EXPECT_LE(max_abs(analytic_px_m - numeric_px_m), 1e-6 * max_abs(numeric_px_m));
    }
  }
}

TEST(CameraModel, DistortedJacobianDiffersFromLinearMapOffCentre) {
  // Without this, a Jacobian that ignored k1 would pass the central-difference test only if
  // project ignored k1 too; with k1 = 0.05 at ~300 px from c the chain-rule term is ~1e-2.
  CameraParams params = paper_true_camera();
  const Eigen::Matrix2d linear_px_m =
      paper_camera_model(params).image_jacobian(paper_start_point_m());
  params.radial_k1 = 0.05;
  const Eigen::Matrix2d distorted_px_m =
      paper_camera_model(params).image_jacobian(Eigen::Vector2d(0.45, 0.75));
  EXPECT_GT(max_abs(distorted_px_m - linear_px_m), 1e-3 * max_abs(linear_px_m));
}

TEST(CameraModel, InImageIsHalfOpenOnEveryEdge) {
  const CameraModel camera(reference_camera(0.0), Eigen::Vector2d::Zero());
  const double before_zero = -std::numeric_limits<double>::denorm_min();
  EXPECT_TRUE(camera.in_image(Eigen::Vector2d(0.0, 0.0)));
  EXPECT_TRUE(camera.in_image(Eigen::Vector2d(std::nextafter(640.0, 0.0), 240.0)));
  EXPECT_TRUE(camera.in_image(Eigen::Vector2d(320.0, std::nextafter(480.0, 0.0))));
  EXPECT_FALSE(camera.in_image(Eigen::Vector2d(before_zero, 240.0)));  // left
  EXPECT_FALSE(camera.in_image(Eigen::Vector2d(640.0, 240.0)));        // right: u == width
  EXPECT_FALSE(camera.in_image(Eigen::Vector2d(320.0, before_zero)));  // top
  EXPECT_FALSE(camera.in_image(Eigen::Vector2d(320.0, 480.0)));        // bottom: v == height
}

TEST(CameraModel, ProjectedPointsBeyondEachEdgeAreNotVisible) {
  // θc = 0 reference camera, o at the image centre: 1 px per mm, v down.
  const Eigen::Vector2d offset_m(0.0, 0.0);
  const CameraModel camera(reference_camera(0.0), offset_m);
  EXPECT_TRUE(camera.in_image(camera.project(Eigen::Vector2d(0.0, 0.0))));
  // Half a pixel beyond each edge, so rounding cannot decide the outcome.
  EXPECT_FALSE(camera.in_image(camera.project(Eigen::Vector2d(-0.3205, 0.0))));  // u = −0.5
  EXPECT_FALSE(camera.in_image(camera.project(Eigen::Vector2d(0.3205, 0.0))));   // u = 640.5
  EXPECT_FALSE(camera.in_image(camera.project(Eigen::Vector2d(0.0, 0.2405))));   // v = −0.5
  EXPECT_FALSE(camera.in_image(camera.project(Eigen::Vector2d(0.0, -0.2405))));  // v = 480.5
  // Half a pixel inside the far corners.
  EXPECT_TRUE(camera.in_image(camera.project(Eigen::Vector2d(0.3195, -0.2395))));
  EXPECT_TRUE(camera.in_image(camera.project(Eigen::Vector2d(-0.3195, 0.2395))));
}

TEST(ImagePath, VerticesLieOnTheProjectedSurface) {
  const CameraModel camera = paper_camera_model(paper_true_camera());
  const SurfaceParams surface = paper_true_surface();
  const std::vector<Eigen::Vector2d> path_px = image_path_px(camera, surface, {0.0, 0.6}, 1e-3);
  ASSERT_GT(path_px.size(), 100u);
  for (const Eigen::Vector2d& x_px : path_px) {
    const Eigen::Vector2d r_m = unproject_m(camera, x_px);
    // Ψ(r) = sin(a·r1 + b) − r2; back-projection of a ~1e-13 px rounding is ~1e-16 m.
    EXPECT_NEAR(std::sin(surface.a_1_m * r_m.x() + surface.b_rad) - r_m.y(), 0.0, 1e-12);
    // On the sampling grid r1 = i·1 mm.
    EXPECT_NEAR(r_m.x() * 1e3, std::round(r_m.x() * 1e3), 1e-9);
  }
}

TEST(ImagePath, ChordsStayWithinTheChordBoundOfTheProjectedCurve) {
  const CameraModel camera = paper_camera_model(paper_true_camera());
  const SurfaceParams surface = paper_true_surface();
  constexpr double kSpacingM = 1e-3;
  const std::vector<Eigen::Vector2d> path_px =
      image_path_px(camera, surface, {0.0, 0.6}, kSpacingM);
  ASSERT_GT(path_px.size(), 100u);
  // The image curve is x(r1) = c + L·((r1, sin(a·r1 + b)) − o), so |x''| = 1150·a²·|sin| ≤ 1150·a²
  // px/m², and a chord's midpoint lies within h²/8·max|x''| of the curve:
  // 1e-6/8 · 1150 · 1.32² = 2.505e-4 px for h = 1 mm.
  const double chord_bound_px =
      kSpacingM * kSpacingM / 8.0 * 1150.0 * surface.a_1_m * surface.a_1_m;
  // The curve is stood in for by a 100-segment polyline between the two vertices, whose own chord
  // error is 1/100² of the bound.
  constexpr int kDenseSegments = 100;
  const double tolerance_px = chord_bound_px * (1.0 + 1.0 / (kDenseSegments * kDenseSegments));
  double worst_px = 0.0;
  for (std::size_t i = 0; i + 1 < path_px.size(); ++i) {
    const Eigen::Vector2d midpoint_px = 0.5 * (path_px[i] + path_px[i + 1]);
    const double r1_start_m = unproject_m(camera, path_px[i]).x();
    const double r1_end_m = unproject_m(camera, path_px[i + 1]).x();
    ASSERT_NEAR(r1_end_m - r1_start_m, kSpacingM, 1e-12);
    double distance_px = std::numeric_limits<double>::infinity();
    Eigen::Vector2d previous_px = camera.project(surface_point_m(surface, r1_start_m));
    for (int k = 1; k <= kDenseSegments; ++k) {
      const double r1_m = r1_start_m + (r1_end_m - r1_start_m) * k / kDenseSegments;
      const Eigen::Vector2d next_px = camera.project(surface_point_m(surface, r1_m));
      // Distance from the midpoint to the dense segment [previous, next].
      const Eigen::Vector2d segment_px = next_px - previous_px;
      const double along = std::clamp(
          (midpoint_px - previous_px).dot(segment_px) / segment_px.squaredNorm(), 0.0, 1.0);
      distance_px =
          std::min(distance_px, (midpoint_px - (previous_px + along * segment_px)).norm());
      previous_px = next_px;
    }
    EXPECT_LE(distance_px, tolerance_px) << "chord " << i;
    worst_px = std::max(worst_px, distance_px);
  }
  // The bound is a real bound, not a loose one: the worst chord uses a good part of it.
  EXPECT_GT(worst_px, 0.25 * chord_bound_px);
}

TEST(ImagePath, IsOrderedAndKeepsExactlyTheInImageSamples) {
  const CameraModel camera = paper_camera_model(paper_true_camera());
  const SurfaceParams surface = paper_true_surface();
  // Over r1 ∈ [−2, 2] the projected curve spans ~4600 px: most of it is outside the 640×480 image.
  const std::vector<Eigen::Vector2d> path_px = image_path_px(camera, surface, {-2.0, 2.0}, 1e-3);
  std::vector<Eigen::Vector2d> expected_px;
  for (int i = 0; i <= 4000; ++i) {
    const Eigen::Vector2d x_px = camera.project(surface_point_m(surface, -2.0 + i * 1e-3));
    if (camera.in_image(x_px)) {
      expected_px.push_back(x_px);
    }
  }
  ASSERT_GT(expected_px.size(), 100u);
  ASSERT_LT(expected_px.size(), 4001u);
  ASSERT_EQ(path_px.size(), expected_px.size());
  for (std::size_t i = 0; i < path_px.size(); ++i) {
    EXPECT_TRUE(camera.in_image(path_px[i])) << i;
    EXPECT_NEAR((path_px[i] - expected_px[i]).norm(), 0.0, kRoundingTolPx) << i;
    if (i > 0) {
      EXPECT_GT(unproject_m(camera, path_px[i]).x(), unproject_m(camera, path_px[i - 1]).x()) << i;
    }
  }
}

TEST(ImagePath, IncludesTheEndPointDespiteRounding) {
  // A far camera (Z = 12 m: 100 px/m) sees the whole of r1 ∈ [0, 0.6], so nothing is clipped.
  CameraParams params = reference_camera(0.0);
  params.depth_m = 12.0;
  const CameraModel camera(params, Eigen::Vector2d(0.3, 0.7));
  const SurfaceParams surface = paper_true_surface();
  // 3 · 0.1 = 0.30000000000000004 > 0.3: still the end point.
  const std::vector<Eigen::Vector2d> coarse_px = image_path_px(camera, surface, {0.0, 0.3}, 0.1);
  ASSERT_EQ(coarse_px.size(), 4u);
  EXPECT_NEAR(unproject_m(camera, coarse_px.back()).x(), 0.3, 1e-12);
  const std::vector<Eigen::Vector2d> fine_px = image_path_px(camera, surface, {0.0, 0.6}, 1e-3);
  ASSERT_EQ(fine_px.size(), 601u);
  EXPECT_NEAR(unproject_m(camera, fine_px.front()).x(), 0.0, 1e-12);
  EXPECT_NEAR(unproject_m(camera, fine_px.back()).x(), 0.6, 1e-12);
  // A range that stops short of a grid point by more than the tolerance does not round up.
  EXPECT_EQ(image_path_px(camera, surface, {0.0, 0.6 - 1e-9}, 1e-3).size(), 600u);
}

}  // namespace
}  // namespace vforce::model
