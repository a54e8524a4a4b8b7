// JSON parsing and the object reader (include/rampart/io/json.h).
#include "rampart/io/json.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <set>

#include "rampart/io/file.h"
#include "rampart/io/input_error.h"

namespace rampart::io {
namespace {

// Where the parser is: one frame per open array or object, for field paths and the
// duplicate-key check.
class ParseTracker {
 public:
  ParseTracker(const std::string& source, int max_depth) : source_(source), max_depth_(max_depth) {}

  bool Event(Json::parse_event_t event, const Json& parsed) {
    switch (event) {
      case Json::parse_event_t::object_start:
      case Json::parse_event_t::array_start:
        if (static_cast<int>(frames_.size()) >= max_depth_)
          throw InputError(source_, Path(), fmt::format("JSON nested at most {} levels deep (the depth limit)", max_depth_),
                           "deeper nesting");
        frames_.push_back({event == Json::parse_event_t::object_start, {}, {}, 0});
        break;
      case Json::parse_event_t::key: {
        Frame& f = frames_.back();
        f.key = parsed.get<std::string>();
        if (!f.keys.insert(f.key).second)
          throw InputError(source_, Path(), "each key once in an object", fmt::format("'{}' twice", f.key));
        break;
      }
      case Json::parse_event_t::object_end:
      case Json::parse_event_t::array_end:
        frames_.pop_back();
        ElementDone();
        break;
      case Json::parse_event_t::value:
        ElementDone();
        break;
    }
    return true;
  }

  // The key of the innermost object being parsed (what a syntax error is reported at, as
  // a reader finds it in the text).
  std::string InnermostKey() const {
    for (auto it = frames_.rbegin(); it != frames_.rend(); ++it)
      if (it->object && !it->key.empty()) return it->key;
    return {};
  }

  // The field path of the value being parsed.
  std::string Path() const {
    std::string path;
    for (const Frame& f : frames_) {
      if (f.object) {
        if (!f.key.empty() || !path.empty()) path = JoinField(path, f.key);
      } else {
        path = IndexField(path, f.index);
      }
    }
    return path;
  }

