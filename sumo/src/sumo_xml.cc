// Internal XML scanner for SUMO files (sumo_xml.h).
#include "sumo_xml.h"

#include <cerrno>
#include <cstdint>
#include <cstdlib>

#include <fmt/format.h>

#include "rampart/io/file.h"
#include "rampart/model/input_error.h"

namespace rampart::model::sumo_xml {

std::string ReadFile(const std::string& path) {
  return io::ReadFile(path, io::kDefaultMaxFileBytes, "a readable file");
}

std::vector<Tag> Scan(const std::string& text, const std::string& source) {
  std::vector<Tag> tags;
  size_t i = 0;
  int line = 1;
  const size_t n = text.size();
  auto advance_to = [&](size_t j) {
    for (; i < j && i < n; ++i)
      if (text[i] == '\n') ++line;
  };
  while (true) {
    const size_t lt = text.find('<', i);
    if (lt == std::string::npos) break;
    advance_to(lt);
    if (text.compare(lt, 4, "<!--") == 0) {
      const size_t end = text.find("-->", lt);
      if (end == std::string::npos) throw InputError(source, fmt::format("line {}", line), "'-->'", "end of file");
      advance_to(end + 3);
      continue;
    }
    if (text.compare(lt, 2, "<?") == 0 || text.compare(lt, 2, "<!") == 0) {
      const size_t end = text.find('>', lt);
      if (end == std::string::npos) throw InputError(source, fmt::format("line {}", line), "'>'", "end of file");
      advance_to(end + 1);
      continue;
    }
    Tag tag;
    tag.line = line;
    size_t j = lt + 1;
    const size_t name_begin = j;
    while (j < n && text[j] != ' ' && text[j] != '>' && text[j] != '/' && text[j] != '\n' &&
           text[j] != '\t' && text[j] != '\r')
      ++j;
    if (j < n && text[j] == '/' && j == name_begin) {  // closing tag
      ++j;
      while (j < n && text[j] != '>') ++j;
      tag.name = "/" + text.substr(name_begin + 1, j - name_begin - 1);
      if (j >= n) throw InputError(source, fmt::format("line {}", line), "'>'", "end of file");
      tags.push_back(std::move(tag));
      advance_to(j + 1);
      continue;
    }
    tag.name = text.substr(name_begin, j - name_begin);
    // Attributes: name="value" pairs up to '>' or '/>'.
    while (true) {
      while (j < n && (text[j] == ' ' || text[j] == '\n' || text[j] == '\t' || text[j] == '\r')) ++j;
      if (j >= n) throw InputError(source, fmt::format("line {}", line), "the end of <" + tag.name + ">", "end of file");
      if (text[j] == '>') break;
      if (text[j] == '/' && j + 1 < n && text[j + 1] == '>') {
        tag.self_closing = true;
        ++j;
        break;
      }
      const size_t a = j;
      while (j < n && text[j] != '=' && text[j] != '>' && text[j] != ' ') ++j;
      if (j >= n || text[j] != '=' || j + 1 >= n || (text[j + 1] != '"' && text[j + 1] != '\''))
        throw InputError(source, fmt::format("line {}", line), "attribute=\"value\" in <" + tag.name + ">",
                         "'" + text.substr(a, std::min<size_t>(j - a + 1, 40)) + "'");
      const std::string key = text.substr(a, j - a);
      const char quote = text[j + 1];
      const size_t v = j + 2;
      const size_t close = text.find(quote, v);
      if (close == std::string::npos)
        throw InputError(source, fmt::format("line {}", line), "a closing quote", "end of file");
      tag.attrs[key] = text.substr(v, close - v);
      j = close + 1;
    }
    tags.push_back(std::move(tag));
    advance_to(j + 1);
  }
  return tags;
}

const std::string& Text(const Tag& tag, const std::string& attr, const std::string& source) {
  const auto it = tag.attrs.find(attr);
  if (it == tag.attrs.end())
    throw InputError(source, fmt::format("line {}, <{}> attribute '{}'", tag.line, tag.name, attr),
                     "the attribute", "none");
  return it->second;
}

double Number(const Tag& tag, const std::string& attr, const std::string& source) {
  const std::string& s = Text(tag, attr, source);
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != '\0' || errno == ERANGE)
    throw InputError(source, fmt::format("line {}, <{}> attribute '{}'", tag.line, tag.name, attr),
                     "a number", "'" + s + "'");
  return v;
}

}  // namespace rampart::model::sumo_xml
