// Atomic file and directory output (include/rampart/model/output.h): the io layer's
// (include/rampart/io/file.h), so an output directory replaces only a directory rampart
// wrote itself.
#include "rampart/model/output.h"

#include "rampart/io/file.h"

namespace rampart::model {

void WriteFileAtomically(const std::filesystem::path& path, const std::string& contents) {
  io::WriteFileAtomically(path, contents);
}

void WriteDirectoryAtomically(const std::filesystem::path& final_dir,
                              const std::function<void(const std::filesystem::path&)>& fill) {
  io::WriteDirectoryAtomically(final_dir, fill);
}

}  // namespace rampart::model
