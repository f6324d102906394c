// The desired image trajectory (ImagePathTrajectory), in float and in double: every error of load()
// and sample(), what a failed call leaves behind, and the statuses' names.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstddef>
#include <limits>
#include <vector>

#include "image_trajectory_fixture.hpp"
#include "vforce/control/image_trajectory.hpp"

namespace vforce::control {
namespace {

using namespace testing;  // the smooth path, the bounds and the fixture: image_trajectory_fixture.hpp
TYPED_TEST_SUITE(ImageTrajectoryTest, Scalars);

TYPED_TEST(ImageTrajectoryTest, SampleBeforeLoadIsNotLoadedAndZero) {
  using S = TypeParam;
  typename TestFixture::Sample out;
  this->prefill(out);
  this->traj_.set_speed_profile(S(520), S(5));
  EXPECT_FALSE(this->traj_.is_loaded());
  EXPECT_EQ(this->traj_.size(), 0U);
  EXPECT_EQ(this->traj_.sample(S(1), out), TrajectoryStatus::kNotLoaded);
  this->expect_all_zero(out);
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsTooFewPoints) {
  using S = TypeParam;
  const Vec2<S> one[] = {Vec2<S>(S(1), S(2))};
  EXPECT_EQ(this->traj_.load(one, 0), TrajectoryStatus::kTooFewPoints);
  EXPECT_EQ(this->traj_.load(one, 1), TrajectoryStatus::kTooFewPoints);
  EXPECT_EQ(this->traj_.load(nullptr, 5), TrajectoryStatus::kTooFewPoints);
  EXPECT_FALSE(this->traj_.is_loaded());
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsTooManyPointsAndAcceptsExactlyCapacity) {
  using S = TypeParam;
  std::vector<Vec2<S>> points;
  for (std::size_t i = 0; i <= kCapacity; ++i) {
    points.emplace_back(static_cast<S>(i), S(0));
  }
  EXPECT_EQ(this->traj_.load(points.data(), kCapacity + 1), TrajectoryStatus::kTooManyPoints);
  EXPECT_FALSE(this->traj_.is_loaded());
  EXPECT_EQ(this->traj_.load(points.data(), kCapacity), TrajectoryStatus::kOk);
  EXPECT_EQ(this->traj_.size(), kCapacity);
  EXPECT_EQ(this->traj_.u_max_px(), static_cast<S>(kCapacity - 1));
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsNonFinitePoints) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  const std::vector<Vec2<S>> good = smooth_path<S>();
  struct Case {
    std::size_t index;
    int axis;
    S value;
  };
  const Case cases[] = {{0, 0, -inf}, {150, 0, nan}, {150, 1, nan}, {kSmoothCount - 1, 1, inf}};
  for (const Case& c : cases) {
    std::vector<Vec2<S>> points = good;
    points[c.index](c.axis) = c.value;
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNonFinite)
        << "point " << c.index << " axis " << c.axis;
    EXPECT_FALSE(this->traj_.is_loaded());
  }
  // Finite coordinates whose difference overflows (v jumps by more than the largest Scalar).
  const S big = std::numeric_limits<S>::max();
  const Vec2<S> overflowing[] = {Vec2<S>(S(0), -big), Vec2<S>(S(1), big), Vec2<S>(S(2), S(0))};
  EXPECT_EQ(this->traj_.load(overflowing, 3), TrajectoryStatus::kNonFinite);
  EXPECT_FALSE(this->traj_.is_loaded());
  EXPECT_EQ(this->traj_.load(overflowing, 2), TrajectoryStatus::kNonFinite);  // 2-point path
  EXPECT_FALSE(this->traj_.is_loaded());
}

TYPED_TEST(ImageTrajectoryTest, LoadRejectsNonMonotonicU) {
  using S = TypeParam;
  const std::vector<Vec2<S>> good = smooth_path<S>();
  {
    std::vector<Vec2<S>> points = good;  // a repeated u in the middle
    points[100].x() = points[99].x();
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNotMonotonic);
  }
  {
    std::vector<Vec2<S>> points = good;  // the first two share u: no direction at all
    points[1].x() = points[0].x();
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNotMonotonic);
  }
  {
    std::vector<Vec2<S>> points = good;  // the path turns back in u at its end
    points.back().x() = points[kSmoothCount - 3].x();
    EXPECT_EQ(this->traj_.load(points.data(), points.size()), TrajectoryStatus::kNotMonotonic);
  }
  {
    const Vec2<S> zigzag[] = {Vec2<S>(S(10), S(0)), Vec2<S>(S(9), S(1)), Vec2<S>(S(11), S(2))};
    EXPECT_EQ(this->traj_.load(zigzag, 3), TrajectoryStatus::kNotMonotonic);
  }
  EXPECT_FALSE(this->traj_.is_loaded());
}

TYPED_TEST(ImageTrajectoryTest, FailedLoadDiscardsThePreviousPath) {
  using S = TypeParam;
  this->load_smooth();
  ASSERT_TRUE(this->traj_.is_loaded());
  const Vec2<S> bad[] = {Vec2<S>(S(1), S(0)), Vec2<S>(S(1), S(1))};
  EXPECT_EQ(this->traj_.load(bad, 2), TrajectoryStatus::kNotMonotonic);
  EXPECT_FALSE(this->traj_.is_loaded());
  typename TestFixture::Sample out;
  this->prefill(out);
  EXPECT_EQ(this->sample_at(S(500), S(5), out), TrajectoryStatus::kNotLoaded);
  this->expect_all_zero(out);
}

TYPED_TEST(ImageTrajectoryTest, SampleRejectsNonFiniteTimeAndProfile) {
  using S = TypeParam;
  this->load_smooth();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const S inf = std::numeric_limits<S>::infinity();
  typename TestFixture::Sample out;
  this->traj_.set_speed_profile(S(520), S(5));
  for (const S t : {nan, inf, -inf}) {
    this->prefill(out);
    EXPECT_EQ(this->traj_.sample(t, out), TrajectoryStatus::kNonFinite) << "t = " << t;
    this->expect_all_zero(out);
  }
  for (const Vec2<S>& profile : {Vec2<S>(nan, S(5)), Vec2<S>(S(520), inf), Vec2<S>(inf, S(0))}) {
    this->traj_.set_speed_profile(profile.x(), profile.y());
    this->prefill(out);
    EXPECT_EQ(this->traj_.sample(S(0), out), TrajectoryStatus::kNonFinite) << profile.transpose();
    this->expect_all_zero(out);
  }
}

TEST(TrajectoryStatusTest, EveryStatusHasAName) {
  for (const TrajectoryStatus s :
       {TrajectoryStatus::kOk, TrajectoryStatus::kNotLoaded, TrajectoryStatus::kTooFewPoints,
        TrajectoryStatus::kTooManyPoints, TrajectoryStatus::kNonFinite,
        TrajectoryStatus::kNotMonotonic, TrajectoryStatus::kBeyondPath}) {
    EXPECT_STRNE(status_name(s), "unknown");
  }
}

}  // namespace
}  // namespace vforce::control
