// host_sim/README.md's table of the timeseries.csv columns against the column list
// (timeseries_columns()): the same names with the same units, in the same order. And the checker
// itself: it must find a dropped, a reordered and a mislabelled row.
#include "vforce/sim/timeseries.hpp"

#include <gtest/gtest.h>

#include <cstddef>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "vforce/sim/can_devices.hpp"
#include "vforce/sim/sim_run.hpp"

namespace {

using vforce::sim::TimeseriesColumn;
using vforce::sim::TimeseriesRun;

constexpr std::string_view kMarker =
    "<!-- timeseries.csv columns: checked against the column list by tests/host_sim/test_timeseries_columns.cpp -->";
constexpr std::string_view kHeaderRow = "| column | unit | meaning |";
constexpr std::string_view kRuleRow = "|---|---|---|";

std::string read_file(const std::string& path) {
  std::ifstream file(path, std::ios::binary);
  std::ostringstream text;
  text << file.rdbuf();
  return text.str();
}

std::string trim(std::string_view s) {
  const std::size_t first = s.find_first_not_of(' ');
  if (first == std::string_view::npos) return "";
  const std::size_t last = s.find_last_not_of(' ');
  return std::string(s.substr(first, last - first + 1));
}

struct TableRow {
  int line = 0;  // in the file, from 1
  std::string name;
  std::string unit;
};

// The table's rows after the marker, or an error ("" when they could be read).
std::string read_table(const std::string& markdown, std::vector<TableRow>& rows) {
  std::istringstream in(markdown);
  std::string line;
  int number = 0;
  bool found = false;
  while (std::getline(in, line)) {
    ++number;
    if (line == kMarker) {
      found = true;
      break;
    }
  }
  if (!found) return "no line " + std::string(kMarker);
  if (!std::getline(in, line) || line != kHeaderRow) return "line " + std::to_string(number + 1) + ": expected " + std::string(kHeaderRow);
  if (!std::getline(in, line) || line != kRuleRow) return "line " + std::to_string(number + 2) + ": expected " + std::string(kRuleRow);
  number += 2;
  while (std::getline(in, line) && !line.empty() && line.front() == '|') {
    ++number;
    // | `name` | unit | meaning |: the first two cells.
    const std::size_t second = line.find('|', 1);
    const std::size_t third = second == std::string::npos ? std::string::npos : line.find('|', second + 1);
    if (third == std::string::npos) return "line " + std::to_string(number) + ": not a row of three cells";
    const std::string name_cell = trim(std::string_view(line).substr(1, second - 1));
    const std::string unit_cell = trim(std::string_view(line).substr(second + 1, third - second - 1));
    if (name_cell.size() < 3 || name_cell.front() != '`' || name_cell.back() != '`') {
      return "line " + std::to_string(number) + ": the first cell must be a column name in backticks, not " + name_cell;
    }
    rows.push_back({number, name_cell.substr(1, name_cell.size() - 2), unit_cell});
  }
  return "";
}

// The first difference between the table in markdown and the column list, or "".
std::string first_mismatch(const std::string& markdown) {
  std::vector<TableRow> rows;
  if (const std::string error = read_table(markdown, rows); !error.empty()) return error;
  const auto columns = vforce::sim::timeseries_columns();
  for (std::size_t i = 0; i < rows.size() && i < columns.size(); ++i) {
    const TableRow& row = rows[i];
    const TimeseriesColumn& column = columns[i];
    if (row.name != column.name || row.unit != column.unit) {
      return "line " + std::to_string(row.line) + ", row " + std::to_string(i + 1) + ": `" + row.name + "` (" + row.unit +
             "), but column " + std::to_string(i + 1) + " of the list is `" + std::string(column.name) + "` (" +
             std::string(column.unit) + ")";
    }
  }
  if (rows.size() < columns.size()) {
    return "the table ends after " + std::to_string(rows.size()) + " rows; the list goes on with `" +
           std::string(columns[rows.size()].name) + "`";
  }
  if (rows.size() > columns.size()) {
    return "line " + std::to_string(rows[columns.size()].line) + ": `" + rows[columns.size()].name +
           "` is not in the column list (it has " + std::to_string(columns.size()) + " columns)";
  }
  return "";
}

// A table made from the column list itself, with its lines: marker, header, rule, one per column.
std::vector<std::string> table_of_the_list() {
  std::vector<std::string> lines{"# title", "", std::string(kMarker), std::string(kHeaderRow), std::string(kRuleRow)};
  for (const TimeseriesColumn& c : vforce::sim::timeseries_columns()) {
    lines.push_back("| `" + std::string(c.name) + "` | " + std::string(c.unit) + " | " + std::string(c.meaning) + " |");
  }
  lines.emplace_back("");
  lines.emplace_back("after the table");
  return lines;
}

std::string join(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) text += line + "\n";
  return text;
}

