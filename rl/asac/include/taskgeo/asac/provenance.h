#pragma once
// What made a training process's numbers: the binary, and the numerical
// kernels libtorch and OpenBLAS selected at run time (queried from the
// libraries, not inferred from the environment). Two runs are comparable
// when commit, blas, blas_kernel, blas_threads, torch_version,
// torch_cpu_capability and torch_threads agree (scripts/asac_protocol_c.py
// checks this); the other fields are recorded to explain a difference.
//
// Every training process appends one line to <run dir>/provenance.jsonl when
// it starts or resumes; run.json keeps the first process's record and
// summary.json the last one's.
#include <map>
#include <string>

namespace taskgeo::asac {

// The git commit the binary was built from ("-dirty" when tracked files had
// changes, "unknown" outside a checkout); generated at build time.
std::string BuildCommit();

struct RunProvenance {
  std::string commit;                // BuildCommit()
  std::string blas;                  // DescribeBlas(): the library sgemm_ bound to and its configuration
  std::string blas_kernel;           // BlasKernel(): OpenBLAS's kernel set, e.g. "Haswell"
  int blas_threads = 0;              // OpenBLAS's thread count (0: not OpenBLAS)
  std::string torch_version;         // libtorch's version at compile time
  std::string torch_cpu_capability;  // the vectorised kernel set libtorch dispatches to ("AVX2", ...)
  int torch_threads = 0;             // libtorch's intra-op threads
  // Informational: libtorch's inter-op threads (its default is the core
  // count; the trainer launches no inter-op work), the variables that steer kernel selection, as set
  // (OPENBLAS_CORETYPE, ATEN_CPU_CAPABILITY, ONEDNN_MAX_CPU_ISA,
  // OMP_NUM_THREADS; absent ones are left out), and the CPU model.
  int torch_interop_threads = 0;
  std::map<std::string, std::string> environment;
  std::string cpu;

  std::string ToJson() const;  // one line, every field
};

// The provenance of this process; call after the agent has set its threads.
RunProvenance CollectRunProvenance();

}  // namespace taskgeo::asac
