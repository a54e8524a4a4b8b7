// Bad user input: every malformed or inconsistent file, field or parameter
// (docs/decisions.md). The CLI maps it to exit code 2.
#pragma once

#include <stdexcept>
#include <string>

namespace rampart {

/// Thrown for bad user input. The message always names the source (a file path,
/// or "network", "step inputs", ... for in-memory data), the field and what was
/// expected:  "FILE: field 'FIELD': expected ..., got ...".
class InputError : public std::invalid_argument {
 public:
  /// `expected_what` is the free text after the field, conventionally
  /// "expected X, got Y". An empty `field` drops the "field '...'" part.
  InputError(const std::string& file, const std::string& field, const std::string& expected_what)
      : std::invalid_argument(Format(file, field, expected_what)),
        file_(file),
        field_(field),
        detail_(expected_what) {}
  /// Formats "expected EXPECTED, got GOT".
  InputError(const std::string& file, const std::string& field, const std::string& expected,
             const std::string& got)
      : InputError(file, field, "expected " + expected + ", got " + got) {}

  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  /// The text after the field: "expected ..., got ...".
  const std::string& detail() const { return detail_; }

 private:
  static std::string Format(const std::string& file, const std::string& field,
                            const std::string& what) {
    std::string message = file.empty() ? std::string("input") : file;
    if (!field.empty()) message += ": field '" + field + "'";
    message += ": " + what;
    return message;
  }
  std::string file_;
  std::string field_;
  std::string detail_;
};

}  // namespace rampart
