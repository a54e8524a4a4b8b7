// The gain-file reader's refusal of a text, for the model tests of gain files.
#pragma once

#include <filesystem>
#include <fstream>
#include <string>

#include "rampart/model/gain_file.h"
#include "rampart/model/input_error.h"

namespace rampart::testing {

/// Writes `text` to `path`, reads it as a gain file and removes it: the reader's message,
/// or "" when the file reads.
inline std::string GainFileReadMessage(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  std::string message;
  try {
    model::ReadGainFile(path.string());
  } catch (const InputError& e) {
    message = e.what();
  }
  std::filesystem::remove(path);
  return message;
}

}  // namespace rampart::testing
