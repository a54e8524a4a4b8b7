// Internal XML scanner for SUMO files (sumo_xml.h).
#include "sumo_xml.h"

#include <cerrno>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>

#include "rampart/model/input_error.h"

namespace rampart::model::sumo_xml {

std::string ReadFile(const std::string& path) {
  // A regular file of at most 1 GiB, read up to its size: a device such as /dev/zero
  // would never end.
  constexpr std::uintmax_t kMaxBytes = std::uintmax_t{1} << 30;
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw InputError(path, "", "a readable file", "cannot open it");
  if (!std::filesystem::is_regular_file(status)) throw InputError(path, "", "a regular file", "something else");
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec || size > kMaxBytes)
    throw InputError(path, "", fmt::format("a file of at most {} bytes", kMaxBytes), fmt::format("{} bytes", size));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "", "a readable file", "cannot open it");
  std::string text(size, '\0');
  in.read(text.data(), static_cast<std::streamsize>(size));
  text.resize(static_cast<size_t>(in.gcount()));
  return text;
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
