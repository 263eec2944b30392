#include "taskgeo/rl/types.h"

#include <vector>

#include "taskgeo/core/error.h"

namespace taskgeo::rl {
namespace {

// One spelling table row: the value, its canonical name, an optional alias.
template <class E>
struct Spelling {
  E value;
  const char* name;
  const char* alias;
};

// Adding a value to an enum of types.h: one row here.
constexpr Spelling<TemperatureSchedule> kSchedules[] = {
    {TemperatureSchedule::kMew, "mew", nullptr},
    {TemperatureSchedule::kConstant, "const", "constant"},
    {TemperatureSchedule::kEntropyTarget, "auto", "entropy-target"},
    {TemperatureSchedule::kLinearBeta, "linear-beta", nullptr},
    {TemperatureSchedule::kExponential, "exp", nullptr},
    {TemperatureSchedule::kOptimal, "optimal", nullptr},
};
constexpr Spelling<MewConvention> kConventions[] = {
    {MewConvention::kText, "text", nullptr},
    {MewConvention::kAlgorithm1, "algorithm1", nullptr},
    {MewConvention::kReferenceCode, "reference-code", nullptr},
    {MewConvention::kBregman, "bregman", nullptr},
};
constexpr Spelling<FrictionWindow> kWindows[] = {
    {FrictionWindow::kSokal, "sokal", nullptr},
    {FrictionWindow::kGeyerMonotone, "geyer", nullptr},
    {FrictionWindow::kGeyerPositive, "geyer-ips", nullptr},
    {FrictionWindow::kBatchMeans, "batch-means", nullptr},
    {FrictionWindow::kReferenceCode, "reference-code", nullptr},
};
constexpr Spelling<FrictionEstimatorKind> kEstimators[] = {
    {FrictionEstimatorKind::kFft, "fft", nullptr},
    {FrictionEstimatorKind::kRolling, "rolling", nullptr},
};
constexpr Spelling<FrictionSource> kSources[] = {
    {FrictionSource::kExact, "exact", nullptr},
    {FrictionSource::kSampled, "sampled", nullptr},
};

template <class E, size_t N>
std::string NameOf(const Spelling<E> (&table)[N], E value) {
  for (const Spelling<E>& s : table)
    if (s.value == value) return s.name;
  return "unknown";
}

// "a, b or c" of the canonical names (of the rows `keep` accepts, if given).
template <class E, size_t N>
std::string Expected(const Spelling<E> (&table)[N], bool (*keep)(E) = nullptr) {
  std::vector<const char*> names;
  for (const Spelling<E>& s : table)
    if (!keep || keep(s.value)) names.push_back(s.name);
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(names[i]);
  return out;
}

const auto& TableOf(TemperatureSchedule) { return kSchedules; }
const auto& TableOf(MewConvention) { return kConventions; }
const auto& TableOf(FrictionWindow) { return kWindows; }
const auto& TableOf(FrictionEstimatorKind) { return kEstimators; }
const auto& TableOf(FrictionSource) { return kSources; }

template <class E, size_t N>
E ValueOf(const Spelling<E> (&table)[N], const std::string& name, const char* what) {
  for (const Spelling<E>& s : table)
    if (name == s.name || (s.alias && name == s.alias)) return s.value;
  throw Error("unknown " + std::string(what) + " '" + name + "' (expected " + Expected(table) + ")");
}

}  // namespace

bool AnnealRuns(TemperatureSchedule schedule) { return schedule != TemperatureSchedule::kConstant; }
bool OnlineRuns(TemperatureSchedule schedule) { return schedule != TemperatureSchedule::kOptimal; }

template <class E>
std::string Names(bool (*keep)(E)) {
  return Expected(TableOf(E{}), keep);
}
template std::string Names<TemperatureSchedule>(bool (*)(TemperatureSchedule));
template std::string Names<MewConvention>(bool (*)(MewConvention));
template std::string Names<FrictionWindow>(bool (*)(FrictionWindow));
template std::string Names<FrictionEstimatorKind>(bool (*)(FrictionEstimatorKind));
template std::string Names<FrictionSource>(bool (*)(FrictionSource));

std::string ToString(TemperatureSchedule schedule) { return NameOf(kSchedules, schedule); }
std::string ToString(MewConvention convention) { return NameOf(kConventions, convention); }
std::string ToString(FrictionWindow window) { return NameOf(kWindows, window); }
std::string ToString(FrictionEstimatorKind kind) { return NameOf(kEstimators, kind); }
std::string ToString(FrictionSource source) { return NameOf(kSources, source); }

TemperatureSchedule TemperatureScheduleFromString(const std::string& name) {
  return ValueOf(kSchedules, name, "schedule");
}
MewConvention MewConventionFromString(const std::string& name) { return ValueOf(kConventions, name, "MEW convention"); }
FrictionWindow FrictionWindowFromString(const std::string& name) { return ValueOf(kWindows, name, "friction window"); }
FrictionEstimatorKind FrictionEstimatorKindFromString(const std::string& name) {
  return ValueOf(kEstimators, name, "friction estimator");
}
FrictionSource FrictionSourceFromString(const std::string& name) { return ValueOf(kSources, name, "friction source"); }

}  // namespace taskgeo::rl
