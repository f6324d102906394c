// A CSV file of numbers, written with the shortest text that reads back to the same double, so
// equal runs give byte-equal files and nothing is lost to rounding.
#pragma once

#include <charconv>
#include <cstdio>
#include <initializer_list>
#include <span>
#include <string>

namespace vforce::setup {

class CsvWriter {
 public:
  CsvWriter() = default;
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter() { close(); }

  // Opens path and writes the header line. Returns false (and leaves the writer closed) when the
  // file cannot be created.
  [[nodiscard]] bool open(const std::string& path, const std::string& header) {
    file_ = std::fopen(path.c_str(), "wb");
    if (file_ == nullptr) return false;
    std::fputs(header.c_str(), file_);
    std::fputc('\n', file_);
    return true;
  }
  [[nodiscard]] bool is_open() const { return file_ != nullptr; }

  void row(std::initializer_list<double> values) { row(std::span<const double>(values.begin(), values.size())); }
  void row(std::span<const double> values) {
    if (file_ == nullptr) return;
    char buffer[40];
    bool first = true;
    for (const double value : values) {
      if (!first) std::fputc(',', file_);
      first = false;
      const auto result = std::to_chars(buffer, buffer + sizeof buffer, value);
      std::fwrite(buffer, 1, static_cast<std::size_t>(result.ptr - buffer), file_);
    }
    std::fputc('\n', file_);
  }

  // Flushes and closes; false when a write failed (disk full, I/O error).
  bool close() {
    if (file_ == nullptr) return true;
    const bool ok = std::ferror(file_) == 0;
    const bool closed = std::fclose(file_) == 0;
    file_ = nullptr;
    return ok && closed;
  }

 private:
  std::FILE* file_ = nullptr;
};

}  // namespace vforce::setup