constexpr std::size_t kFirstRow = 5;  // the index of table_of_the_list()'s first column (its line: kFirstRow + 1)

TEST(TimeseriesColumns, ReadmeTableIsTheColumnList) {
  const std::string path = std::string(VFORCE_SOURCE_DIR) + "/host_sim/README.md";
  const std::string readme = read_file(path);
  ASSERT_FALSE(readme.empty()) << "cannot read " << path;
  EXPECT_EQ(first_mismatch(readme), "") << path;
}

TEST(TimeseriesColumns, CheckerAcceptsTheListsOwnTable) { EXPECT_EQ(first_mismatch(join(table_of_the_list())), ""); }

// What first_mismatch() says of the table row `name` (unit) on line when column i (from 0) is due.
std::string mismatch_text(std::size_t line, std::size_t i, std::string_view name, std::string_view unit) {
  const TimeseriesColumn& column = vforce::sim::timeseries_columns()[i];
  return "line " + std::to_string(line) + ", row " + std::to_string(i + 1) + ": `" + std::string(name) + "` (" +
         std::string(unit) + "), but column " + std::to_string(i + 1) + " of the list is `" + std::string(column.name) +
         "` (" + std::string(column.unit) + ")";
}

TEST(TimeseriesColumns, CheckerFindsADroppedRow) {
  const auto columns = vforce::sim::timeseries_columns();
  std::vector<std::string> lines = table_of_the_list();
  lines.erase(lines.begin() + static_cast<std::ptrdiff_t>(kFirstRow) + 3);
  EXPECT_EQ(first_mismatch(join(lines)), mismatch_text(kFirstRow + 4, 3, columns[4].name, columns[4].unit));
  std::vector<std::string> last_dropped = table_of_the_list();
  last_dropped.erase(last_dropped.end() - 3);
  EXPECT_EQ(first_mismatch(join(last_dropped)), "the table ends after " + std::to_string(columns.size() - 1) +
                                                    " rows; the list goes on with `" + std::string(columns.back().name) +
                                                    "`");
}

TEST(TimeseriesColumns, CheckerFindsAReorderedRow) {
  const auto columns = vforce::sim::timeseries_columns();
  std::vector<std::string> lines = table_of_the_list();
  std::swap(lines[kFirstRow + 1], lines[kFirstRow + 2]);
  EXPECT_EQ(first_mismatch(join(lines)), mismatch_text(kFirstRow + 2, 1, columns[2].name, columns[2].unit));
}

TEST(TimeseriesColumns, CheckerFindsAWrongUnitAnExtraRowAndNoTable) {
  const auto columns = vforce::sim::timeseries_columns();
  std::vector<std::string> lines = table_of_the_list();
  lines[kFirstRow] = "| `" + std::string(columns[0].name) + "` | furlong | the first column |";
  EXPECT_EQ(first_mismatch(join(lines)), mismatch_text(kFirstRow + 1, 0, columns[0].name, "furlong"));
  std::vector<std::string> extra = table_of_the_list();
  extra.insert(extra.end() - 2, "| `spare` | - | not a column |");
  EXPECT_EQ(first_mismatch(join(extra)), "line " + std::to_string(kFirstRow + columns.size() + 1) +
                                             ": `spare` is not in the column list (it has " +
                                             std::to_string(columns.size()) + " columns)");
  std::vector<std::string> no_backticks = table_of_the_list();
  no_backticks[kFirstRow] = "| t_s | s | tick time |";
  EXPECT_EQ(first_mismatch(join(no_backticks)), "line " + std::to_string(kFirstRow + 1) +
                                                    ": the first cell must be a column name in backticks, not t_s");
  EXPECT_EQ(first_mismatch("# nothing\n"), "no line " + std::string(kMarker));
}

// Each run's header is its columns of the list, in order; every column is some run's, once.
TEST(TimeseriesColumns, EachRunsHeaderIsItsColumnsOfTheList) {
  std::string in_process;
  std::string can;
  std::set<std::string_view> names;
  for (const TimeseriesColumn& c : vforce::sim::timeseries_columns()) {
    EXPECT_TRUE(names.insert(c.name).second) << c.name << " twice";
    EXPECT_TRUE(c.written_by(TimeseriesRun::kInProcess) || c.written_by(TimeseriesRun::kCan)) << c.name;
    if (c.written_by(TimeseriesRun::kInProcess)) in_process += (in_process.empty() ? "" : ",") + std::string(c.name);
    if (c.written_by(TimeseriesRun::kCan)) can += (can.empty() ? "" : ",") + std::string(c.name);
  }
  EXPECT_EQ(vforce::sim::timeseries_header(), in_process);
  EXPECT_EQ(vforce::sim::SimCanDevices::timeseries_header(), can);
}

}  // namespace
