// The MPI plugin of the sweep runner (include/rampart/sweep/mpi_transport.h): the only
// code of rampart that links libmpi. Built as librampart_mpi.so and opened by
// LoadMpiTransport when rampart runs under mpirun or srun.
#include <mpi.h>

#include <string>

#include "rampart/sweep/mpi_transport.h"

namespace rampart::sweep {
namespace {

class OpenMpiTransport final : public MpiTransport {
 public:
  OpenMpiTransport() {
    int provided = 0;
    // Only the main thread calls MPI (rank 0's item thread does not).
    MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
    MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
    MPI_Comm_size(MPI_COMM_WORLD, &size_);
  }
  ~OpenMpiTransport() override { MPI_Finalize(); }
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void BroadcastInt(int* value) override { MPI_Bcast(value, 1, MPI_INT, 0, MPI_COMM_WORLD); }
  void BroadcastText(std::string* text) override {
    long size = static_cast<long>(text->size());
    MPI_Bcast(&size, 1, MPI_LONG, 0, MPI_COMM_WORLD);
    text->resize(static_cast<size_t>(size));
    MPI_Bcast(text->data(), static_cast<int>(size), MPI_CHAR, 0, MPI_COMM_WORLD);
  }
  void Abort(int code) override { MPI_Abort(MPI_COMM_WORLD, code); }
  void SendText(int destination, int tag, const std::string& text) override {
    MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, destination, tag, MPI_COMM_WORLD);
  }
  void SendInt(int destination, int tag, int value) override {
    MPI_Send(&value, 1, MPI_INT, destination, tag, MPI_COMM_WORLD);
  }
  int ReceiveInt(int source, int tag) override {
    int value = -1;
    MPI_Recv(&value, 1, MPI_INT, source, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    return value;
  }
  bool TryReceiveText(int tag, int* source, std::string* text) override {
    int flag = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, tag, MPI_COMM_WORLD, &flag, &status);
    if (!flag) return false;
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    text->resize(count);
    MPI_Recv(text->data(), count, MPI_CHAR, status.MPI_SOURCE, tag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    *source = status.MPI_SOURCE;
    return true;
  }

 private:
  int rank_ = 0, size_ = 1;
};

}  // namespace
}  // namespace rampart::sweep

extern "C" rampart::sweep::MpiTransport* rampart_create_mpi_transport() {
  return new rampart::sweep::OpenMpiTransport();
}
