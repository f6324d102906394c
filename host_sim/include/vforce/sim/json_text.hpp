// The two JSON spellings the summaries need: a number (shortest round-trip form; null for what JSON
// cannot hold) and a quoted string.
#pragma once

#include <charconv>
#include <cmath>
#include <string>
#include <vector>

namespace vforce::sim {

[[nodiscard]] inline std::string json_number(double value) {
  if (!std::isfinite(value)) return "null";  // JSON has no NaN or infinity
  char buffer[40];
  const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
  return std::string(buffer, result.ptr);
}

[[nodiscard]] inline std::string json_number_list(const std::vector<double>& values) {
  std::string text = "[";
  for (std::size_t i = 0; i < values.size(); ++i) text += (i ? ", " : "") + json_number(values[i]);
  return text + "]";
}

[[nodiscard]] inline std::string json_string(const std::string& text) {
  std::string quoted = "\"";
  for (const char c : text) {
    if (c == '"' || c == '\\') quoted += '\\';
    if (static_cast<unsigned char>(c) >= 0x20) quoted += c;  // control characters are dropped
  }
  return quoted + "\"";
}

}  // namespace vforce::sim
