// Speed of one control step of the adaptive controller (AdaptiveController<Scalar, 2, 2, 40>::step),
// in double and float, on a realistic state: the paper-robust scenario's gains, the initial weights
// fitted to its nominal model and passed through the weight blob exactly as the host simulator does
// (host_sim/setup/include/vforce/setup/scenario_task.hpp), and inputs near the paper's start pose.
//
// Not a test: nothing here asserts a speed. Run
//   ./build/release/tests/benchmarks/vforce_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// One benchmark iteration is one step, so the Time column is the time per step; items_per_second is
// steps per second, and the counter s_per_step is the same time in seconds (n = ns).
//
// The state must stay realistic over millions of iterations although the weights adapt every step:
// the inputs cycle through kInputCount precomputed samples (so nothing can be hoisted out of the
// loop), and every kResetPeriod steps the controller is overwritten by a pristine copy (a run's
// first seconds). That copy is inside the timed region; BM_ControllerCopy measures it, and its share
// per step is its time / kResetPeriod. The counter `faults` counts steps whose status was not kOk:
// it must be 0, or the timings are of the early-return path.
#include <benchmark/benchmark.h>

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "vforce/control/adaptive_controller.hpp"
#include "vforce/control/planar_nominal_normal.hpp"
#include "vforce/control/rbf_layer.hpp"
#include "vforce/control/weight_blob.hpp"
#include "vforce/model/arm_dynamics.hpp"
#include "vforce/model/camera_model.hpp"
#include "vforce/setup/controller_setup.hpp"
#include "vforce/setup/scenario.hpp"
#include "vforce/setup/weight_fit.hpp"

