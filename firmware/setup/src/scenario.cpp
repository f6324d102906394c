// Scenario files: a strict reader on top of yaml-cpp.
//
// yaml-cpp only parses; every value is checked here against the schema at the bottom of the
// anonymous namespace, which is also the one place that lists each key's allowed range.
//
// Order of checks (the first error found is the one reported, so the order is part of the
// contract): the walk goes through the schema in its order, which is paper.yaml's order. For each
// mapping, first its keys are checked in file order (unknown or duplicate keys; checking these
// first means a misspelt key is reported as itself, not as the key it was meant to be), then its
// fields are read in schema order (missing key, wrong type, out of range; nested mappings are
// walked as they come), then the mapping's cross-field checks run. Checks within one value run
// as it is read (lo < hi of an interval, the RBF grid's size); the camera's (principal point in
// the image) and the task's (in the order of the keys they name: duration_s, control_period_s,
// plant_substeps, start_r1_m, start_pixel_px) run after their mapping. The task's checks use the
// true rig, which the walk has read by then because `plant` comes before `task`.
#include "vforce/setup/scenario.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace vforce::setup {
namespace {

// ---------------------------------------------------------------------------------------------
// Errors: the first problem aborts the walk; the public functions turn it into ScenarioLoad.

class ScenarioError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// yaml-cpp counts from 0; editors count from 1.
std::string line_column(const YAML::Mark& mark) {
  return "line " + std::to_string(mark.line + 1) + ", column " + std::to_string(mark.column + 1);
}

[[noreturn]] void fail(const std::string& what, const YAML::Mark& mark) {
  const std::string where = mark.is_null() ? "" : " (" + line_column(mark) + ")";
  throw ScenarioError("scenario error: " + what + where);
}

[[noreturn]] void fail(const std::string& what) {
  fail(what, YAML::Mark::null_mark());
}

// A value in the document: its node, full dotted key path and where to point the user.
struct Item {
  YAML::Node node;
  std::string path;
  YAML::Mark mark;
};

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

// Shortest text that reads back as the same double, with a compact exponent ("1e5", not "1e+05").
std::string format(double value) {
  std::array<char, 32> buffer{};
  const std::to_chars_result result =
      std::to_chars(buffer.data(), buffer.data() + buffer.size(), value);
  std::string text(buffer.data(), result.ptr);
  const std::size_t e = text.find('e');
  if (e == std::string::npos) return text;
  std::size_t digits = e + 1;
  const bool negative = text[digits] == '-';
  if (text[digits] == '+' || negative) ++digits;
  while (digits + 1 < text.size() && text[digits] == '0') ++digits;
  return text.substr(0, e) + (negative ? "e-" : "e") + text.substr(digits);
}

// Four significant digits, for derived quantities (a distance, a step) that only explain an error.
std::string format_derived(double value) {
  std::array<char, 32> buffer{};
  const std::to_chars_result result = std::to_chars(buffer.data(), buffer.data() + buffer.size(),
                                                    value, std::chars_format::general, 4);
  return {buffer.data(), result.ptr};
}

std::string format(const std::array<double, 2>& values) {
  return "[" + format(values[0]) + ", " + format(values[1]) + "]";
}

// What the user wrote, for "expected X, got Y".
std::string describe(const YAML::Node& node) {
  switch (node.Type()) {
    case YAML::NodeType::Sequence:
      return "a sequence of " + std::to_string(node.size()) +
             (node.size() == 1 ? " element" : " elements");
    case YAML::NodeType::Map:
      return "a mapping";
    case YAML::NodeType::Scalar: {
      constexpr std::size_t kShown = 40;  // a pasted paragraph should not flood the message
      std::string text = node.Scalar();
      if (text.size() > kShown) text = text.substr(0, kShown) + "...";
      // yaml-cpp tags quoted scalars "!" and plain ones "?".
      return node.Tag() == "!" ? "the quoted string '" + text + "'" : "'" + text + "'";
    }
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined:
      break;
  }
  return "nothing";
}

// Numbers, booleans and integers must be plain scalars: in YAML a quoted "1.5" is a string, and an
// explicitly tagged value is a construct this format does not use.
const std::string& plain_scalar(const Item& item, std::string_view expected) {
  if (!item.node.IsScalar() || item.node.Tag() != "?") {
    fail(item.path + ": expected " + std::string(expected) + ", got " + describe(item.node),
         item.mark);
  }
  return item.node.Scalar();
}

// ---------------------------------------------------------------------------------------------
// Strict scalar grammar: the YAML 1.2 core schema's decimal forms and nothing else, so "12abc",
// "true", "0x10", "1_000" or "inf" are not numbers here although some parsers take them.

bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

std::size_t skip_digits(std::string_view text, std::size_t i) {
  while (i < text.size() && is_digit(text[i])) ++i;
  return i;
}

// [-+]? digits? (. digits?)? ([eE] [-+]? digits)? with at least one mantissa digit.
bool is_decimal_literal(std::string_view text) {
  std::size_t i = 0;
  if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
  const std::size_t integer_end = skip_digits(text, i);
  std::size_t mantissa_digits = integer_end - i;
  i = integer_end;
  if (i < text.size() && text[i] == '.') {
    const std::size_t fraction_end = skip_digits(text, i + 1);
    mantissa_digits += fraction_end - (i + 1);
    i = fraction_end;
  }
  if (mantissa_digits == 0) return false;
  if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
    ++i;
    if (i < text.size() && (text[i] == '+' || text[i] == '-')) ++i;
    const std::size_t exponent_end = skip_digits(text, i);
    if (exponent_end == i) return false;
    i = exponent_end;
  }
  return i == text.size();
}

