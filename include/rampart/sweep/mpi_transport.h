// The few MPI operations the sweep runner's MPI engine uses (docs/sweeps.md), behind an
// interface so that MPI is loaded only when a sweep runs under an MPI starter: the
// implementation is a plugin, librampart_mpi.so (sweep/mpi/), the only code that links
// libmpi, and LoadMpiTransport opens it with dlopen. Every other run of rampart starts
// without MPI's libraries (docs/decisions.md, "MPI loaded on demand").
#pragma once

#include <memory>
#include <string>

namespace rampart::sweep {

/// MPI_COMM_WORLD, initialised for the lifetime of the object (MPI_THREAD_FUNNELED: only
/// the thread that created it calls it). Messages are text or one int, with a tag.
class MpiTransport {
 public:
  virtual ~MpiTransport() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  /// Rank 0's value on every rank.
  virtual void BroadcastInt(int* value) = 0;
  virtual void BroadcastText(std::string* text) = 0;
  virtual void Abort(int code) = 0;
  virtual void SendText(int destination, int tag, const std::string& text) = 0;
  virtual void SendInt(int destination, int tag, int value) = 0;
  virtual int ReceiveInt(int source, int tag) = 0;
  /// A pending text message of `tag` from any rank: received into `text`, its sender in
  /// `source`, true; false when none is pending.
  virtual bool TryReceiveText(int tag, int* source, std::string* text) = 0;
};

/// Launched by mpirun (Open MPI) or srun (PMIx / PMI): the environment says so.
bool LaunchedByMpiStarter();

/// Where the plugin is looked for: RAMPART_MPI_PLUGIN when set, else librampart_mpi.so
/// next to the running executable (a build tree), else in the installed library folder
/// (lib/rampart/ of the install prefix) relative to it.
std::string MpiPluginPath();

/// Opens the plugin and initialises MPI. Returns nullptr when there is no plugin (rampart
/// built without MPI: the process is one rank); throws std::runtime_error naming the path
/// and dlopen's message when it exists but cannot be loaded.
std::unique_ptr<MpiTransport> LoadMpiTransport();

}  // namespace rampart::sweep
