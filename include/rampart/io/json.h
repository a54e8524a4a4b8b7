// JSON input in one place (docs/file-formats.md "Limits and output paths"):
// parsing with a nesting-depth limit, duplicate-key rejection and readable errors, and
// an object reader that rejects unknown keys and names the file, the field path
// ("network.lanes[3]", 1-based indices) and the expected type in every error.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rampart::io {

using Json = nlohmann::json;

/// The deepest nesting of arrays and objects accepted by default.
inline constexpr int kDefaultMaxJsonDepth = 64;

/// Parses JSON text. Throws InputError naming `source` and the field for: a syntax
/// error (line and column, and the key of the innermost object; a bare NaN or Infinity
/// is named as such), nesting deeper than `max_depth`, a key repeated in one object, a
/// number outside the range of a double (1e999) (these three with the full field path).
Json ParseJson(const std::string& text, const std::string& source, int max_depth = kDefaultMaxJsonDepth);

/// ReadFile (size limit) followed by ParseJson. `what` describes the file in messages.
Json ReadJsonFile(const std::filesystem::path& path, const std::string& what = "a readable JSON file",
                  int max_depth = kDefaultMaxJsonDepth);

/// A short description of a value for messages: "the string \"x\"", "null", "an array
/// of 3 entries", "an object", or the number.
std::string DescribeJson(const Json& value);

/// `path` + "." + `key`, or `key` when `path` is empty.
std::string JoinField(const std::string& path, const std::string& key);
/// `path` + "[index]" with a 1-based index.
std::string IndexField(const std::string& path, std::size_t zero_based_index);

/// Typed access to single values; each throws InputError(file, field, expected, got).
double JsonNumber(const Json& value, const std::string& file, const std::string& field);
/// A finite number in [lo, hi]; `unit` (may be empty) is printed after the bounds.
double JsonNumberIn(const Json& value, const std::string& file, const std::string& field, double lo, double hi,
                    const std::string& unit = "");
std::int64_t JsonInteger(const Json& value, const std::string& file, const std::string& field,
                         std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                         std::int64_t hi = std::numeric_limits<std::int64_t>::max());
bool JsonBool(const Json& value, const std::string& file, const std::string& field);
std::string JsonString(const Json& value, const std::string& file, const std::string& field);
/// Checks `value` is an array (of `what`, for the message) and returns it.
const Json& JsonArray(const Json& value, const std::string& file, const std::string& field,
                      const std::string& what = "values");
std::vector<std::string> JsonStrings(const Json& value, const std::string& file, const std::string& field);
std::vector<double> JsonNumbers(const Json& value, const std::string& file, const std::string& field);

/// A JSON object read with field paths for messages and a list of the known keys:
/// construction throws InputError when the value is not an object or holds a key
/// outside `known`. The JSON value must outlive the reader; the file name is copied.
class JsonObject {
 public:
  JsonObject(const Json& value, std::string path, const std::string& file, const std::vector<std::string>& known);

  /// The field path of `key` in this object ("network.num_sections").
  std::string Field(const std::string& key) const { return JoinField(path_, key); }
  bool Has(const std::string& key) const { return value_.contains(key); }
  /// The value of a required key; `what` names the expected value when it is missing.
  const Json& Get(const std::string& key, const std::string& what = "value") const;

  double Number(const std::string& key) const;
  double NumberOr(const std::string& key, double fallback) const;
  double NumberIn(const std::string& key, double lo, double hi, const std::string& unit = "") const;
  double Positive(const std::string& key) const;
  double NonNegativeOr(const std::string& key, double fallback) const;
  std::int64_t Integer(const std::string& key, std::int64_t lo = std::numeric_limits<std::int64_t>::min(),
                       std::int64_t hi = std::numeric_limits<std::int64_t>::max()) const;
  bool Bool(const std::string& key) const;
  bool BoolOr(const std::string& key, bool fallback) const;
  std::string String(const std::string& key) const;
  std::string StringOr(const std::string& key, const std::string& fallback) const;
  std::vector<std::string> Strings(const std::string& key) const;
  /// A nested object with its own known keys.
  JsonObject Child(const std::string& key, const std::vector<std::string>& known) const;

  const Json& raw() const { return value_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }

 private:
  const Json& value_;
  std::string path_;
  std::string file_;
};

}  // namespace rampart::io
