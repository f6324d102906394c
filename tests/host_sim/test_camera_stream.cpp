// The virtual camera stream (CameraStream) through its public API: frames at the frame times,
// latency, frame counters, visibility and pixel noise. Times are integers in ns, as the models
// take them.
#include "vforce/sim/sensors.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "sample_stats.hpp"
#include "vforce/model/camera_model.hpp"
#include "vforce/model/rig_params.hpp"

namespace vforce::sim {
namespace {

using testing::kNsPerMs;  // and the statistics: sample_stats.hpp
using testing::SampleStats;
using testing::stats_of;

// The paper's true camera, placed so the start point r = (0.2, sin(1.32·0.2 + 0.225)) is seen at
// (520, 199). Stored once: a CameraStream keeps a reference to its model.
const model::CameraModel& paper_camera() {
  static const model::CameraModel camera = [] {
    model::CameraParams params;
    params.focal_length_m = 0.0138;
    params.rotation_rad = 0.255;
    const Eigen::Vector2d start_m(0.2, std::sin(1.32 * 0.2 + 0.225));
    return model::CameraModel(params,
                       model::CameraModel::offset_for(params, start_m, Eigen::Vector2d(520.0, 199.0)));
  }();
  return camera;
}

// A tool that moves, so every frame's position tells when it was taken.
Eigen::Vector2d moving_tool_m(std::int64_t t_ns) {
  const double t_s = static_cast<double>(t_ns) * 1e-9;
  return {0.2 + 0.01 * t_s, 0.47 - 0.005 * t_s};
}

model::CameraStreamParams stream(double frame_rate_hz, double latency_s) {
  model::CameraStreamParams params;
  params.frame_rate_hz = frame_rate_hz;
  params.latency_s = latency_s;
  return params;
}

struct Delivery {
  std::int64_t t_ns;
  CameraFrame frame;
};

// Runs the camera at every plant sample (t = 0, sample_ns, …, end_ns) and polls it right after.
std::vector<Delivery> run(CameraStream& camera, std::int64_t sample_ns, std::int64_t end_ns) {
  std::vector<Delivery> deliveries;
  for (std::int64_t t_ns = 0; t_ns <= end_ns; t_ns += sample_ns) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    deliveries.push_back({t_ns, camera.latest(t_ns)});
  }
  return deliveries;
}

// The exposure times, in order, of the distinct frames seen in a run.
std::vector<std::int64_t> exposures_of(const std::vector<Delivery>& deliveries) {
  std::vector<std::int64_t> exposures_ns;
  std::uint32_t last_counter = 0;
  for (const Delivery& delivery : deliveries) {
    if (delivery.frame.frame_counter != last_counter) {
      exposures_ns.push_back(delivery.frame.exposure_ns);
      last_counter = delivery.frame.frame_counter;
    }
  }
  return exposures_ns;
}

TEST(CameraStream, NothingIsDeliveredBeforeTheFirstFrame) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  EXPECT_EQ(camera.latest(0).frame_counter, 0u);
  EXPECT_EQ(camera.latest(10 * kNsPerMs).frame_counter, 0u);
}

TEST(CameraStream, TakesOneFramePerPeriodAtTheFrameTimes) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  // Plant samples every 0.1 ms for 20 ms.
  const std::vector<Delivery> deliveries = run(camera, 100'000, 20 * kNsPerMs);
  for (const Delivery& delivery : deliveries) {
    // Zero latency: at t the newest frame is the one exposed at ⌊t / 1 ms⌋·1 ms.
    const std::int64_t expected_exposure_ns = delivery.t_ns / kNsPerMs * kNsPerMs;
    EXPECT_EQ(delivery.frame.exposure_ns, expected_exposure_ns) << "t = " << delivery.t_ns;
    EXPECT_EQ(delivery.frame.frame_counter,
              static_cast<std::uint32_t>(expected_exposure_ns / kNsPerMs + 1));
    // The frame saw the tool where it was at exposure, and the paper's view keeps it in the image.
    EXPECT_EQ(delivery.frame.x_px, paper_camera().project(moving_tool_m(expected_exposure_ns)));
    EXPECT_TRUE(delivery.frame.visible);
  }
  EXPECT_EQ(exposures_of(deliveries).size(), 21u);
}

