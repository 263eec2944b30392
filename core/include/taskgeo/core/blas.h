#pragma once
// The process's BLAS, looked up at run time (no link dependency on a
// particular BLAS): which one sgemm_ resolved to, and OpenBLAS's thread
// pool, which Debian's libtorch and Ceres's SuiteSparse call through the
// generic libblas.so.3 and so cannot size themselves.
#include <string>

namespace taskgeo {

// OpenBLAS's threads (no-op for another BLAS). Process-wide.
void SetBlasThreads(int threads);
// OpenBLAS's current thread count, or 0 when the BLAS is not OpenBLAS.
int BlasThreads();

// Which BLAS the process resolved sgemm_ to: library path, and OpenBLAS's
// configuration string (with its kernel set) when it is OpenBLAS, and an
// OPENBLAS_CORETYPE that forced the kernels.
std::string DescribeBlas();

// The kernel set OpenBLAS selected at run time (openblas_get_corename(), e.g.
// "Haswell", "SkylakeX", "Zen"): what the CPU and any OPENBLAS_CORETYPE made
// it choose, queried rather than inferred from the environment. Empty when
// the BLAS is not OpenBLAS.
std::string BlasKernel();

// OpenBLAS on `threads` threads for the guard's lifetime, then back to its
// previous count. Process-wide: not for code that runs BLAS on other
// threads meanwhile.
class ScopedBlasThreads {
 public:
  explicit ScopedBlasThreads(int threads);
  ~ScopedBlasThreads();
  ScopedBlasThreads(const ScopedBlasThreads&) = delete;
  ScopedBlasThreads& operator=(const ScopedBlasThreads&) = delete;

 private:
  int previous_;
};

}  // namespace taskgeo
