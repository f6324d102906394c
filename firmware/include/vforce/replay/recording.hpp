// A recorded run of the paper's task: what the task read from the HAL at every tick, what the
// host's controllers commanded for it, and everything the task was set up with. vforce-record
// (host_sim/app/) writes one as a C++ source file from a host simulator run; a board links it and
// replays it (replay_run.hpp) to compare its torques with the host's and to count its
// instructions per step. Plain constant data: nothing here allocates or runs at start-up.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "vforce/app/task_params.hpp"
#include "vforce/control/adaptive_config.hpp"
#include "vforce/hal/feature_camera.hpp"
#include "vforce/hal/force_sensor.hpp"
#include "vforce/hal/joint_drives.hpp"

namespace vforce::replay {

inline constexpr int kRecordedJoints = 2;
inline constexpr int kRecordedFeatures = 2;

// One tick: the HAL's answers as the task got them (a status other than kOk means the read
// returned it), and the host's torques for them.
struct RecordedTick {
  std::int64_t t_ns = 0;
  hal::DeviceStatus joints_status = hal::DeviceStatus::kOk;
  hal::DeviceStatus force_status = hal::DeviceStatus::kOk;
  hal::DeviceStatus camera_status = hal::DeviceStatus::kOk;
  hal::JointSample<kRecordedJoints> joints{};
  hal::ForceSample force{};
  hal::FeatureSample feature{};
  // The host simulator's closed loop (double), and a float and a fixed-point task (its torques'
  // raw integers, app::FixedControllerScalar) replayed on the host over the same inputs;
  // TickStatus codes (0 = ok).
  std::array<double, 2> host_tau_double_nm{};
  std::array<float, 2> host_tau_float_nm{};
  std::array<std::int64_t, 2> host_tau_fixed_raw{};
  std::uint8_t host_status_double = 0;
  std::uint8_t host_status_float = 0;
  std::uint8_t host_status_fixed = 0;
};

struct Recording {
  const char* scenario = "";
  control::AdaptiveConfig<double, kRecordedJoints, kRecordedFeatures> config{};
  app::TaskParams params{};  // the profiles, d̂'s nominal rig, the period
  const std::uint8_t* weight_blob = nullptr;  // the initial weights, control/weight_blob.hpp format
  std::size_t weight_blob_bytes = 0;
  const std::array<double, 2>* path_px = nullptr;  // the desired image path
  std::size_t path_points = 0;
  const RecordedTick* ticks = nullptr;
  std::size_t tick_count = 0;
};

// Defined by the generated source a board links (vforce-record's output).
[[nodiscard]] const Recording& recorded_run();

}  // namespace vforce::replay
