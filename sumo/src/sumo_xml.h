// Internal: a minimal scanner for the XML SUMO writes (one element per tag, attributes
// in double quotes, no entities in the values we read). Not a general XML parser.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace rampart::model::sumo_xml {

struct Tag {
  std::string name;                          ///< element name; "/edge" for a closing tag
  std::map<std::string, std::string> attrs;
  bool self_closing = false;
  int line = 0;                              ///< 1-based line of the '<'
};

/// All tags of the text in order (comments, declarations and processing
/// instructions are skipped). Throws rampart::InputError naming `source` and the line
/// for an unterminated tag.
std::vector<Tag> Scan(const std::string& text, const std::string& source);

/// Reads a file into a string; throws rampart::InputError when it cannot be read.
std::string ReadFile(const std::string& path);

/// An attribute as a number; throws rampart::InputError naming the source, line and attribute.
double Number(const Tag& tag, const std::string& attr, const std::string& source);
/// An attribute as text; throws when absent.
const std::string& Text(const Tag& tag, const std::string& attr, const std::string& source);

}  // namespace rampart::model::sumo_xml
