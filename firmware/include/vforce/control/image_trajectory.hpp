// The desired image trajectory x_d(t) [px] and its rate ẋ_d(t) [px/s].
//
// The controller never sees the constraint surface: it is handed the desired image path as a
// sampled polyline of pixel points (u, v) (v axis down) — what the camera sees of the surface.
// The task runs along that path with u following a profile (PathSpeedProfile), a ramp
// u_d(t) = u_start + rate·t (the paper: x_d = 520 + 5t px), laps back and forth over one stretch
// of the path, or both; v_d is read off the path at u_d, so v is treated as a function of u and
// the path must be strictly monotonic in u.
//
// Interpolant: a cubic Hermite spline v(u) through the vertices with three-point (parabolic,
// "Bessel") finite-difference tangents. Why this one:
//  - it is C¹, so ẋ_d = (rate, rate·dv/du) is continuous across vertices; piecewise-linear
//    interpolation would make ẋ_d jump at every vertex (≈ every 0.15 s in the paper's task);
//  - it is O(h³) in v and O(h²) in dv/du (the tangents are second-order accurate, also on uneven
//    spacing) and reproduces straight lines and parabolas exactly; on v = 200 + 30·sin(u/40)
//    sampled every 0.7 px the errors are ≤ 9e-6 px in v and ≤ 7e-5 in dv/du (double);
//  - a monotone scheme (Fritsch–Carlson) was not chosen: it sets dv/du = 0 at every vertex where
//    the secant slope changes sign, flattening each crest of the sinusoidal path and making ẋ_d
//    wrong by O(h) there, and the overshoot it prevents is immaterial on smooth dense data.
// The tangents are computed once in load(); sample() costs one binary search (O(log n), no state,
// so it stays const and any t may be asked in any order) and a few multiply-adds.
//
// Header-only, allocation-free, exception-free; all storage is sized by Capacity at compile time.
// The object holds 3·Capacity scalars (12 KiB for Capacity = 512 in double): give it static
// storage rather than a small task stack.
#pragma once

#include <Eigen/Core>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "vforce/control/fixed_cost_math.hpp"
#include "vforce/control/scalar_math.hpp"

namespace vforce::control {

enum class TrajectoryStatus : std::uint8_t {
  kOk,             // the request was carried out
  kNotLoaded,      // no path is loaded (never loaded, or the last load() failed)
  kTooFewPoints,   // load(): fewer than 2 points (or a null pointer)
  kTooManyPoints,  // load(): more than Capacity points
  kNonFinite,      // a NaN/inf input, or path differences that overflow
  kNotMonotonic,   // load(): u not strictly monotonic along the path
  kBeyondPath,     // sample(): u_d lies outside the path's u range; x_d clamped to the end point
};

[[nodiscard]] constexpr const char* status_name(TrajectoryStatus status) {
  switch (status) {
    case TrajectoryStatus::kOk:
      return "ok";
    case TrajectoryStatus::kNotLoaded:
      return "not loaded";
    case TrajectoryStatus::kTooFewPoints:
      return "too few points";
    case TrajectoryStatus::kTooManyPoints:
      return "too many points";
    case TrajectoryStatus::kNonFinite:
      return "non-finite";
    case TrajectoryStatus::kNotMonotonic:
      return "u not strictly monotonic";
    case TrajectoryStatus::kBeyondPath:
      return "beyond path";
  }
  return "unknown";
}

// u_d(t) = u_start + rate·t + lap_amplitude·(1 − cos(lap_omega·t)) [px]: with lap_amplitude = 0
// the paper's ramp; with rate = 0 a repeating task, back and forth between u_start and
// u_start + 2·lap_amplitude (either side of u_start) once every 2π/lap_omega seconds.
template <typename Scalar>
struct PathSpeedProfile {
  Scalar u_start_px = Scalar(0);
  Scalar rate_px_s = Scalar(0);
  Scalar lap_amplitude_px = Scalar(0);
  Scalar lap_omega_rad_s = Scalar(0);
};

template <typename Scalar>
struct TrajectorySample {
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
  Vector2 x_d_px = Vector2::Zero();     // desired image feature (u_d, v_d)
  Vector2 dx_d_px_s = Vector2::Zero();  // its rate (u̇_d, u̇_d·dv/du)
  // (ü_d, ü_d·dv/du + u̇_d²·d²v/du²). The spline is C¹ only, so d²v/du² is piecewise linear in u
  // and jumps at vertices (by O(h·v''') on smooth data: ≈ 2 % of its peak on the curve above), so
  // this suits a feed-forward term, not further differentiation.
  Vector2 ddx_d_px_s2 = Vector2::Zero();
};

template <typename Scalar, std::size_t Capacity>
class ImagePathTrajectory {
  static_assert(std::is_floating_point_v<Scalar> || kFixedPoint<Scalar>, "a real scalar");
  static_assert(Capacity >= 2, "a path needs at least two points");

