#include "strict_yaml.hpp"

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <system_error>

#include <yaml-cpp/eventhandler.h>
#include <yaml-cpp/parser.h>

namespace vforce::setup::strict_yaml {
namespace {

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : path + "." + std::string(key);
}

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

}  // namespace

std::string line_column(const YAML::Mark& mark) {
  return "line " + std::to_string(mark.line + 1) + ", column " + std::to_string(mark.column + 1);
}

[[noreturn]] void fail(const std::string& what, const YAML::Mark& mark) {
  const std::string where = mark.is_null() ? "" : " (" + line_column(mark) + ")";
  throw ReadError("scenario error: " + what + where);
}

[[noreturn]] void fail(const std::string& what) {
  fail(what, YAML::Mark::null_mark());
}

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

std::string format_derived(double value) {
  std::array<char, 32> buffer{};
  const std::to_chars_result result = std::to_chars(buffer.data(), buffer.data() + buffer.size(),
                                                    value, std::chars_format::general, 4);
  return {buffer.data(), result.ptr};
}

std::string format(const std::array<double, 2>& values) {
  return "[" + format(values[0]) + ", " + format(values[1]) + "]";
}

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

const std::string& plain_scalar(const Item& item, std::string_view expected) {
  if (!item.node.IsScalar() || item.node.Tag() != "?") {
    fail(item.path + ": expected " + std::string(expected) + ", got " + describe(item.node),
         item.mark);
  }
  return item.node.Scalar();
}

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

double read_real(const Item& item, const Range& range) {
  const std::string& text = plain_scalar(item, "a number");
  const std::optional<double> value = parse_real(text);
  if (!value) fail(item.path + ": expected a number, got " + describe(item.node), item.mark);
  if (!range.contains(*value)) {
    fail(item.path + " = " + text + " is out of range: allowed " + range.text(), item.mark);
  }
  return *value;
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

Field number_pair(std::string_view key, Range range, std::array<double, 2>& out) {
  return {key, [range, &out](const Item& item) {
            out = read_pair<double>(item, "numbers", [&range](const Item& element) {
              return read_real(element, range);
            });
          }};
}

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

Field seed(std::string_view key, std::uint64_t& out) {
  return integer(key, IntRange{0, std::numeric_limits<std::uint64_t>::max()}, out);
}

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

namespace {

// Counts a stream's documents that hold anything (a stray "---" holds nothing).
class DocumentCounter final : public YAML::EventHandler {
 public:
  void OnDocumentStart(const YAML::Mark& mark) override {
    content_ = false;
    start_ = mark;
  }
  void OnDocumentEnd() override {
    if (!content_) return;
    if (++documents_ == 2) second_ = start_;
  }
  void OnNull(const YAML::Mark&, YAML::anchor_t) override {}
  void OnAlias(const YAML::Mark&, YAML::anchor_t) override { content_ = true; }
  void OnScalar(const YAML::Mark&, const std::string&, YAML::anchor_t, const std::string&) override { content_ = true; }
  void OnSequenceStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    content_ = true;
  }
  void OnSequenceEnd() override {}
  void OnMapStart(const YAML::Mark&, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    content_ = true;
  }
  void OnMapEnd() override {}
  [[nodiscard]] int documents() const { return documents_; }
  [[nodiscard]] const YAML::Mark& second() const { return second_; }

 private:
  bool content_ = false;
  int documents_ = 0;
  YAML::Mark start_ = YAML::Mark::null_mark();
  YAML::Mark second_ = YAML::Mark::null_mark();
};

}  // namespace

YAML::Node single_document(const std::string& yaml_text, const Schema& schema) {
  // Not YAML::LoadAll: in yaml-cpp 0.7 it loops for ever, growing, on some one-line files (",",
  // ",: m"), handing out empty documents without consuming the text. YAML::Load reads the first
  // document; a bounded pass over the events counts the others.
  const YAML::Node first = YAML::Load(yaml_text);
  if (first.IsNull()) fail("the document is empty: expected a mapping with keys " + key_list(schema));
  std::istringstream stream(yaml_text);
  YAML::Parser parser(stream);
  DocumentCounter counter;
  constexpr int kMaxDocuments = 64;  // empty ones included: where yaml-cpp does not move on
  for (int i = 0; i < kMaxDocuments && parser.HandleNextDocument(counter); ++i) {
  }
  if (counter.documents() > 1) {
    fail("expected one YAML document, found " + std::to_string(counter.documents()), counter.second());
  }
  return first;
}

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

}  // namespace vforce::setup::strict_yaml
