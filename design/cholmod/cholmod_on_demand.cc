// CHOLMOD loaded on first use (docs/decisions.md, "CHOLMOD loaded on first use").
//
// rampart::sdp and rampart::design call these CHOLMOD functions (directly and through
// Eigen's CholmodSupport). Linking libcholmod would load it and its eleven dependencies
// (LAPACK, BLAS, METIS, gfortran, OpenMP, ...) at every start of the program, also for
// `rampart --help` and for the many runs that never factor a sparse matrix. Each function
// below has CHOLMOD's own signature (checked by the compiler against cholmod.h) and
// forwards to the real one, which it looks up in libcholmod with dlopen/dlsym the first
// time it is called. The list is every CHOLMOD symbol the libraries reference (nm -u);
// a new one fails at link time until it is added here.
#include <dlfcn.h>

#include <mutex>
#include <stdexcept>
#include <string>

#include <cholmod.h>

namespace {

void* Library() {
  static void* handle = nullptr;
  static std::once_flag once;
  std::call_once(once, [] { handle = dlopen(RAMPART_CHOLMOD_SONAME, RTLD_NOW | RTLD_GLOBAL); });
  if (handle == nullptr)
    throw std::runtime_error(std::string("CHOLMOD (") + RAMPART_CHOLMOD_SONAME +
                             ") cannot be loaded: install Debian libcholmod3 (libsuitesparse-dev)");
  return handle;
}

template <class Function>
Function* Resolve(const char* name) {
  void* symbol = dlsym(Library(), name);
  if (symbol == nullptr) throw std::runtime_error(std::string(RAMPART_CHOLMOD_SONAME) + " has no " + name);
  return reinterpret_cast<Function*>(symbol);
}

}  // namespace

// One forwarder per function: CHOLMOD's signature (cholmod.h declares it; a mismatch is
// a compile error), the real function resolved once (thread-safe static).
#define RAMPART_CHOLMOD_FORWARD(result, name, params, args)        \
  extern "C" result name params {                                   \
    static auto* const real = Resolve<decltype(::name)>(#name);     \
    return real args;                                               \
  }
#define P(...) (__VA_ARGS__)

RAMPART_CHOLMOD_FORWARD(int, cholmod_start, P(cholmod_common* c), P(c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_finish, P(cholmod_common* c), P(c))
RAMPART_CHOLMOD_FORWARD(cholmod_factor*, cholmod_analyze, P(cholmod_sparse* a, cholmod_common* c), P(a, c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_factorize, P(cholmod_sparse* a, cholmod_factor* l, cholmod_common* c),
                        P(a, l, c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_factorize_p,
                        P(cholmod_sparse* a, double beta[2], int* fset, size_t fsize, cholmod_factor* l,
                          cholmod_common* c),
                        P(a, beta, fset, fsize, l, c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_solve2,
                        P(int sys, cholmod_factor* l, cholmod_dense* b, cholmod_sparse* bset, cholmod_dense** x,
                          cholmod_sparse** xset, cholmod_dense** y, cholmod_dense** e, cholmod_common* c),
                        P(sys, l, b, bset, x, xset, y, e, c))
RAMPART_CHOLMOD_FORWARD(cholmod_sparse*, cholmod_allocate_sparse,
                        P(size_t nrow, size_t ncol, size_t nzmax, int sorted, int packed, int stype, int xtype,
                          cholmod_common* c),
                        P(nrow, ncol, nzmax, sorted, packed, stype, xtype, c))
RAMPART_CHOLMOD_FORWARD(cholmod_dense*, cholmod_allocate_dense,
                        P(size_t nrow, size_t ncol, size_t d, int xtype, cholmod_common* c),
                        P(nrow, ncol, d, xtype, c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_free_sparse, P(cholmod_sparse** a, cholmod_common* c), P(a, c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_free_dense, P(cholmod_dense** x, cholmod_common* c), P(x, c))
RAMPART_CHOLMOD_FORWARD(int, cholmod_free_factor, P(cholmod_factor** l, cholmod_common* c), P(l, c))