 public:
  using Vector2 = Eigen::Matrix<Scalar, 2, 1>;
  using Sample = TrajectorySample<Scalar>;
  static constexpr std::size_t kCapacity = Capacity;

  ImagePathTrajectory() = default;

  // Loads the path from points_px[0 … count−1], each (u, v) in px, in path order. u must be
  // strictly increasing or strictly decreasing (the direction is detected; a decreasing path is
  // stored reversed, which gives the same spline because the tangent formulas are symmetric).
  // Returns
  //   kOk            the path is loaded;
  //   kTooFewPoints  count < 2, or points_px is null;
  //   kTooManyPoints count > Capacity;
  //   kNonFinite     a coordinate is NaN/inf, or a difference or slope between neighbours
  //                  overflows (e.g. |v| near the largest Scalar);
  //   kNotMonotonic  two neighbours have the same u, or u changes direction along the path.
  // On any error the trajectory is left unloaded (a previously loaded path is discarded, so a
  // failed reload cannot leave a half-written path in use) and sample() returns kNotLoaded.
  // The speed profile is not touched.
  [[nodiscard]] TrajectoryStatus load(const Vector2* points_px, std::size_t count) {
    loaded_ = false;
    count_ = 0;
    if (points_px == nullptr || count < 2) {
      return TrajectoryStatus::kTooFewPoints;
    }
    if (count > Capacity) {
      return TrajectoryStatus::kTooManyPoints;
    }
    for (std::size_t i = 0; i < count; ++i) {
      if (!is_finite(points_px[i].x()) || !is_finite(points_px[i].y())) {
        return TrajectoryStatus::kNonFinite;
      }
    }
    const bool decreasing = points_px[1].x() < points_px[0].x();
    for (std::size_t i = 0; i < count; ++i) {
      const Vector2& p = points_px[decreasing ? count - 1 - i : i];
      u_px_[i] = p.x();
      v_px_[i] = p.y();
    }
    // Strictly increasing after the (possible) reversal. `!(a < b)` also catches equal u.
    for (std::size_t i = 0; i + 1 < count; ++i) {
      if (!(u_px_[i] < u_px_[i + 1])) {
        return TrajectoryStatus::kNotMonotonic;
      }
    }
    if (!compute_slopes(count)) {
      return TrajectoryStatus::kNonFinite;
    }
    count_ = count;
    loaded_ = true;
    return TrajectoryStatus::kOk;
  }

  // The profile u_d(t). Independent of the path (load() keeps it, and it may be set before or
  // after loading). Until called, u_d ≡ 0 (a profile that does not move). A non-finite field is
  // stored as given and makes sample() return kNonFinite.
  void set_speed_profile(const PathSpeedProfile<Scalar>& profile) { profile_ = profile; }
  // The ramp u_d(t) = u_start_px + rate_px_s·t.
  void set_speed_profile(Scalar u_start_px, Scalar rate_px_s) {
    set_speed_profile(PathSpeedProfile<Scalar>{u_start_px, rate_px_s, Scalar(0), Scalar(0)});
  }