// Non-finite values parse (so that the message can say "out of range" rather than "not a
// number"); no range admits them.
std::optional<double> parse_real(std::string_view text) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  for (const std::string_view nan : {".nan", ".NaN", ".NAN"}) {
    if (text == nan) return std::numeric_limits<double>::quiet_NaN();
  }
  const bool negative = !text.empty() && text.front() == '-';
  // from_chars takes no leading '+'.
  const std::string_view unsigned_text =
      !text.empty() && (text.front() == '+' || negative) ? text.substr(1) : text;
  for (const std::string_view inf : {".inf", ".Inf", ".INF"}) {
    if (unsigned_text == inf) return negative ? -kInf : kInf;
  }
  if (!is_decimal_literal(text)) return std::nullopt;
  const std::string_view digits = text.front() == '+' ? unsigned_text : text;
  double value = 0.0;
  const std::from_chars_result result =
      std::from_chars(digits.data(), digits.data() + digits.size(), value);
  // 1e999 and 1e-999 have no double; reported as out of range, never silently rounded to ±inf/0.
  if (result.ec == std::errc::result_out_of_range) return kInf;
  if (result.ec != std::errc{} || result.ptr != digits.data() + digits.size()) return std::nullopt;
  return value;
}

struct ParsedInteger {
  bool is_integer = false;
  bool fits = false;  // representable as std::uint64_t (false for any negative number but -0)
  std::uint64_t value = 0;
};

ParsedInteger parse_unsigned(std::string_view text) {
  const bool negative = !text.empty() && text.front() == '-';
  const std::string_view digits =
      !text.empty() && (text.front() == '+' || negative) ? text.substr(1) : text;
  if (digits.empty() || skip_digits(digits, 0) != digits.size()) return {};
  std::uint64_t value = 0;
  const std::from_chars_result result =
      std::from_chars(digits.data(), digits.data() + digits.size(), value);
  const bool fits = result.ec == std::errc{} && !(negative && value != 0);
  return {true, fits, fits ? value : 0};
}

// ---------------------------------------------------------------------------------------------
// Value readers.

// An allowed interval for a real value: [lo, hi], or (lo, hi] for quantities that must be > 0.
// Both bounds are finite, so ±inf and NaN are always out of range.
struct Range {
  double lo;
  double hi;
  bool lo_open = false;

  [[nodiscard]] bool contains(double v) const { return (lo_open ? v > lo : v >= lo) && v <= hi; }
  [[nodiscard]] std::string text() const {
    return (lo_open ? "(" : "[") + format(lo) + ", " + format(hi) + "]";
  }
};

constexpr Range closed(double lo, double hi) {
  return {lo, hi, false};
}
constexpr Range positive(double hi) {
  return {0.0, hi, true};
}

struct IntRange {
  std::uint64_t lo;
  std::uint64_t hi;

  [[nodiscard]] std::string text() const {
    return "[" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  }
};

double read_real(const Item& item, const Range& range) {
  const std::string& text = plain_scalar(item, "a number");
  const std::optional<double> value = parse_real(text);
  if (!value) fail(item.path + ": expected a number, got " + describe(item.node), item.mark);
  if (!range.contains(*value)) {
    fail(item.path + " = " + text + " is out of range: allowed " + range.text(), item.mark);
  }
  return *value;
}

template <class Unsigned>
Unsigned read_integer(const Item& item, const IntRange& range) {
  // A schema bug, not a user error: the range must fit the field.
  if (!std::in_range<Unsigned>(range.hi)) throw std::logic_error("integer range wider than field");
  const std::string& text = plain_scalar(item, "an integer");
  const ParsedInteger parsed = parse_unsigned(text);
  if (!parsed.is_integer) {
    fail(item.path + ": expected an integer, got " + describe(item.node), item.mark);
  }
  if (!parsed.fits || parsed.value < range.lo || parsed.value > range.hi) {
    fail(item.path + " = " + text + " is out of range: allowed " + range.text(), item.mark);
  }
  return static_cast<Unsigned>(parsed.value);
}

