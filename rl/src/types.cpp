#include "taskgeo/rl/types.h"

namespace taskgeo::rl {

// Adding a value to an enum of types.h: one row here.
const SpellingTable<TemperatureSchedule>& Spellings(TemperatureSchedule) {
  static const SpellingTable<TemperatureSchedule> table{"schedule",
                                                        {{TemperatureSchedule::kMew, "mew"},
                                                         {TemperatureSchedule::kConstant, "const"},
                                                         {TemperatureSchedule::kConstant, "constant"},
                                                         {TemperatureSchedule::kEntropyTarget, "auto"},
                                                         {TemperatureSchedule::kEntropyTarget, "entropy-target"},
                                                         {TemperatureSchedule::kLinearBeta, "linear-beta"},
                                                         {TemperatureSchedule::kExponential, "exp"},
                                                         {TemperatureSchedule::kOptimal, "optimal"}}};
  return table;
}
const SpellingTable<MewConvention>& Spellings(MewConvention) {
  static const SpellingTable<MewConvention> table{"MEW convention",
                                                  {{MewConvention::kText, "text"},
                                                   {MewConvention::kAlgorithm1, "algorithm1"},
                                                   {MewConvention::kReferenceCode, "reference-code"},
                                                   {MewConvention::kBregman, "bregman"}}};
  return table;
}
const SpellingTable<FrictionWindow>& Spellings(FrictionWindow) {
  static const SpellingTable<FrictionWindow> table{"friction window",
                                                   {{FrictionWindow::kSokal, "sokal"},
                                                    {FrictionWindow::kGeyerMonotone, "geyer"},
                                                    {FrictionWindow::kGeyerPositive, "geyer-ips"},
                                                    {FrictionWindow::kBatchMeans, "batch-means"},
                                                    {FrictionWindow::kReferenceCode, "reference-code"}}};
  return table;
}
const SpellingTable<FrictionEstimatorKind>& Spellings(FrictionEstimatorKind) {
  static const SpellingTable<FrictionEstimatorKind> table{
      "friction estimator", {{FrictionEstimatorKind::kFft, "fft"}, {FrictionEstimatorKind::kRolling, "rolling"}}};
  return table;
}
const SpellingTable<FrictionSource>& Spellings(FrictionSource) {
  static const SpellingTable<FrictionSource> table{
      "friction source", {{FrictionSource::kExact, "exact"}, {FrictionSource::kSampled, "sampled"}}};
  return table;
}

bool AnnealRuns(TemperatureSchedule schedule) { return schedule != TemperatureSchedule::kConstant; }
bool OnlineRuns(TemperatureSchedule schedule) { return schedule != TemperatureSchedule::kOptimal; }

}  // namespace taskgeo::rl
