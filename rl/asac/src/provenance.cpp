#include "taskgeo/asac/provenance.h"

#include <ATen/Parallel.h>
#include <ATen/Version.h>
#include <torch/version.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "taskgeo/core/blas.h"

namespace taskgeo::asac {
namespace {

using nlohmann::json;

// libtorch 1.13 exports no query for its dispatch level; at::show_config()
// reports it as the line "CPU capability usage: AVX2".
std::string TorchCpuCapability() {
  const std::string config = at::show_config();
  const std::string key = "CPU capability usage: ";
  const size_t at = config.find(key);
  if (at == std::string::npos) return "unknown";
  const size_t begin = at + key.size();
  return config.substr(begin, config.find('\n', begin) - begin);
}

std::string CpuModel() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const size_t colon = line.find(':');
    if (colon == std::string::npos) break;
    return line.substr(line.find_first_not_of(' ', colon + 1));
  }
  return "unknown";
}

json Comparable(const RunProvenance& p) {
  return {{"commit", p.commit},
          {"blas", p.blas},
          {"blas_kernel", p.blas_kernel},
          {"blas_threads", p.blas_threads},
          {"torch_version", p.torch_version},
          {"torch_cpu_capability", p.torch_cpu_capability},
          {"torch_threads", p.torch_threads}};
}

}  // namespace

std::string RunProvenance::ToJson() const {
  json j = Comparable(*this);
  j["torch_interop_threads"] = torch_interop_threads;
  j["environment"] = environment;
  j["cpu"] = cpu;
  return j.dump();
}

RunProvenance CollectRunProvenance() {
  RunProvenance p;
  p.commit = BuildCommit();
  p.blas = DescribeBlas();
  p.blas_kernel = BlasKernel();
  p.blas_threads = BlasThreads();
  p.torch_version = std::to_string(TORCH_VERSION_MAJOR) + "." + std::to_string(TORCH_VERSION_MINOR) + "." +
                    std::to_string(TORCH_VERSION_PATCH);
  p.torch_cpu_capability = TorchCpuCapability();
  p.torch_threads = at::get_num_threads();
  p.torch_interop_threads = at::get_num_interop_threads();
  for (const char* name : {"OPENBLAS_CORETYPE", "ATEN_CPU_CAPABILITY", "ONEDNN_MAX_CPU_ISA", "OMP_NUM_THREADS"})
    if (const char* value = std::getenv(name)) p.environment[name] = value;
  p.cpu = CpuModel();
  return p;
}

}  // namespace taskgeo::asac