bool read_bool(const Item& item) {
  const std::string& text = plain_scalar(item, "true or false");
  // The YAML 1.2 core schema's spellings; YAML 1.1's yes/no/on/off are too easy to write by
  // accident (a country code "no", a switch "off").
  for (const std::string_view t : {"true", "True", "TRUE"}) {
    if (text == t) return true;
  }
  for (const std::string_view f : {"false", "False", "FALSE"}) {
    if (text == f) return false;
  }
  fail(item.path + ": expected true or false, got " + describe(item.node), item.mark);
}

// A two-element sequence; each element is its own item, so an error points at the element.
template <class T, class ReadElement>
std::array<T, 2> read_pair(const Item& item, std::string_view elements, ReadElement read_element) {
  if (!item.node.IsSequence() || item.node.size() != 2) {
    fail(item.path + ": expected a sequence of 2 " + std::string(elements) + ", got " +
             describe(item.node),
         item.mark);
  }
  std::array<T, 2> out{};
  for (std::size_t i = 0; i < out.size(); ++i) {
    const YAML::Node element = item.node[i];
    out[i] = read_element(Item{element, item.path + "[" + std::to_string(i) + "]", element.Mark()});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Schema building blocks: a mapping is a list of fields, each a key and how to read its value.

struct Field {
  std::string_view key;
  std::function<void(const Item&)> read;
};

struct Schema {
  std::vector<Field> fields;
  std::function<void(const Item&)> check = {};  // cross-field checks on the whole mapping
};

std::string key_list(const Schema& schema) {
  std::string list;
  for (const Field& field : schema.fields) {
    list += (list.empty() ? "" : ", ") + std::string(field.key);
  }
  return list;
}

bool has_field(const Schema& schema, const std::string& key) {
  return std::any_of(schema.fields.begin(), schema.fields.end(),
                     [&key](const Field& field) { return field.key == key; });
}

// The value under key in a mapping already walked (so the key exists and is unique).
Item child(const Item& map, std::string_view key) {
  const YAML::Node node = map.node[std::string(key)];
  return {node, join(map.path, key), node.Mark()};
}

void read_mapping(const Item& item, const Schema& schema) {
  const std::string name = item.path.empty() ? "the document" : item.path;
  if (!item.node.IsMap()) {
    fail(name + ": expected a mapping with keys " + key_list(schema) + ", got " +
             describe(item.node),
         item.mark);
  }
  struct Entry {
    std::string key;
    YAML::Node key_node;
    YAML::Node value;
  };
  std::vector<Entry> entries;
  for (const auto& key_value : item.node) {
    const YAML::Node& key_node = key_value.first;
    if (!key_node.IsScalar()) {
      fail(name + ": keys must be names, got " + describe(key_node) + "; allowed keys are " +
               key_list(schema),
           key_node.Mark());
    }
    const std::string& key = key_node.Scalar();
    if (!has_field(schema, key)) {
      fail("unknown key '" + join(item.path, key) + "': allowed keys are " + key_list(schema),
           key_node.Mark());
    }
    // yaml-cpp keeps both copies of a repeated key; which one wins would be an accident.
    const bool repeated = std::any_of(entries.begin(), entries.end(),
                                      [&key](const Entry& entry) { return entry.key == key; });
    if (repeated) fail("duplicate key '" + join(item.path, key) + "'", key_node.Mark());
    entries.push_back({key, key_node, key_value.second});
  }
  for (const Field& field : schema.fields) {
    const auto entry = std::find_if(entries.begin(), entries.end(),
                                    [&field](const Entry& e) { return e.key == field.key; });
    if (entry == entries.end()) {
      const std::string where =
          item.mark.is_null() ? "" : " (in the mapping at " + line_column(item.mark) + ")";
      fail("missing key '" + join(item.path, field.key) + "'" + where);
    }
    // An empty value ("key:") is marked at the next line; point at the key instead.
    const YAML::Mark mark = entry->value.IsNull() ? entry->key_node.Mark() : entry->value.Mark();
    field.read(Item{entry->value, join(item.path, field.key), mark});
  }
  if (schema.check) schema.check(item);
}

Field number(std::string_view key, Range range, double& out) {
  return {key, [range, &out](const Item& item) { out = read_real(item, range); }};
}

// Two numbers, each in range (a per-joint or per-axis value).
Field number_pair(std::string_view key, Range range, std::array<double, 2>& out) {
  return {key, [range, &out](const Item& item) {
            out = read_pair<double>(item, "numbers", [&range](const Item& element) {
              return read_real(element, range);
            });
          }};
}

// [lo, hi], each in range and lo < hi.
Field interval(std::string_view key, Range range, std::array<double, 2>& out) {
  return {key, [range, &out](const Item& item) {
            out = read_pair<double>(item, "numbers", [&range](const Item& element) {
              return read_real(element, range);
            });
            if (!(out[0] < out[1])) {
              fail(item.path + " = " + format(out) + " is not an interval [lo, hi] with lo < hi",
                   item.mark);
            }
          }};
}

template <class Unsigned>
Field integer(std::string_view key, IntRange range, Unsigned& out) {
  return {key, [range, &out](const Item& item) { out = read_integer<Unsigned>(item, range); }};
}

// Any 64-bit seed; the key only has to hold an unsigned integer.
Field seed(std::string_view key, std::uint64_t& out) {
  return integer(key, IntRange{0, std::numeric_limits<std::uint64_t>::max()}, out);
}

// Neurons per axis, each in range, and at most max_total in all.
Field grid(std::string_view key, IntRange per_axis, std::uint64_t max_total,
           std::array<std::uint32_t, 2>& out) {
  return {key, [per_axis, max_total, &out](const Item& item) {
            out = read_pair<std::uint32_t>(item, "integers", [&per_axis](const Item& element) {
              return read_integer<std::uint32_t>(element, per_axis);
            });
            const std::uint64_t total = std::uint64_t{out[0]} * out[1];
            if (total > max_total) {
              fail(item.path + " = [" + std::to_string(out[0]) + ", " + std::to_string(out[1]) +
                       "] has " + std::to_string(total) + " neurons: allowed at most " +
                       std::to_string(max_total) + " (the firmware's static capacity)",
                   item.mark);
            }
          }};
}

Field flag(std::string_view key, bool& out) {
  return {key, [&out](const Item& item) { out = read_bool(item); }};
}

template <class Enum>
Field choice(std::string_view key, std::vector<std::pair<std::string_view, Enum>> options,
             Enum& out) {
  return {key, [options = std::move(options), &out](const Item& item) {
            std::string names;
            for (const auto& option : options) {
              names += (names.empty() ? "" : ", ") + std::string(option.first);
            }
            if (!item.node.IsScalar()) {
              fail(item.path + ": expected one of: " + names + ", got " + describe(item.node),
                   item.mark);
            }
            const std::string& text = item.node.Scalar();
            for (const auto& option : options) {
              if (text == option.first) {
                out = option.second;
                return;
              }
            }
            fail(item.path + " = '" + text + "' is not one of: " + names, item.mark);
          }};
}

// A scenario's name ends up in file names and log lines, hence the conservative alphabet.
Field identifier(std::string_view key, std::string& out) {
  return {key, [&out](const Item& item) {
            constexpr std::size_t kMaxLength = 64;
            const auto allowed = [](char c) {
              return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || is_digit(c) || c == '_' ||
                     c == '-' || c == '.';
            };
            const bool ok =
                item.node.IsScalar() && !item.node.Scalar().empty() &&
                item.node.Scalar().size() <= kMaxLength &&
                std::all_of(item.node.Scalar().begin(), item.node.Scalar().end(), allowed);
            if (!ok) {
              fail(item.path + ": expected 1 to 64 characters from a-z A-Z 0-9 _ - ., got " +
                       describe(item.node),
                   item.mark);
            }
            out = item.node.Scalar();
          }};
}

Field section(std::string_view key, Schema schema) {
  return {key, [schema = std::move(schema)](const Item& item) { read_mapping(item, schema); }};
}

// ---------------------------------------------------------------------------------------------
// Cross-field checks.

void check_camera(const Item& camera, const model::CameraParams& c) {
  const std::array<double, 2>& pp = c.principal_point_px;
  const std::array<double, 2>& size = c.image_size_px;
  if (!(pp[0] < size[0] && pp[1] < size[1])) {
    const Item at = child(camera, "principal_point_px");
    fail(at.path + " = " + format(pp) + " lies outside the image: allowed 0 <= u < " +
             format(size[0]) + " and 0 <= v < " + format(size[1]) + " (image_size_px)",
         at.mark);
  }
}

void check_task(const Item& task, const TaskParams& t, const model::RigParams& truth) {
  if (t.duration_s < t.control_period_s) {
    const Item at = child(task, "duration_s");
    fail(at.path + " = " + format(t.duration_s) +
             " is shorter than one control period: allowed at least control_period_s = " +
             format(t.control_period_s),
         at.mark);
  }
  // The firmware's clock counts nanoseconds; a period it cannot represent would drift. A decimal
  // period ≤ 1 s is off by at most ~1e-7 ns once in binary, so 1e-6 ns of a nanosecond tolerates
  // that and nothing else (a tolerance relative to the period would pass 1 s + 500 ns).
  const double period_ns = t.control_period_s * 1e9;
  const double whole_ns = std::round(period_ns);
  if (std::abs(period_ns - whole_ns) > 1e-6) {
    const Item at = child(task, "control_period_s");
    fail(at.path + " = " + format(t.control_period_s) +
             " is not a whole number of nanoseconds: allowed multiples of 1e-9 s",
         at.mark);
  }
  if (whole_ns < static_cast<double>(t.plant_substeps)) {
    const Item at = child(task, "plant_substeps");
    fail(at.path + " = " + std::to_string(t.plant_substeps) + " makes a plant step of " +
             format_derived(whole_ns / static_cast<double>(t.plant_substeps)) +
             " ns: control_period_s / plant_substeps must be at least 1 ns, so allowed at most " +
             format(whole_ns),
         at.mark);
  }
  // The start lies on the true surface; both links must be able to put the tool there, strictly
  // inside the annulus (on its edges the arm is singular).
  const double r1 = t.start_r1_m;
  const double r2 = std::sin(truth.surface.a_1_m * r1 + truth.surface.b_rad);
  const double distance = std::hypot(r1, r2);
  const double l1 = truth.arm.link1_length_m;
  const double l2 = truth.arm.link2_length_m;
  const double inner = std::abs(l1 - l2);
  const double outer = l1 + l2;
  if (!(distance > inner && distance < outer)) {
    const Item at = child(task, "start_r1_m");
    fail(at.path + " = " + format(r1) + " is not reachable by the true arm: the start point (" +
             format(r1) + ", " + format_derived(r2) + ") on the true surface is " +
             format_derived(distance) + " m from the base, allowed strictly between |l1 - l2| = " +
             format_derived(inner) + " and l1 + l2 = " + format_derived(outer) + " m",
         at.mark);
  }
  // A lap must span many control periods for x_d to be a trajectory rather than a jump.
  if (t.xd_lap_amplitude_px != 0.0 && !(t.xd_lap_period_s >= 10.0 * t.control_period_s)) {
    const Item at = child(task, "xd_lap_period_s");
    fail(at.path + " = " + format(t.xd_lap_period_s) +
             " with xd_lap_amplitude_px = " + format(t.xd_lap_amplitude_px) +
             ": laps need a period of at least 10 control periods (" +
             format_derived(10.0 * t.control_period_s) + " s)",
         at.mark);
  }
  const std::array<double, 2>& px = t.start_pixel_px;
  const std::array<double, 2>& size = truth.camera.image_size_px;
  if (!(px[0] < size[0] && px[1] < size[1])) {
    const Item at = child(task, "start_pixel_px");
    fail(at.path + " = " + format(px) + " lies outside the true camera's image: allowed 0 <= u < " +
             format(size[0]) + " and 0 <= v < " + format(size[1]),
         at.mark);
  }
}

// ---------------------------------------------------------------------------------------------
// The schema: every key in paper.yaml's order with its allowed values. Bounds are physical where
// physics gives one (angles, non-negative friction) and otherwise generous limits for a bench-top
// rig, there to catch unit slips (mm for m, ms for s) rather than to judge the experiment.

constexpr double kPi = std::numbers::pi;
constexpr Range kLengthM = closed(0.01, 5.0);
constexpr Range kMassKg = closed(0.01, 100.0);
constexpr Range kPerJoint = closed(0.0, 1000.0);  // friction [Nm, Nm·s/rad], torque limit [Nm]
constexpr Range kAngleRad = closed(-kPi, kPi);
constexpr Range kTwoTurnsRad = closed(-2.0 * kPi, 2.0 * kPi);  // phase b, RBF spans over q
constexpr Range kPixelPx = closed(0.0, 1e5);
constexpr Range kNoiseStd = closed(0.0, 1000.0);
constexpr Range kLeakage = closed(0.0, 100.0);
constexpr Range kAdaptationRate = closed(0.0, 1000.0);
constexpr Range kImageJacobianRate = closed(0.0, 1e7);
constexpr Range kWeightBound = closed(-1e9, 1e9);
constexpr std::uint64_t kFirmwareMaxNeurons = 256;  // the firmware's static RBF capacity

Schema arm_schema(model::ArmParams& a) {
  return {{
      number("link1_length_m", kLengthM, a.link1_length_m),
      number("link2_length_m", kLengthM, a.link2_length_m),
      number("link1_mass_kg", kMassKg, a.link1_mass_kg),
      number("link2_mass_kg", kMassKg, a.link2_mass_kg),
      number("gravity_m_s2", closed(0.0, 20.0), a.gravity_m_s2),  // 0: arm lies flat
      number_pair("viscous_friction_nm_s_rad", kPerJoint, a.viscous_friction_nm_s_rad),
      number_pair("coulomb_friction_nm", kPerJoint, a.coulomb_friction_nm),
      number("coulomb_smoothing_rad_s", closed(1e-6, 10.0), a.coulomb_smoothing_rad_s),
      number_pair("torque_limit_nm", kPerJoint, a.torque_limit_nm),  // 0: no limit
  }};
}

Schema surface_schema(model::SurfaceParams& s) {
  return {{
      number("a_1_m", closed(0.01, 100.0), s.a_1_m),
      number("b_rad", kTwoTurnsRad, s.b_rad),
  }};
}

Schema camera_schema(model::CameraParams& c) {
  return {{
              number("focal_length_m", closed(1e-4, 1.0), c.focal_length_m),
              number("pixel_density_px_m", closed(1e3, 1e7), c.pixel_density_px_m),
              number("depth_m", closed(0.01, 100.0), c.depth_m),
              number("rotation_rad", kAngleRad, c.rotation_rad),
              number_pair("principal_point_px", kPixelPx, c.principal_point_px),
              number_pair("image_size_px", closed(1.0, 1e5), c.image_size_px),
              number("radial_k1", closed(-1.0, 1.0), c.radial_k1),
          },
          [&c](const Item& camera) { check_camera(camera, c); }};
}

Schema rig_schema(model::RigParams& r) {
  return {{
      section("arm", arm_schema(r.arm)),
      section("surface", surface_schema(r.surface)),
      section("camera", camera_schema(r.camera)),
  }};
}

Schema contact_schema(model::ContactParams& c) {
  return {{
      choice("model", {{"rigid", model::ContactModel::kRigid}, {"compliant", model::ContactModel::kCompliant}},
             c.model),
      flag("bilateral", c.bilateral),
      number("baumgarte_omega_rad_s", closed(1.0, 1e5), c.baumgarte_omega_rad_s),
      number("stiffness_n_m", closed(1.0, 1e9), c.stiffness_n_m),
      number("damping_n_s_m", closed(0.0, 1e7), c.damping_n_s_m),
  }};
}

Schema camera_stream_schema(model::CameraStreamParams& c) {
  return {{
      number("frame_rate_hz", closed(1.0, 1e5), c.frame_rate_hz),
      number("latency_s", closed(0.0, 1.0), c.latency_s),
      number("pixel_noise_std_px", kNoiseStd, c.pixel_noise_std_px),
      seed("noise_seed", c.noise_seed),
  }};
}

Schema encoder_schema(model::EncoderParams& e) {
  return {{
      flag("ideal", e.ideal),
      integer("counts_per_rev", IntRange{16, std::uint64_t{1} << 31}, e.counts_per_rev),
      number("velocity_filter_hz", closed(0.1, 1e5), e.velocity_filter_hz),
  }};
}

Schema force_sensor_schema(model::ForceSensorParams& f) {
  return {{
      number("mount_angle_rad", kAngleRad, f.mount_angle_rad),
      number_pair("bias_n", closed(-1e5, 1e5), f.bias_n),
      number("noise_std_n", kNoiseStd, f.noise_std_n),
      number("range_n", closed(1e-3, 1e5), f.range_n),
      seed("noise_seed", f.noise_seed),
  }};
}

Schema task_schema(TaskParams& t, const model::RigParams& truth) {
  return {{
              number("duration_s", closed(1e-3, 3600.0), t.duration_s),
              number("control_period_s", closed(1e-6, 1.0), t.control_period_s),
              integer("plant_substeps", IntRange{1, 10000}, t.plant_substeps),
              number("start_r1_m", closed(-10.0, 10.0), t.start_r1_m),  // reach ≤ 2 × 5 m
              number_pair("start_pixel_px", kPixelPx, t.start_pixel_px),
              number("xd_rate_px_s", closed(-1e4, 1e4), t.xd_rate_px_s),
              number("xd_lap_amplitude_px", closed(-1e5, 1e5), t.xd_lap_amplitude_px),
              number("xd_lap_period_s", closed(0.0, 3600.0), t.xd_lap_period_s),
              number("lambda_d_offset_n", closed(0.0, 1e5), t.lambda_d_offset_n),  // pressing
              number("lambda_d_amplitude_n", closed(0.0, 1e5), t.lambda_d_amplitude_n),
              number("lambda_d_omega_rad_s", closed(0.0, 1e4), t.lambda_d_omega_rad_s),
              interval("image_path_r1_range_m", closed(-10.0, 10.0), t.image_path_r1_range_m),
              // ≥ 1e-5 m keeps the sampled path at most 2e6 points.
              number("image_path_spacing_m", closed(1e-5, 1.0), t.image_path_spacing_m),
          },
          [&t, &truth](const Item& task) { check_task(task, t, truth); }};
}

Schema hold_pd_schema(HoldPdGains& g) {
  return {{
      number_pair("kp_nm_rad", positive(1e5), g.kp_nm_rad),
      number_pair("kd_nm_s_rad", positive(1e4), g.kd_nm_s_rad),
  }};
}

Schema adaptive_schema(AdaptiveGains& g) {
  return {{
      number("alpha", positive(100.0), g.alpha),
      number("beta", positive(100.0), g.beta),
      number("gamma", positive(1e4), g.gamma),
      number("kappa", positive(100.0), g.kappa),
      number_pair("kp", positive(1000.0), g.kp),
      number_pair("kv", positive(1e5), g.kv),
      grid("rbf_grid", IntRange{1, 64}, kFirmwareMaxNeurons, g.rbf_grid),
      interval("rbf_q1_range_rad", kTwoTurnsRad, g.rbf_q1_range_rad),
      interval("rbf_q2_range_rad", kTwoTurnsRad, g.rbf_q2_range_rad),
      number("rbf_width", positive(100.0), g.rbf_width),
      number("k1", kLeakage, g.k1),
      number("k2", kLeakage, g.k2),
      number("k3", kLeakage, g.k3),
      number("k4", kLeakage, g.k4),
      number("l_d", kAdaptationRate, g.l_d),
      number("l_m", kAdaptationRate, g.l_m),
      // (31) is driven by Δx·k_p·q̇, about 1e-5 of what drives the others (s·λ): rates up to 1e7
      // are the same authority as 1000 is for them.
      number("l_x", kImageJacobianRate, g.l_x),
      number("l_f", kAdaptationRate, g.l_f),
      choice(
          "leakage_target",
          {{"zero", control::LeakageTarget::kZero}, {"initial", control::LeakageTarget::kInitial}},
          g.leakage_target),
      choice("update_direction",
             {{"full", control::UpdateDirection::kFull},
              {"motion", control::UpdateDirection::kMotion}},
             g.update_direction),
      number("km_bar", kAdaptationRate, g.km_bar),
      number("kf", kAdaptationRate, g.kf),
      choice("rotation",
             {{"printed", control::RotationMode::kPrinted},
              {"smoothed", control::RotationMode::kSmoothed},
              {"identity", control::RotationMode::kIdentity}},
             g.rotation),
      number("rotation_boundary", positive(1e6), g.rotation_boundary),
      choice("switching",
             {{"sign", control::SwitchingMode::kSign},
              {"boundary_layer", control::SwitchingMode::kBoundaryLayer}},
             g.switching),
      number("switching_boundary", positive(1e6), g.switching_boundary),
      interval("bounds_m", kWeightBound, g.bounds_m),
      interval("bounds_x", kWeightBound, g.bounds_x),
      interval("bounds_f", kWeightBound, g.bounds_f),
      interval("bounds_d", kWeightBound, g.bounds_d),
      number("ddq_r_filter_hz", positive(1e5), g.ddq_r_filter_hz),
      number("feature_max_age_s", positive(10.0), g.feature_max_age_s),
      number_pair("torque_limit_nm", positive(1e4), g.torque_limit_nm),
      number("singularity_threshold", closed(1e-12, 0.5), g.singularity_threshold),
  }};
}

Schema controller_schema(ControllerParams& c) {
  return {{
      choice("kind", {{"hold_pd", ControllerKind::kHoldPd}, {"adaptive", ControllerKind::kAdaptive}},
             c.kind),
      choice("scalar", {{"double", ControllerScalar::kDouble}, {"float", ControllerScalar::kFloat}},
             c.scalar),
      choice("initial_weights",
             {{"nominal", InitialWeights::kNominal}, {"true", InitialWeights::kTrue}},
             c.initial_weights),
      section("hold_pd", hold_pd_schema(c.hold_pd)),
      section("adaptive", adaptive_schema(c.adaptive)),
  }};
}

Schema scenario_schema(Scenario& s) {
  return {{
      identifier("name", s.name),
      section("plant", {{
                           section("true", rig_schema(s.truth)),
                           section("nominal", rig_schema(s.nominal)),
                           section("contact", contact_schema(s.contact)),
                       }}),
      section("sensors", {{
                             section("camera", camera_stream_schema(s.camera_stream)),
                             section("encoder", encoder_schema(s.encoder)),
                             section("force_sensor", force_sensor_schema(s.force_sensor)),
                         }}),
      section("task", task_schema(s.task, s.truth)),
      section("controller", controller_schema(s.controller)),
  }};
}

// ---------------------------------------------------------------------------------------------

YAML::Node single_document(const std::string& yaml_text, const Schema& schema) {
  std::vector<YAML::Node> documents = YAML::LoadAll(yaml_text);
  // An empty document (a stray trailing "---") carries nothing; two real ones are ambiguous.
  std::erase_if(documents, [](const YAML::Node& document) { return document.IsNull(); });
  if (documents.empty()) {
    fail("the document is empty: expected a mapping with keys " + key_list(schema));
  }
  if (documents.size() > 1) {
    fail("expected one YAML document, found " + std::to_string(documents.size()),
         documents[1].Mark());
  }
  return documents[0];
}

std::string read_text_file(const std::string& path);

// `overlay` written over `base`: mappings merge key by key, anything else replaces.
void merge_into(YAML::Node base, const YAML::Node& overlay) {
  for (const auto& entry : overlay) {
    const std::string key = entry.first.Scalar();
    if (base[key] && base[key].IsMap() && entry.second.IsMap()) {
      merge_into(base[key], entry.second);
    } else {
      base[key] = YAML::Clone(entry.second);
    }
  }
}

// A scenario may start from another: `base: paper` (a file in the same folder, ".yaml" implied)
// and then give only the keys it changes. Bases may chain, up to a depth that catches cycles.
YAML::Node resolve_base(YAML::Node root, const std::filesystem::path& folder, const Schema& schema,
                        int depth) {
  if (!root.IsMap() || !root["base"]) return root;
  const YAML::Node base_key = root["base"];
  constexpr int kMaxBaseDepth = 8;
  if (folder.empty()) fail("base: only a scenario file may name a base", base_key.Mark());
  if (!base_key.IsScalar()) fail("base: expected a scenario file name", base_key.Mark());
  if (depth >= kMaxBaseDepth) fail("base: more than 8 bases in a chain (a cycle?)", base_key.Mark());
  std::filesystem::path base_path = folder / base_key.Scalar();
  if (!base_path.has_extension()) base_path += ".yaml";
  YAML::Node base = YAML::Clone(resolve_base(single_document(read_text_file(base_path.string()), schema),
                                             base_path.parent_path(), schema, depth + 1));
  root.remove("base");
  merge_into(base, root);
  return base;
}

Scenario parse(const std::string& yaml_text, const std::filesystem::path& folder) {
  Scenario scenario;
  const Schema schema = scenario_schema(scenario);
  const YAML::Node root = resolve_base(single_document(yaml_text, schema), folder, schema, 0);
  read_mapping(Item{root, "", root.Mark()}, schema);
  return scenario;
}

std::string read_text_file(const std::string& path) {
  const std::string cannot = "cannot read scenario file '" + path + "': ";
  std::error_code ec;
  // An ifstream opens a directory without complaint and then reads nothing.
  if (std::filesystem::is_directory(path, ec)) fail(cannot + "it is a directory");
  errno = 0;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int error = errno;
    fail(cannot + (error != 0 ? std::generic_category().message(error) : "open failed"));
  }
  // (Not istreambuf_iterator: GCC 12 -O2 -Wnull-dereference flags it inside libstdc++.)
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

ScenarioLoad failure(std::string error) {
  return {std::nullopt, std::move(error)};
}

// Nothing may escape: callers get every problem in ScenarioLoad::error.
ScenarioLoad load(const std::string& yaml_text, const std::filesystem::path& folder) {
  try {
    return {parse(yaml_text, folder), {}};
  } catch (const ScenarioError& e) {
    return failure(e.what());
  } catch (const YAML::ParserException& e) {
    const std::string where = e.mark.is_null() ? "" : " (" + line_column(e.mark) + ")";
    return failure("scenario error: YAML syntax error: " + e.msg + where);
  } catch (const std::exception& e) {  // YAML::Exception, std::bad_alloc, a schema bug
    return failure(std::string("scenario error: ") + e.what());
  } catch (...) {
    return failure("scenario error: unknown failure while reading the scenario");
  }
}

}  // namespace

Scenario with_frozen_weights(Scenario scenario) {
  AdaptiveGains& g = scenario.controller.adaptive;
  g.k1 = g.k2 = g.k3 = g.k4 = 0.0;
  g.l_d = g.l_m = g.l_x = g.l_f = 0.0;
  scenario.name += "-frozen";
  return scenario;
}

ScenarioLoad load_scenario_text(const std::string& yaml_text) { return load(yaml_text, {}); }

ScenarioLoad load_scenario_file(const std::string& path) {
  try {
    const std::string text = read_text_file(path);
    std::filesystem::path folder = std::filesystem::path(path).parent_path();
    return load(text, folder.empty() ? std::filesystem::path(".") : folder);
  } catch (const ScenarioError& e) {
    return failure(e.what());
  } catch (const std::exception& e) {
    return failure(std::string("scenario error: ") + e.what());
  } catch (...) {
    return failure("scenario error: unknown failure while reading '" + path + "'");
  }
}

std::string scenario_file_path(const std::string& name_or_path, const std::string& bundled_dir) {
  const bool is_path = name_or_path.find('/') != std::string::npos ||
                       std::filesystem::path(name_or_path).extension() == ".yaml";
  return is_path ? name_or_path : bundled_dir + "/" + name_or_path + ".yaml";
}

}  // namespace vforce::setup