TEST(CameraStream, FrameCounterIncrementsByOneFromOne) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  std::uint32_t previous = 0;
  for (std::int64_t t_ns = 0; t_ns <= 50 * kNsPerMs; t_ns += 250'000) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    const std::uint32_t counter = camera.latest(t_ns).frame_counter;
    EXPECT_TRUE(counter == previous || counter == previous + 1) << "t = " << t_ns;
    previous = counter;
  }
  EXPECT_EQ(previous, 51u);
}

TEST(CameraStream, LatencyDelaysDeliveryByExactlyTheLatency) {
  CameraStream camera(paper_camera(), stream(1000.0, 3e-3));
  const std::vector<Delivery> deliveries = run(camera, 100'000, 20 * kNsPerMs);
  for (const Delivery& delivery : deliveries) {
    if (delivery.t_ns < 3 * kNsPerMs) {
      EXPECT_EQ(delivery.frame.frame_counter, 0u) << "t = " << delivery.t_ns;
      continue;
    }
    // The newest frame at t is the one exposed at ⌊(t − 3 ms) / 1 ms⌋·1 ms.
    const std::int64_t expected_exposure_ns = (delivery.t_ns - 3 * kNsPerMs) / kNsPerMs * kNsPerMs;
    EXPECT_EQ(delivery.frame.exposure_ns, expected_exposure_ns) << "t = " << delivery.t_ns;
    EXPECT_EQ(delivery.frame.frame_counter,
              static_cast<std::uint32_t>(expected_exposure_ns / kNsPerMs + 1));
    EXPECT_EQ(delivery.frame.x_px, paper_camera().project(moving_tool_m(expected_exposure_ns)));
  }
}

TEST(CameraStream, LatencyThatIsNotAWholeNumberOfFrames) {
  CameraStream camera(paper_camera(), stream(1000.0, 2.5e-3));
  const std::vector<Delivery> deliveries = run(camera, 100'000, 20 * kNsPerMs);
  for (const Delivery& delivery : deliveries) {
    if (delivery.t_ns < 2'500'000) {
      EXPECT_EQ(delivery.frame.frame_counter, 0u) << "t = " << delivery.t_ns;
    } else {
      EXPECT_EQ(delivery.frame.exposure_ns, (delivery.t_ns - 2'500'000) / kNsPerMs * kNsPerMs)
          << "t = " << delivery.t_ns;
    }
  }
}

TEST(CameraStream, RarelyPolledCameraStillDeliversTheNewestDueFrame) {
  CameraStream camera(paper_camera(), stream(1000.0, 3e-3));
  // 50 ms of samples without a single poll: 51 frames exposed, far more than are ever in flight.
  std::int64_t t_ns = 0;
  for (; t_ns <= 50 * kNsPerMs; t_ns += 100'000) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
  }
  const CameraFrame at_50_ms = camera.latest(50 * kNsPerMs);
  EXPECT_EQ(at_50_ms.exposure_ns, 47 * kNsPerMs);
  EXPECT_EQ(at_50_ms.frame_counter, 48u);
  // The frames still in flight (48, 49, 50 ms) arrive on time afterwards.
  for (; t_ns <= 54 * kNsPerMs; t_ns += 100'000) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    EXPECT_EQ(camera.latest(t_ns).exposure_ns, (t_ns - 3 * kNsPerMs) / kNsPerMs * kNsPerMs)
        << "t = " << t_ns;
  }
}

TEST(CameraStream, ToolOutsideTheImageIsNotVisible) {
  CameraStream camera(paper_camera(), stream(1000.0, 0.0));
  // 0.5 m beyond the start point along r1 is ~575 px to the right of (520, 199): off the image.
  const Eigen::Vector2d outside_m(0.7, 0.47);
  ASSERT_FALSE(paper_camera().in_image(paper_camera().project(outside_m)));
  camera.on_plant_sample(0, outside_m);
  EXPECT_FALSE(camera.latest(0).visible);
  EXPECT_EQ(camera.latest(0).frame_counter, 1u);
  camera.on_plant_sample(kNsPerMs, Eigen::Vector2d(0.2, 0.47));
  EXPECT_TRUE(camera.latest(kNsPerMs).visible);
}

TEST(CameraStream, ExposesAtTheFirstSampleAtOrAfterEachFrameTime) {
  {
    // 1 kHz frames, 0.3 ms samples: frame times 0, 1, 2, 3, 4 ms are first met at
    // 0, 1.2, 2.1, 3.0, 4.2 ms (by hand).
    CameraStream camera(paper_camera(), stream(1000.0, 0.0));
    const std::vector<std::int64_t> exposures_ns = exposures_of(run(camera, 300'000, 4'500'000));
    EXPECT_EQ(exposures_ns,
              (std::vector<std::int64_t>{0, 1'200'000, 2'100'000, 3'000'000, 4'200'000}));
  }
  {
    // 300 Hz: period round(1e9 / 300) = 3 333 333 ns, which 0.1 ms samples never hit exactly.
    constexpr std::int64_t kPeriodNs = 3'333'333;
    constexpr std::int64_t kSampleNs = 100'000;
    CameraStream camera(paper_camera(), stream(300.0, 0.0));
    const std::vector<std::int64_t> exposures_ns =
        exposures_of(run(camera, kSampleNs, 100 * kNsPerMs));
    ASSERT_EQ(exposures_ns.size(), 31u);  // frame times 0 … 30·P ≤ 100 ms
    for (std::size_t k = 0; k < exposures_ns.size(); ++k) {
      const std::int64_t frame_time_ns = static_cast<std::int64_t>(k) * kPeriodNs;
      const std::int64_t first_sample_ns = (frame_time_ns + kSampleNs - 1) / kSampleNs * kSampleNs;
      EXPECT_EQ(exposures_ns[k], first_sample_ns) << "k = " << k;
    }
  }
}

TEST(CameraStream, SamplesSlowerThanFramesNeverBunchFrames) {
  // 2.5 kHz frames (0.4 ms) but a sample only every 1 ms up to 5 ms: each sample takes exactly one
  // frame, not one for every frame time it passed. Then samples every 0.1 ms: the schedule must
  // have moved on to the first frame time after 5 ms (5.2 ms), not catch up with a burst of the
  // frame times it skipped.
  CameraStream camera(paper_camera(), stream(2500.0, 0.0));
  std::vector<std::int64_t> exposures_ns;
  std::uint32_t last_counter = 0;
  const auto sample_at = [&](std::int64_t t_ns) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
    const CameraFrame frame = camera.latest(t_ns);
    EXPECT_LE(frame.frame_counter, last_counter + 1) << "t = " << t_ns;
    if (frame.frame_counter != last_counter) exposures_ns.push_back(frame.exposure_ns);
    last_counter = frame.frame_counter;
  };
  for (std::int64_t t_ns = 0; t_ns <= 5 * kNsPerMs; t_ns += kNsPerMs) sample_at(t_ns);
  for (std::int64_t t_ns = 5'100'000; t_ns <= 8 * kNsPerMs; t_ns += 100'000) sample_at(t_ns);
  const std::vector<std::int64_t> expected_ns{0,         1'000'000, 2'000'000, 3'000'000, 4'000'000,
                                              5'000'000, 5'200'000, 5'600'000, 6'000'000, 6'400'000,
                                              6'800'000, 7'200'000, 7'600'000, 8'000'000};
  EXPECT_EQ(exposures_ns, expected_ns);
}

TEST(CameraStream, LateExposureDoesNotLoseAFrameThatIsDue) {
  // 1 kHz, 2.5 ms latency, irregular samples and no poll until 4.4 ms. The 1 ms frame is only
  // exposed at 1.95 ms, so at 4.4 ms four frames (1.95, 2, 3, 4 ms) are still in flight, one more
  // than ⌈latency/period⌉, and the 0 ms frame (due at 2.5 ms) must still be there to deliver.
  CameraStream camera(paper_camera(), stream(1000.0, 2.5e-3));
  for (const std::int64_t t_ns : {0, 1'950'000, 2'000'000, 3'000'000, 4'000'000, 4'400'000}) {
    camera.on_plant_sample(t_ns, moving_tool_m(t_ns));
  }
  const CameraFrame at_4_4_ms = camera.latest(4'400'000);
  EXPECT_EQ(at_4_4_ms.frame_counter, 1u);
  EXPECT_EQ(at_4_4_ms.exposure_ns, 0);
  const CameraFrame at_4_45_ms = camera.latest(4'450'000);
  EXPECT_EQ(at_4_45_ms.frame_counter, 2u);
  EXPECT_EQ(at_4_45_ms.exposure_ns, 1'950'000);
  EXPECT_EQ(camera.latest(4'500'000).exposure_ns, 2'000'000);
}

std::vector<Eigen::Vector2d> noisy_pixels(std::uint64_t seed, double std_px, int frames,
                                          const Eigen::Vector2d& tool_m) {
  model::CameraStreamParams params = stream(1000.0, 0.0);
  params.pixel_noise_std_px = std_px;
  params.noise_seed = seed;
  CameraStream camera(paper_camera(), params);
  std::vector<Eigen::Vector2d> pixels_px;
  for (int k = 0; k < frames; ++k) {
    camera.on_plant_sample(k * kNsPerMs, tool_m);
    const CameraFrame frame = camera.latest(k * kNsPerMs);
    EXPECT_EQ(frame.frame_counter, static_cast<std::uint32_t>(k + 1));
    EXPECT_TRUE(frame.visible) << "frame " << k;
    pixels_px.push_back(frame.x_px);
  }
  return pixels_px;
}

TEST(CameraStream, PixelNoiseIsSeededAndHasTheConfiguredStd) {
  const Eigen::Vector2d tool_m(0.2, 0.47);
  const Eigen::Vector2d true_px = paper_camera().project(tool_m);
  const std::vector<Eigen::Vector2d> first = noisy_pixels(5, 0.8, 20000, tool_m);
  const std::vector<Eigen::Vector2d> again = noisy_pixels(5, 0.8, 200, tool_m);
  const std::vector<Eigen::Vector2d> other = noisy_pixels(6, 0.8, 200, tool_m);
  for (std::size_t k = 0; k < again.size(); ++k) {
    EXPECT_EQ(first[k], again[k]) << k;
    EXPECT_NE(first[k], other[k]) << k;
  }
  std::vector<double> u_px;
  std::vector<double> v_px;
  for (const Eigen::Vector2d& x_px : first) {
    u_px.push_back(x_px.x() - true_px.x());
    v_px.push_back(x_px.y() - true_px.y());
  }
  // Same 6-σ (std) and 4-σ (mean) bands as for the force sensor.
  for (const auto* axis : {&u_px, &v_px}) {
    const SampleStats stats = stats_of(*axis);
    EXPECT_NEAR(stats.std_dev, 0.8, 0.03 * 0.8);
    EXPECT_NEAR(stats.mean, 0.0, 0.03 * 0.8);
  }
}

TEST(CameraStream, VisibilityComesFromTheNoiseFreeProjection) {
  // Half a pixel inside the right edge with 2 px noise: many noisy readings fall past u = 640,
  // but the tool itself is in view, so every frame is visible (checked in noisy_pixels).
  const model::CameraParams& params = paper_camera().params();
  const Eigen::Vector2d edge_px(639.5, 240.0);
  const Eigen::Vector2d tool_m(0.2, 0.47);
  const model::CameraModel edge_camera(params, model::CameraModel::offset_for(params, tool_m, edge_px));
  model::CameraStreamParams stream_params = stream(1000.0, 0.0);
  stream_params.pixel_noise_std_px = 2.0;
  CameraStream camera(edge_camera, stream_params);
  int past_edge = 0;
  for (int k = 0; k < 200; ++k) {
    camera.on_plant_sample(k * kNsPerMs, tool_m);
    const CameraFrame frame = camera.latest(k * kNsPerMs);
    EXPECT_TRUE(frame.visible) << "frame " << k;
    past_edge += frame.x_px.x() >= 640.0 ? 1 : 0;
  }
  EXPECT_GT(past_edge, 20);  // P(N(0, 2²) > 0.5) ≈ 0.4: ~80 of 200
}

TEST(CameraStream, NoiseFreeStreamIsExact) {
  const Eigen::Vector2d tool_m(0.2, 0.47);
  const std::vector<Eigen::Vector2d> pixels_px = noisy_pixels(5, 0.0, 10, tool_m);
  for (const Eigen::Vector2d& x_px : pixels_px) {
    EXPECT_EQ(x_px, paper_camera().project(tool_m));
  }
}

}  // namespace
}  // namespace vforce::sim