  // x_d(t), ẋ_d(t) (and ẍ_d(t)) into `out`. Returns
  //   kOk         u_d is inside [u_min, u_max] (end points included; at an end the one-sided
  //               slope is used);
  //   kBeyondPath u_d is outside it: x_d is the path's end point on the side u_d passed (exact
  //               vertex), ẋ_d = ẍ_d = 0 — the caller decides whether to hold, stop or fault;
  //   kNotLoaded  no path: all outputs zero;
  //   kNonFinite  t_s or a field of the profile is NaN/inf: all outputs zero.
  // A finite profile whose u_d overflows to ±inf (absurd t) is reported as kBeyondPath.
  [[nodiscard]] TrajectoryStatus sample(Scalar t_s, Sample& out) const {
    out.x_d_px.setZero();
    out.dx_d_px_s.setZero();
    out.ddx_d_px_s2.setZero();
    if (!loaded_) {
      return TrajectoryStatus::kNotLoaded;
    }
    const PathSpeedProfile<Scalar>& p = profile_;
    if (!is_finite(t_s) || !is_finite(p.u_start_px) || !is_finite(p.rate_px_s) ||
        !is_finite(p.lap_amplitude_px) || !is_finite(p.lap_omega_rad_s)) {
      return TrajectoryStatus::kNonFinite;
    }
    // Evaluated for the ramp too (amplitude 0 adds exact zeros), so every tick costs the same.
    const fixed_cost::SinCos<Scalar> lap = fixed_cost::sin_cos(p.lap_omega_rad_s * t_s);
    const Scalar lap_rate_px_s = p.lap_amplitude_px * p.lap_omega_rad_s;
    const Scalar u_d_px =
        p.u_start_px + p.rate_px_s * t_s + p.lap_amplitude_px * (Scalar(1) - lap.cos);
    const Scalar du_d_px_s = p.rate_px_s + lap_rate_px_s * lap.sin;
    const Scalar ddu_d_px_s2 = lap_rate_px_s * p.lap_omega_rad_s * lap.cos;
    const std::size_t last = count_ - 1;
    if (u_d_px < u_px_[0] || u_d_px > u_px_[last]) {
      const std::size_t end = u_d_px < u_px_[0] ? 0 : last;
      out.x_d_px = Vector2(u_px_[end], v_px_[end]);
      return TrajectoryStatus::kBeyondPath;
    }
    Scalar v_px = v_px_[last];
    Scalar dv_du = slope_[last];
    Scalar d2v_du2_1_px = Scalar(0);
    if (u_d_px < u_px_[last]) {
      const std::size_t i = segment_index(u_d_px);
      evaluate(i, u_d_px - u_px_[i], v_px, dv_du, d2v_du2_1_px);
    } else {
      // Exactly the last vertex: return it as stored (the segment polynomial evaluated at s = h
      // would reproduce it only to rounding); the curvature is the last segment's at its end.
      Scalar v_unused = Scalar(0);
      Scalar slope_unused = Scalar(0);
      evaluate(last - 1, u_px_[last] - u_px_[last - 1], v_unused, slope_unused, d2v_du2_1_px);
    }
    out.x_d_px = Vector2(u_d_px, v_px);
    out.dx_d_px_s = Vector2(du_d_px_s, du_d_px_s * dv_du);
    out.ddx_d_px_s2 =
        Vector2(ddu_d_px_s2, ddu_d_px_s2 * dv_du + du_d_px_s * du_d_px_s * d2v_du2_1_px);
    return TrajectoryStatus::kOk;
  }

  [[nodiscard]] bool is_loaded() const { return loaded_; }
  [[nodiscard]] std::size_t size() const { return loaded_ ? count_ : 0; }
  // The loaded path's u range [px] (both 0 when not loaded).
  [[nodiscard]] Scalar u_min_px() const { return loaded_ ? u_px_[0] : Scalar(0); }
  [[nodiscard]] Scalar u_max_px() const { return loaded_ ? u_px_[count_ - 1] : Scalar(0); }
  [[nodiscard]] const PathSpeedProfile<Scalar>& speed_profile() const { return profile_; }
  [[nodiscard]] Scalar u_start_px() const { return profile_.u_start_px; }
  [[nodiscard]] Scalar rate_px_s() const { return profile_.rate_px_s; }

