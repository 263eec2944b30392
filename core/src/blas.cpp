#include "taskgeo/core/blas.h"

#include <dlfcn.h>

#include <climits>
#include <cstdlib>

#include "taskgeo/core/error.h"

namespace taskgeo {

void SetBlasThreads(int threads) {
  Require(threads >= 1, "BLAS thread count " + std::to_string(threads) + " is below 1");
  using SetThreads = void (*)(int);
  if (auto set = reinterpret_cast<SetThreads>(::dlsym(RTLD_DEFAULT, "openblas_set_num_threads"))) set(threads);
}

int BlasThreads() {
  using GetThreads = int (*)();
  auto get = reinterpret_cast<GetThreads>(::dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return get ? get() : 0;
}

std::string DescribeBlas() {
  Dl_info info{};
  void* sgemm = ::dlsym(RTLD_DEFAULT, "sgemm_");
  if (!sgemm || !::dladdr(sgemm, &info) || !info.dli_fname) return "unknown BLAS (no sgemm_ bound)";
  // The file the binding came from, through the update-alternatives links.
  char resolved[PATH_MAX];
  const std::string file = ::realpath(info.dli_fname, resolved) ? resolved : info.dli_fname;
  std::string kind = "unrecognised BLAS";
  if (file.find("openblas") != std::string::npos) {
    kind = "OpenBLAS";
    using GetConfig = char* (*)();
    if (auto config = reinterpret_cast<GetConfig>(::dlsym(RTLD_DEFAULT, "openblas_get_config")))
      kind += std::string(" (") + config() + ")";
    // The configuration names the kernel set OpenBLAS chose for the CPU, or
    // the one OPENBLAS_CORETYPE forced: "Haswell" (AVX2) on an AVX-512 CPU
    // halves the sgemm rate.
    if (const char* forced = std::getenv("OPENBLAS_CORETYPE"))
      kind += std::string(", forced by OPENBLAS_CORETYPE=") + forced;
  } else if (file.find("atlas") != std::string::npos || file.find("f77blas") != std::string::npos) {
    kind = "ATLAS";
  } else if (file.find("/blas/") != std::string::npos) {
    kind = "reference BLAS";
  }
  return kind + ", sgemm_ from " + file;
}

std::string BlasKernel() {
  using GetCorename = char* (*)();
  auto corename = reinterpret_cast<GetCorename>(::dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  const char* name = corename ? corename() : nullptr;
  return name ? name : "";
}

ScopedBlasThreads::ScopedBlasThreads(int threads) : previous_(BlasThreads()) {
  if (previous_ > 0) SetBlasThreads(threads);
}

ScopedBlasThreads::~ScopedBlasThreads() {
  if (previous_ > 0) SetBlasThreads(previous_);
}

}  // namespace taskgeo
