// Loading the MPI plugin on demand (include/rampart/sweep/mpi_transport.h).
#include <dlfcn.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <stdexcept>

#include "rampart/sweep/mpi_transport.h"

namespace rampart::sweep {
namespace {

namespace fs = std::filesystem;

constexpr const char* kPluginName = "librampart_mpi.so";
/// The plugin's one entry point (sweep/mpi/mpi_transport.cc).
constexpr const char* kFactory = "rampart_create_mpi_transport";

}  // namespace

bool LaunchedByMpiStarter() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_RANK", "PMI_SIZE"})
    if (std::getenv(v) != nullptr) return true;
  return false;
}

std::string MpiPluginPath() {
  if (const char* given = std::getenv("RAMPART_MPI_PLUGIN"); given != nullptr && *given) return given;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (ec) return kPluginName;  // dlopen's own search
  const fs::path beside = exe.parent_path() / kPluginName;
  if (fs::exists(beside, ec)) return beside.string();
  return (exe.parent_path() / RAMPART_PLUGIN_DIR_FROM_BIN / kPluginName).lexically_normal().string();
}

std::unique_ptr<MpiTransport> LoadMpiTransport() {
  const std::string path = MpiPluginPath();
  std::error_code ec;
  if (!fs::exists(path, ec)) return nullptr;  // built without MPI: one rank, as before
  // RTLD_GLOBAL: Open MPI's own components, which it opens in turn, resolve libmpi's symbols.
  void* handle = dlopen(path.c_str(), RTLD_NOW | RTLD_GLOBAL);
  if (handle == nullptr)
    throw std::runtime_error("started by an MPI starter, but the MPI engine " + path + " cannot be loaded (" +
                             dlerror() + ")");
  using Factory = MpiTransport* (*)();
  auto factory = reinterpret_cast<Factory>(dlsym(handle, kFactory));
  if (factory == nullptr) throw std::runtime_error(path + ": no " + kFactory + " (not rampart's MPI engine)");
  // The handle stays open: MPI_Finalize runs in the transport's destructor, and libmpi
  // must not be unloaded before the process ends.
  return std::unique_ptr<MpiTransport>(factory());
}

}  // namespace rampart::sweep