 private:
  // Tangents dv/du at the vertices. Interior: the slope at u_i of the parabola through the three
  // neighbouring vertices, m_i = (h_i·δ_{i−1} + h_{i−1}·δ_i)/(h_{i−1} + h_i) (δ: secant slopes,
  // h: u spacings); weighting by the *opposite* spacing is what makes it second-order accurate on
  // uneven spacing. Ends: the same parabola's slope at the end vertex (one-sided, still second
  // order), m_0 = δ_0 + h_0·(δ_0 − δ_1)/(h_0 + h_1) and its mirror image. Two points: the line.
  // All δ equal (a straight line) gives m = δ. Returns false if anything overflows.
  bool compute_slopes(std::size_t count) {
    for (std::size_t i = 0; i + 1 < count; ++i) {
      const Scalar h_px = u_px_[i + 1] - u_px_[i];
      // h² is formed in evaluate(); requiring it finite keeps every later step finite.
      if (!is_finite(h_px * h_px) || !is_finite(secant(i))) {
        return false;
      }
    }
    if (count == 2) {
      slope_[0] = secant(0);
      slope_[1] = slope_[0];
      return true;
    }
    for (std::size_t i = 1; i + 1 < count; ++i) {
      const Scalar span_px = u_px_[i + 1] - u_px_[i - 1];
      if (!is_finite(span_px)) {
        return false;
      }
      // Written as δ_{i−1} + w·(δ_i − δ_{i−1}) so that equal secants give exactly that secant.
      const Scalar w = (u_px_[i] - u_px_[i - 1]) / span_px;
      slope_[i] = secant(i - 1) + w * (secant(i) - secant(i - 1));
    }
    const std::size_t n = count - 1;  // index of the last vertex
    slope_[0] =
        secant(0) + ((u_px_[1] - u_px_[0]) / (u_px_[2] - u_px_[0])) * (secant(0) - secant(1));
    slope_[n] = secant(n - 1) + ((u_px_[n] - u_px_[n - 1]) / (u_px_[n] - u_px_[n - 2])) *
                                    (secant(n - 1) - secant(n - 2));
    for (std::size_t i = 0; i < count; ++i) {
      if (!is_finite(slope_[i])) {
        return false;
      }
    }
    return true;
  }

  // δ_i = (v_{i+1} − v_i)/(u_{i+1} − u_i). Recomputed rather than stored (one division) to keep
  // the footprint at three arrays; the expression is deterministic, so load() and sample() see
  // bit-identical secants.
  [[nodiscard]] Scalar secant(std::size_t i) const {
    return (v_px_[i + 1] - v_px_[i]) / (u_px_[i + 1] - u_px_[i]);
  }

  // The segment [u_i, u_{i+1}) holding u (u_0 ≤ u < u_{n−1} guaranteed by the caller): the largest
  // i with u_i ≤ u, so a query exactly at a vertex lands at s = 0 of the segment it starts.
  // A binary search of fixed length: log2 of Capacity halvings whatever the path's size or u,
  // each a compare-and-add without a branch, so that sample() costs the same every tick.
  [[nodiscard]] std::size_t segment_index(Scalar u_px) const {
    std::size_t lo = 0;  // invariant: u_lo ≤ u
    for (std::size_t half = std::bit_floor(Capacity); half > 0; half /= 2) {
      const std::size_t probe = lo + half;
      const std::size_t index = probe < count_ ? probe : count_ - 1;  // reads stay in the path
      const bool take = (probe < count_) & (u_px_[index] <= u_px);
      lo += half * static_cast<std::size_t>(take);
    }
    return lo;
  }

  // Segment i's cubic at s = u − u_i ∈ [0, h]: v = v_i + s·(m_i + s·(c2 + s·c3)) with
  // c2 = −(2e0 + e1)/h, c3 = (e0 + e1)/h², e0 = m_i − δ_i, e1 = m_{i+1} − δ_i. Using the
  // tangent excesses e (not 3δ − 2m_i − m_{i+1}) keeps c2 = c3 = 0 exactly when the tangents
  // equal the secant (a straight line stays exactly linear) and cancels less. At s = 0 it returns
  // v_i and m_i exactly.
  void evaluate(std::size_t i, Scalar s_px, Scalar& v_px, Scalar& dv_du,
                Scalar& d2v_du2_1_px) const {
    const Scalar h_px = u_px_[i + 1] - u_px_[i];
    const Scalar delta = secant(i);
    const Scalar e0 = slope_[i] - delta;
    const Scalar e1 = slope_[i + 1] - delta;
    const Scalar c2_1_px = -(e0 + e0 + e1) / h_px;
    const Scalar c3_1_px2 = (e0 + e1) / (h_px * h_px);
    v_px = v_px_[i] + s_px * (slope_[i] + s_px * (c2_1_px + s_px * c3_1_px2));
    dv_du = slope_[i] + s_px * (Scalar(2) * c2_1_px + Scalar(3) * s_px * c3_1_px2);
    d2v_du2_1_px = Scalar(2) * c2_1_px + Scalar(6) * s_px * c3_1_px2;
  }

  std::array<Scalar, Capacity> u_px_{};  // vertices, u strictly increasing
  std::array<Scalar, Capacity> v_px_{};
  std::array<Scalar, Capacity> slope_{};  // dv/du at each vertex
  std::size_t count_ = 0;
  bool loaded_ = false;
  PathSpeedProfile<Scalar> profile_{};
};

}  // namespace vforce::control