namespace {

namespace control = vforce::control;
namespace setup = vforce::setup;
namespace model = vforce::model;

constexpr int kJoints = setup::kPaperJoints;
constexpr int kFeatures = setup::kPaperFeatures;
constexpr int kNeurons = setup::kPaperNeurons;
constexpr std::size_t kInputCount = 64;      // a power of two: the index is a mask
constexpr std::uint64_t kResetPeriod = 4096;  // steps between restores of the pristine controller
constexpr double kPi = 3.141592653589793;

template <typename Scalar>
using Controller = control::AdaptiveController<Scalar, kJoints, kFeatures, kNeurons>;

// What both scalar types share: the scenario, and the fitted initial weights as a blob.
struct Setup {
  setup::Scenario scenario;
  std::vector<std::uint8_t> blob;
  Eigen::Vector2d true_camera_offset_m = Eigen::Vector2d::Zero();
  std::string error;  // empty on success
};

Setup make_setup() {
  Setup setup;
  const std::string path = std::string(VFORCE_SCENARIO_DIR) + "/paper-robust.yaml";
  setup::ScenarioLoad load = setup::load_scenario_file(path);
  if (!load.scenario) {
    setup.error = path + ": " + load.error;
    return setup;
  }
  setup.scenario = *load.scenario;
  const setup::Scenario& s = setup.scenario;
  setup::WeightBlobResult weights = setup::initial_weight_blob(s);
  if (!weights.error.empty()) {
    setup.error = "initial weights: " + weights.error;
    return setup;
  }
  setup.blob = std::move(weights.blob);
  // The true camera (what produces the measured features): its offset is the simulator's.
  const setup::CameraOffsetResult true_offset = setup::camera_offset_for_fit(s, s.truth);
  if (!true_offset.offset_m) {
    setup.error = "true camera offset: " + true_offset.error;
    return setup;
  }
  setup.true_camera_offset_m = *true_offset.offset_m;
  return setup;
}

const Setup& shared_setup() {
  static const Setup setup = make_setup();
  return setup;
}

// Near the paper's start pose, on the true rig: q = (0.39, 2.05) rad + a 2 mrad circle, q̇ of
// 10 mrad/s, x as the true camera sees the true tool at q, x_d a few px away and moving along the
// path at task.xd_rate_px_s, λ = 20 ± 0.5 N against λ_d = 20 ± 0.3 N (zero-mean Δλ, so ΔF stays
// bounded), d̂ from the nominal surface, dt = the scenario's control period (1 ms).
template <typename Scalar>
std::array<typename Controller<Scalar>::Input, kInputCount> make_inputs(const Setup& setup) {
  using Vec2 = Eigen::Matrix<Scalar, 2, 1>;
  const setup::Scenario& s = setup.scenario;
  const model::ArmDynamics true_arm(s.truth.arm);
  const model::CameraModel true_camera(s.truth.camera, setup.true_camera_offset_m);
  const model::ArmParams& arm = s.nominal.arm;
  const control::PlanarNominalNormal<Scalar> normal(Scalar(arm.link1_length_m), Scalar(arm.link2_length_m),
                                                    Scalar(s.nominal.surface.a_1_m), Scalar(s.nominal.surface.b_rad));
  const Eigen::Vector2d q0(0.39, 2.05);
  // The desired image velocity: the image of the true surface's tangent at the start, at the
  // scenario's u rate.
  const Eigen::Vector2d r0 = true_arm.tool_position_m(q0);
  const double a = s.truth.surface.a_1_m;
  const Eigen::Vector2d tangent_m(1.0, a * std::cos(a * r0(0) + s.truth.surface.b_rad));
  Eigen::Vector2d dxd = true_camera.image_jacobian(r0) * tangent_m;
  dxd *= s.task.xd_rate_px_s / dxd(0);
  const auto period_ns = static_cast<std::int64_t>(std::llround(s.task.control_period_s * 1e9));

  std::array<typename Controller<Scalar>::Input, kInputCount> inputs{};
  for (std::size_t k = 0; k < kInputCount; ++k) {
    const double phase = 2.0 * kPi * static_cast<double>(k) / static_cast<double>(kInputCount);
    const double c = std::cos(phase);
    const double sn = std::sin(phase);
    const Eigen::Vector2d q = q0 + 2e-3 * Eigen::Vector2d(c, sn);
    const Eigen::Vector2d x = true_camera.project(true_arm.tool_position_m(q));
    typename Controller<Scalar>::Input& in = inputs[k];
    in.t_ns = 1'000'000'000 + static_cast<std::int64_t>(k) * period_ns;
    in.dt_s = Scalar(s.task.control_period_s);
    in.q_rad = q.cast<Scalar>();
    in.dq_rad_s = Vec2(Scalar(-1e-2 * sn), Scalar(1e-2 * c));
    in.x_px = x.cast<Scalar>();
    in.feature_exposure_ns = in.t_ns;
    in.feature_valid = true;
    in.lambda_n = Scalar(20.0 + 0.5 * std::sin(3.0 * phase));
    in.normal_estimate = normal(in.q_rad);
    in.xd_px = (x + Eigen::Vector2d(3.0 * c, -2.0 * sn)).cast<Scalar>();
    in.dxd_px_s = dxd.cast<Scalar>();
    in.lambda_d_n = Scalar(20.0 + 0.3 * c);
  }
  return inputs;
}

template <typename Scalar>
struct StepFixture {
  Controller<Scalar> pristine;  // initialised and warmed up over one input cycle
  typename Controller<Scalar>::Config config;
  std::array<typename Controller<Scalar>::Input, kInputCount> inputs{};
  std::string error;  // empty on success
};

template <typename Scalar>
StepFixture<Scalar> make_step_fixture() {
  StepFixture<Scalar> fixture;
  const Setup& setup = shared_setup();
  if (!setup.error.empty()) {
    fixture.error = setup.error;
    return fixture;
  }
  // Static: the controller keeps the initial weights by reference (its leakage target).
  static typename Controller<Scalar>::Weights weights;
  const control::WeightBlobStatus blob = control::load_weight_blob(setup.blob.data(), setup.blob.size(), weights);
  if (blob != control::WeightBlobStatus::kOk) {
    fixture.error = std::string("initial weights: ") + control::weight_blob_status_name(blob);
    return fixture;
  }
  fixture.config = setup::adaptive_config_from<Scalar>(setup.scenario);
  if (fixture.pristine.init(fixture.config, weights) != control::InitStatus::kOk) {
    const control::ConfigCheck& check = fixture.pristine.config_check();
    fixture.error = "controller init failed";
    if (!check.ok()) fixture.error += std::string(": ") + check.key + " " + check.reason;
    return fixture;
  }
  fixture.inputs = make_inputs<Scalar>(setup);
  // Warm up, so that every timed step has a previous q̇_r (the first step of a run does not).
  for (const auto& in : fixture.inputs) {
    if (fixture.pristine.step(in).status != control::StepStatus::kOk) {
      fixture.error = "the warm-up step faulted";
      return fixture;
    }
  }
  return fixture;
}

template <typename Scalar>
const StepFixture<Scalar>& step_fixture() {
  static const StepFixture<Scalar> fixture = make_step_fixture<Scalar>();
  return fixture;
}

void per_step_counters(benchmark::State& state) {
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
  // 1 per iteration, as an inverted rate: the time per step in seconds (shown with SI prefix).
  state.counters["s_per_step"] =
      benchmark::Counter(1.0, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

template <typename Scalar>
void BM_ControlStep(benchmark::State& state) {
  const StepFixture<Scalar>& fixture = step_fixture<Scalar>();
  if (!fixture.error.empty()) {
    state.SkipWithError(fixture.error.c_str());
    return;
  }
  Controller<Scalar> controller = fixture.pristine;
  std::uint64_t steps = 0;
  std::uint64_t faults = 0;
  std::uint64_t torque_limited = 0;
  for (auto _ : state) {
    auto out = controller.step(fixture.inputs[steps & (kInputCount - 1)]);
    benchmark::DoNotOptimize(out);
    faults += out.status == control::StepStatus::kOk ? 0U : 1U;
    torque_limited += out.diagnostics.torque_limited ? 1U : 0U;
    if (++steps % kResetPeriod == 0) controller = fixture.pristine;
  }
  per_step_counters(state);
  state.counters["faults"] = benchmark::Counter(static_cast<double>(faults));  // must be 0
  // Fraction of steps whose torque hit the limit (≈ 0 for a realistic state).
  state.counters["tau_limited"] =
      benchmark::Counter(static_cast<double>(torque_limited), benchmark::Counter::kAvgIterations);
}

// The 40 Gaussian activations θ(q) of (12) alone: the 40 exps of every step.
template <typename Scalar>
void BM_RbfActivations(benchmark::State& state) {
  const StepFixture<Scalar>& fixture = step_fixture<Scalar>();
  if (!fixture.error.empty()) {
    state.SkipWithError(fixture.error.c_str());
    return;
  }
  const auto& c = fixture.config;
  control::RbfLayer<Scalar, kJoints, kNeurons> layer;
  layer.configure(c.rbf_grid, c.rbf_lower_rad, c.rbf_upper_rad, c.rbf_width);
  typename control::RbfLayer<Scalar, kJoints, kNeurons>::Activations theta;
  std::uint64_t n = 0;
  for (auto _ : state) {
    layer.activations(fixture.inputs[n++ & (kInputCount - 1)].q_rad, theta);
    benchmark::DoNotOptimize(theta);
    benchmark::ClobberMemory();
  }
  per_step_counters(state);
}

// Restoring the pristine controller, which BM_ControlStep does once every kResetPeriod steps.
template <typename Scalar>
void BM_ControllerCopy(benchmark::State& state) {
  const StepFixture<Scalar>& fixture = step_fixture<Scalar>();
  if (!fixture.error.empty()) {
    state.SkipWithError(fixture.error.c_str());
    return;
  }
  Controller<Scalar> controller = fixture.pristine;
  for (auto _ : state) {
    controller = fixture.pristine;
    benchmark::DoNotOptimize(controller);
    benchmark::ClobberMemory();
  }
  state.counters["bytes"] = benchmark::Counter(static_cast<double>(sizeof(Controller<Scalar>)));
  state.counters["share_per_step"] =  // this copy's time spread over kResetPeriod steps [s]
      benchmark::Counter(static_cast<double>(kResetPeriod),
                         benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

BENCHMARK_TEMPLATE(BM_ControlStep, double);
BENCHMARK_TEMPLATE(BM_ControlStep, float);
BENCHMARK_TEMPLATE(BM_RbfActivations, double);
BENCHMARK_TEMPLATE(BM_RbfActivations, float);
BENCHMARK_TEMPLATE(BM_ControllerCopy, double);
BENCHMARK_TEMPLATE(BM_ControllerCopy, float);

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::AddCustomContext("vforce_scenario", "paper-robust");
  benchmark::AddCustomContext("vforce_controller",
                              "AdaptiveController<Scalar, 2, 2, 40>, pristine copy restored every " +
                                  std::to_string(kResetPeriod) + " steps");
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
