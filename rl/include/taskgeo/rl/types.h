#pragma once
// The rl layer's named choices. Each is an enum whose spellings (the CLI's,
// the Python bindings' and run.json's) are one table in rl/src/types.cpp
// (core/spellings.h): ToString gives the canonical spelling, FromString<E>
// also takes the aliases and throws taskgeo::Error naming the text and what
// was expected, Names<E> lists the spellings for help texts.
#include <string>

#include "taskgeo/core/spellings.h"

namespace taskgeo::rl {

// A temperature schedule: how alpha = 1 / beta moves from alpha0 (which
// runner takes which: AnnealRuns, OnlineRuns below).
enum class TemperatureSchedule {
  kMew,            // "mew": constant thermodynamic speed from the reward friction (a MewConvention)
  kConstant,       // "const" (alias "constant"): alpha = alpha0
  kEntropyTarget,  // "auto" (alias "entropy-target"): SAC's controller, Adam on log alpha
  kLinearBeta,     // "linear-beta": beta linear in the update count
  kExponential,    // "exp": alpha geometric in the update count
  kOptimal,        // "optimal": the lag-regret-optimal schedule (needs the exact MDP)
};

// The four MEW update rules of definitions §5. zeta = the one-sided reward
// autocovariance sum (no beta prefactor), S2 the two-sided sum.
enum class MewConvention {
  kText,           // "text" (the paper's text, default): d beta = eta / sqrt(zeta + eps)
  kAlgorithm1,     // "algorithm1": d beta = eta / (beta sqrt(zeta + eps))
  kReferenceCode,  // "reference-code": d beta = eta / sqrt(max(beta zeta, 1e-3))
  kBregman,        // "bregman": d beta = eta sqrt(beta / (S2 + eps)), constant speed in
                   // theta_s''(beta) / beta, the exact lag regret's metric
};

// Which estimator of zeta a window of rewards gets (rl/reward_friction.h).
enum class FrictionWindow {
  // "sokal" (default): sum C(k) over k <= M, M the smallest lag with
  // M >= c tau_int(M), tau_int(M) = 1/2 + sum_{k=1}^{M} C(k)/C(0): the fixed
  // point of M <- c tau_int(M) (Sokal 1989), so the window adapts to the
  // correlation time it measures.
  kSokal,
  // "geyer": Geyer's (1992) initial monotone sequence. G_m = C(2m) + C(2m+1)
  // summed while positive, each G_m lowered to min(G_m, G_{m-1});
  // zeta = sum G_m, the last lag 2m+1. Needs no constant; for reversible
  // chains the sequence it truncates is positive and decreasing.
  kGeyerMonotone,
  // "geyer-ips": the initial positive sequence (the same without the
  // monotone lowering).
  kGeyerPositive,
  // "batch-means": S2 = b * (sample variance of the means of B = n / b
  // batches of b = floor(sqrt n) rewards), zeta = (S2 + C(0)) / 2. A check
  // on the lag sums that never looks at single lags.
  kBatchMeans,
  // "reference-code": every lag, k = 0..n-1. Degenerate (rl/reward_friction.h);
  // kept to reproduce the authors' code only.
  kReferenceCode,
};

// How the autocovariance of the reward window is kept.
enum class FrictionEstimatorKind {
  kFft,      // "fft": recompute the whole window by FFT at every update (reference)
  kRolling,  // "rolling": lags 0..max_lag kept up to date as rewards arrive
};

// Where the tabular anneal's MEW rule gets its friction.
enum class FrictionSource {
  kExact,    // "exact": the exact zeta(beta), S2(beta) at the current beta
  kSampled,  // "sampled": the FFT estimator on N rewards of pi*(beta), fresh each stage
};

// Which schedules each runner takes: the tabular anneal (rl/anneal.h) every
// one but const, which never reaches alpha_final; the online schedulers
// (rl/temperature.h, ASAC) every one but optimal, which needs the exact MDP.
bool AnnealRuns(TemperatureSchedule schedule);
bool OnlineRuns(TemperatureSchedule schedule);

const SpellingTable<TemperatureSchedule>& Spellings(TemperatureSchedule);
const SpellingTable<MewConvention>& Spellings(MewConvention);
const SpellingTable<FrictionWindow>& Spellings(FrictionWindow);
const SpellingTable<FrictionEstimatorKind>& Spellings(FrictionEstimatorKind);
const SpellingTable<FrictionSource>& Spellings(FrictionSource);
// rl::ToString(schedule), rl::Names<TemperatureSchedule>(AnnealRuns): "mew, auto, ...".
using taskgeo::Names;
using taskgeo::ToString;

}  // namespace taskgeo::rl