 private:
  struct Frame {
    bool object;
    std::string key;
    std::set<std::string> keys;
    std::size_t index;
  };
  void ElementDone() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().index;
  }
  const std::string& source_;
  int max_depth_;
  std::vector<Frame> frames_;
};

[[noreturn]] void ThrowSyntaxError(const std::string& text, const std::string& source, const std::string& field,
                                   const Json::parse_error& e) {
  const std::size_t byte = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
  int line = 1, column = 1;
  for (std::size_t k = 0; k < byte; ++k) {
    if (text[k] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  std::size_t token_begin = byte, token_end = byte;
  while (token_begin > 0 && std::isalpha(static_cast<unsigned char>(text[token_begin - 1]))) --token_begin;
  while (token_end < text.size() && std::isalpha(static_cast<unsigned char>(text[token_end]))) ++token_end;
  const std::string token = text.substr(token_begin, token_end - token_begin);
  if (token == "NaN" || token == "nan" || token == "Infinity" || token == "inf")
    throw InputError(source, field, "a finite number (JSON has no NaN or Infinity)",
                     fmt::format("{} at line {}, column {}", token, line, column));
  throw InputError(source, field, "valid JSON",
                   fmt::format("a syntax error at line {}, column {}: {}", line, column, e.what()));
}

std::string Bounds(double lo, double hi, const std::string& unit) {
  return fmt::format("a number in [{}, {}]{}", lo, hi, unit.empty() ? "" : " " + unit);
}

}  // namespace

Json ParseJson(const std::string& text, const std::string& source, int max_depth) {
  ParseTracker tracker(source, max_depth);
  const Json::parser_callback_t callback = [&tracker](int, Json::parse_event_t event, Json& parsed) {
    return tracker.Event(event, parsed);
  };
  try {
    return Json::parse(text, callback);
  } catch (const Json::parse_error& e) {
    ThrowSyntaxError(text, source, tracker.InnermostKey(), e);
  } catch (const Json::out_of_range&) {
    // 406: a number literal outside the range of a double.
    throw InputError(source, tracker.Path(), "a number within the range of a double (|x| < 1.8e308)",
                     "a number that overflows");
  }
}

Json ReadJsonFile(const std::filesystem::path& path, const std::string& what, int max_depth) {
  return ParseJson(ReadFile(path, kDefaultMaxFileBytes, what), path.string(), max_depth);
}

std::string DescribeJson(const Json& j) {
  if (j.is_string()) {
    const std::string s = j.get<std::string>();
    return fmt::format("the string \"{}\"", s.size() > 40 ? s.substr(0, 40) + "..." : s);
  }
  if (j.is_null()) return "null";
  if (j.is_boolean()) return j.get<bool>() ? "true" : "false";
  if (j.is_number()) return j.dump();
  if (j.is_array()) return fmt::format("an array of {} entries", j.size());
  return "an object";
}

std::string JoinField(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string IndexField(const std::string& path, std::size_t zero_based_index) {
  return fmt::format("{}[{}]", path, zero_based_index + 1);
}

double JsonNumber(const Json& v, const std::string& file, const std::string& field) {
  if (v.is_string()) {
    const std::string s = v.get<std::string>();
    if (s == "NaN" || s == "nan" || s == "Infinity" || s == "inf" || s == "-Infinity")
      throw InputError(file, field, "a finite number", "\"" + s + "\"");
  }
  if (!v.is_number()) throw InputError(file, field, "a number", DescribeJson(v));
  const double d = v.get<double>();
  if (!std::isfinite(d)) throw InputError(file, field, "a finite number", v.dump());
  return d;
}

double JsonNumberIn(const Json& v, const std::string& file, const std::string& field, double lo, double hi,
                    const std::string& unit) {
  const double d = JsonNumber(v, file, field);
  if (!(d >= lo && d <= hi)) throw InputError(file, field, Bounds(lo, hi, unit), fmt::format("{}", d));
  return d;
}

std::int64_t JsonInteger(const Json& v, const std::string& file, const std::string& field, std::int64_t lo,
                         std::int64_t hi) {
  const std::string range = lo == std::numeric_limits<std::int64_t>::min() &&
                                    hi == std::numeric_limits<std::int64_t>::max()
                                ? "an integer"
                                : fmt::format("an integer in {}..{}", lo, hi);
  std::int64_t i = 0;
  if (v.is_number_integer()) {
    if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
      throw InputError(file, field, range, v.dump());
    i = v.get<std::int64_t>();
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    // Whole numbers written as floats (1e3); beyond +-2^63 they do not fit.
    if (!(std::isfinite(d) && std::floor(d) == d && std::fabs(d) < 9.2e18))
      throw InputError(file, field, range, DescribeJson(v));
    i = static_cast<std::int64_t>(d);
  } else {
    throw InputError(file, field, range, DescribeJson(v));
  }
  if (i < lo || i > hi) throw InputError(file, field, range, std::to_string(i));
  return i;
}

bool JsonBool(const Json& v, const std::string& file, const std::string& field) {
  if (!v.is_boolean()) throw InputError(file, field, "true or false", DescribeJson(v));
  return v.get<bool>();
}

std::string JsonString(const Json& v, const std::string& file, const std::string& field) {
  if (!v.is_string()) throw InputError(file, field, "a string", DescribeJson(v));
  return v.get<std::string>();
}

const Json& JsonArray(const Json& v, const std::string& file, const std::string& field, const std::string& what) {
  if (!v.is_array()) throw InputError(file, field, "an array of " + what, DescribeJson(v));
  return v;
}

std::vector<std::string> JsonStrings(const Json& v, const std::string& file, const std::string& field) {
  std::vector<std::string> out;
  for (std::size_t k = 0; k < JsonArray(v, file, field, "strings").size(); ++k)
    out.push_back(JsonString(v[k], file, IndexField(field, k)));
  return out;
}

std::vector<double> JsonNumbers(const Json& v, const std::string& file, const std::string& field) {
  std::vector<double> out;
  for (std::size_t k = 0; k < JsonArray(v, file, field, "numbers").size(); ++k)
    out.push_back(JsonNumber(v[k], file, IndexField(field, k)));
  return out;
}

JsonObject::JsonObject(const Json& value, std::string path, const std::string& file,
                       const std::vector<std::string>& known)
    : value_(value), path_(std::move(path)), file_(file) {
  if (!value_.is_object()) throw InputError(file_, path_, "an object {...}", DescribeJson(value_));
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (std::find(known.begin(), known.end(), it.key()) == known.end()) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw InputError(file_, Field(it.key()), "one of the known fields (" + list + ")", "an unknown field");
    }
  }
}

const Json& JsonObject::Get(const std::string& key, const std::string& what) const {
  if (!value_.contains(key)) throw InputError(file_, Field(key), "a required " + what, "nothing (missing)");
  return value_.at(key);
}

double JsonObject::Number(const std::string& key) const { return JsonNumber(Get(key, "number"), file_, Field(key)); }

double JsonObject::NumberOr(const std::string& key, double fallback) const {
  return Has(key) ? Number(key) : fallback;
}

double JsonObject::NumberIn(const std::string& key, double lo, double hi, const std::string& unit) const {
  return JsonNumberIn(Get(key, "number"), file_, Field(key), lo, hi, unit);
}

double JsonObject::Positive(const std::string& key) const {
  const double v = Number(key);
  if (v <= 0.0) throw InputError(file_, Field(key), "a positive number", fmt::format("{}", v));
  return v;
}

double JsonObject::NonNegativeOr(const std::string& key, double fallback) const {
  if (!Has(key)) return fallback;
  const double v = Number(key);
  if (v < 0.0) throw InputError(file_, Field(key), "a number >= 0", fmt::format("{}", v));
  return v;
}

std::int64_t JsonObject::Integer(const std::string& key, std::int64_t lo, std::int64_t hi) const {
  return JsonInteger(Get(key, "integer"), file_, Field(key), lo, hi);
}

bool JsonObject::Bool(const std::string& key) const { return JsonBool(Get(key, "true or false"), file_, Field(key)); }

bool JsonObject::BoolOr(const std::string& key, bool fallback) const { return Has(key) ? Bool(key) : fallback; }

std::string JsonObject::String(const std::string& key) const {
  return JsonString(Get(key, "string"), file_, Field(key));
}

std::string JsonObject::StringOr(const std::string& key, const std::string& fallback) const {
  return Has(key) ? String(key) : fallback;
}

std::vector<std::string> JsonObject::Strings(const std::string& key) const {
  return JsonStrings(Get(key, "array of strings"), file_, Field(key));
}

JsonObject JsonObject::Child(const std::string& key, const std::vector<std::string>& known) const {
  return JsonObject(Get(key, "object"), Field(key), file_, known);
}

}  // namespace rampart::io
