// The paper's task replayed over a recording (recording.hpp): set up exactly as the recorded
// run was, then ticked with each recorded tick's HAL answers. The same code runs on the host (the
// recording's own float torques, the callgrind counts) and on the bare-metal board.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "vforce/app/task_params.hpp"
#include "vforce/app/vision_force_task.hpp"
#include "vforce/control/adaptive_config_fields.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/replay/recording.hpp"
#include "vforce/replay/replay_devices.hpp"

namespace vforce::replay {

enum class ReplayStatus : std::uint8_t {
  kOk = 0,
  kBadWeights,    // the recording's weight blob did not load (control/weight_blob.hpp)
  kPathTooLong,   // more path points than the replay's PathCapacity
  kSetupRefused,  // the task refused the set-up (app::SetupStatus in setup_status())
};

[[nodiscard]] constexpr const char* to_string(ReplayStatus status) {
  switch (status) {
    case ReplayStatus::kOk: return "ok";
    case ReplayStatus::kBadWeights: return "weight blob refused";
    case ReplayStatus::kPathTooLong: return "image path longer than the replay's capacity";
    case ReplayStatus::kSetupRefused: return "task set-up refused";
  }
  return "unknown";
}

template <typename Scalar, int Neurons, std::size_t PathCapacity>
class ReplayRun {
 public:
  using Task = app::VisionForceTask<Scalar, Neurons, PathCapacity>;
  using Vec2 = typename Task::Vec2;

  // Sets the task up from the recording (kept by reference: it must outlive the replay).
  [[nodiscard]] ReplayStatus init(const Recording& recording) {
    recording_ = &recording;
    if (control::load_weight_blob(recording.weight_blob, recording.weight_blob_bytes, weights_) !=
        control::WeightBlobStatus::kOk) {
      return ReplayStatus::kBadWeights;
    }
    if (recording.path_points > PathCapacity) return ReplayStatus::kPathTooLong;
    for (std::size_t i = 0; i < recording.path_points; ++i) {
      path_px_[i] = Vec2(Scalar(recording.path_px[i][0]), Scalar(recording.path_px[i][1]));
    }
    typename Task::Setup setup;
    setup.config = control::config_cast<Scalar>(recording.config);
    setup.initial_weights = &weights_;
    setup.path_px = path_px_.data();
    setup.path_points = recording.path_points;
    app::set_task_params(recording.params, setup);
    setup_status_ = task_.init(setup);
    return setup_status_ == app::SetupStatus::kOk ? ReplayStatus::kOk : ReplayStatus::kSetupRefused;
  }

  // Presents recorded tick k (k < tick_count) to the devices; tick() then runs it. Split so a
  // measurement can bracket the task's tick alone.
  void present(std::size_t k) {
    const RecordedTick& tick = recording_->ticks[k];
    drives_.present(tick);
    force_sensor_.present(tick);
    camera_.present(tick);
    t_ns_ = tick.t_ns;
  }
  typename Task::Report tick() { return task_.tick(drives_, force_sensor_, camera_, t_ns_); }

  [[nodiscard]] const Recording& recording() const { return *recording_; }
  [[nodiscard]] app::SetupStatus setup_status() const { return setup_status_; }
  [[nodiscard]] const Task& task() const { return task_; }

 private:
  const Recording* recording_ = nullptr;
  typename Task::Controller::Weights weights_{};
  std::array<Vec2, PathCapacity> path_px_{};
  Task task_{};
  ReplayJointDrives drives_{};
  ReplayForceSensor force_sensor_{};
  ReplayFeatureCamera camera_{};
  std::int64_t t_ns_ = 0;
  app::SetupStatus setup_status_ = app::SetupStatus::kOk;
};

}  // namespace vforce::replay
