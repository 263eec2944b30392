// The friction tensor against closed forms and independent identities.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "../reference/reference_values.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/geometry/friction.h"
#include "taskgeo/geometry/metric_field.h"
#include "taskgeo/mdp/builders.h"

namespace {

using namespace taskgeo;
using geometry::FrictionMethod;

TEST(Friction, BanditIsBetaTimesCovariance) {
  Eigen::MatrixXd arms(3, 2);
  arms << 1, 0, 0, 1, 0.5, 0.5;
  const mdp::Mdp bandit = mdp::Bandit(arms);
  mdp::MaxEntOptions o;
  o.alpha = 0.25;
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(bandit, Eigen::Vector2d(0.2, -0.1), o);
  const Eigen::VectorXd p = sol.policy.row(0).transpose();
  const Eigen::RowVectorXd mean = p.transpose() * arms;
  const Eigen::MatrixXd centred = arms.rowwise() - mean;
  const Eigen::MatrixXd cov = centred.transpose() * p.asDiagonal() * centred;
  const geometry::FrictionTensor z = geometry::ComputeFriction(bandit, sol);
  EXPECT_LT((z.zeta - 4.0 * cov).cwiseAbs().maxCoeff(), 1e-14);
}

TEST(Friction, TwoStateChainGeometricAutocorrelation) {
  const mdp::Mdp chain = mdp::TwoStateChain(0.8);
  mdp::MaxEntOptions o;
  o.alpha = 0.5;
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(chain, Eigen::VectorXd::Constant(1, 0.3), o);
  // C(t) = Var (1 - q0 - q1)^t, summed from t = 0: Var / (q0 + q1).
  const double q0 = sol.policy(0, 1), q1 = sol.policy(1, 1);
  const double var = sol.stationary[0] * sol.stationary[1];
  const geometry::FrictionTensor z = geometry::ComputeFriction(chain, sol);
  EXPECT_NEAR(z.zeta(0, 0), 2.0 * var / (q0 + q1), 1e-13);
  geometry::FrictionOptions fo;
  fo.method = FrictionMethod::kTruncated;
  fo.power_iteration_stationary = false;
  fo.horizon = 3;
  const double rho = 1 - q0 - q1;
  EXPECT_NEAR(geometry::ComputeFriction(chain, sol, fo).zeta(0, 0), 2.0 * var * (1 + rho + rho * rho + rho * rho * rho),
              1e-13);
}

TEST(Friction, TruncatedConvergesToExact) {
  mdp::RandomMdpOptions ro;
  ro.num_states = 8;
  ro.seed = 11;
  const mdp::Mdp m = mdp::RandomErgodicMdp(ro);
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.4, 0.1), {});
  const Eigen::MatrixXd exact = geometry::ComputeFriction(m, sol).zeta;
  geometry::FrictionOptions fo;
  fo.method = FrictionMethod::kTruncated;
  double previous = INFINITY;
  for (int T : {1, 4, 16, 64}) {
    fo.horizon = T;
    const double err = (geometry::ComputeFriction(m, sol, fo).zeta - exact).cwiseAbs().maxCoeff();
    EXPECT_LT(err, previous);
    previous = err;
  }
  EXPECT_LT(previous, 1e-10 * exact.cwiseAbs().maxCoeff());
}

TEST(Friction, TruncatedAtTwoThousandMatchesTheIndependentSum) {
  // definitions §2: on the ridge the T = 2000 sum saturates near T * Var (~2.2e3 at
  // (0.3, 0.3)) while the exact friction is 2.6e9. Reference: the explicit sum of
  // lags 0..2000 in 60-digit arithmetic with the exact stationary law
  // (tests/reference/make_reference.py). The paper's power-iteration law (the
  // default) is symmetric at these points, as the exact one is. 1e-9 relative:
  // measured worst 1.4e-10 (exact mu at (0.3, 0.3): the double-precision law of a
  // chain that mixes in ~1e9 steps), 1.1e-11 with the power-iteration law.
  const mdp::Mdp m = mdp::GridWorld();
  for (const taskgeo_reference::FrictionPoint& r : taskgeo_reference::kTruncated) {
    SCOPED_TRACE(testing::Message() << "lambda = (" << r.lambda1 << ", " << r.lambda2 << ")");
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(r.lambda1, r.lambda2), {});
    geometry::FrictionOptions fo;
    fo.method = FrictionMethod::kTruncated;
    fo.horizon = taskgeo_reference::kTruncatedHorizon;
    for (const bool power : {false, true}) {
      fo.power_iteration_stationary = power;
      const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol, fo);
      for (int e = 0; e < 4; ++e) {
        const double got = z.zeta(e / 2, e % 2), want = r.zeta[static_cast<size_t>(e)];
        std::printf("T = 2000 %s mu: zeta(%d,%d) = %.17g, reference %.17g, rel %.1e\n", power ? "power" : "exact",
                    e / 2, e % 2, got, want, got / want - 1);
        EXPECT_NEAR(got / want, 1.0, 1e-9) << "zeta(" << e / 2 << ", " << e % 2 << ")";
      }
    }
  }
}

TEST(Friction, SampledEstimatorWithinErrorBarsOfExact) {
  mdp::RandomMdpOptions ro;
  ro.num_states = 6;
  ro.num_actions = 3;
  ro.seed = 5;
  const mdp::Mdp m = mdp::RandomErgodicMdp(ro);
  mdp::MaxEntOptions o;
  o.alpha = 0.5;
  const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, Eigen::Vector2d(0.5, -0.3), o);
  const Eigen::MatrixXd exact = geometry::ComputeFriction(m, sol).zeta;
  geometry::FrictionOptions fo;
  fo.method = FrictionMethod::kSampled;
  fo.trajectory_length = 40000;
  fo.replicas = 10;
  const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol, fo);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      EXPECT_GT(z.standard_error(i, j), 0);
      EXPECT_LT(std::abs(z.zeta(i, j) - exact(i, j)), 4.5 * z.standard_error(i, j))
          << i << j << ": " << z.zeta(i, j) << " vs " << exact(i, j) << " +/- " << z.standard_error(i, j);
    }
  // The full-lag sum is far noisier than the windowed one.
  fo.lags.window = geometry::LagWindow::kFull;
  EXPECT_GT(geometry::ComputeFriction(m, sol, fo).standard_error.maxCoeff(), 2 * z.standard_error.maxCoeff());
}

TEST(Friction, MetricSymmetricPositiveSemiDefinite) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    mdp::RandomMdpOptions ro;
    ro.num_features = 3;
    ro.seed = seed;
    const mdp::Mdp m = mdp::RandomErgodicMdp(ro);
    const geometry::FrictionTensor z =
        geometry::ComputeFriction(m, mdp::SolveMaxEnt(m, Eigen::Vector3d(0.2, 0.1, -0.4), {}));
    EXPECT_EQ((z.metric - z.metric.transpose()).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_GE(Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(z.metric).eigenvalues().minCoeff(), -1e-12);
  }
}

TEST(Friction, FluctuationDissipationOnTheDeterministicGridWorld) {
  // definitions §2: Hess theta* = zeta + zeta^T - beta C(0) (deterministic dynamics).
  const mdp::Mdp m = mdp::GridWorld();
  const double h = 1e-4;
  for (const Eigen::Vector2d& lambda : {Eigen::Vector2d(-0.5, -0.5), Eigen::Vector2d(0.0, 0.8),
                                        Eigen::Vector2d(0.5, -0.5), Eigen::Vector2d(-0.3, 0.2)}) {
    const mdp::MaxEntSolution sol = mdp::SolveMaxEnt(m, lambda, {});
    const geometry::FrictionTensor z = geometry::ComputeFriction(m, sol);
    const Eigen::MatrixXd predicted = z.zeta + z.zeta.transpose() - z.beta * z.covariance;
    Eigen::Matrix2d hessian;
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d up = lambda, down = lambda;
      up[j] += h;
      down[j] -= h;
      hessian.col(j) =
          (mdp::SolveMaxEnt(m, up, {}).feature_mean - mdp::SolveMaxEnt(m, down, {}).feature_mean) / (2 * h);
    }
    EXPECT_LT((hessian - predicted).cwiseAbs().maxCoeff(), 1e-6 * std::max(1.0, predicted.cwiseAbs().maxCoeff()))
        << "lambda " << lambda.transpose() << "\nFD\n"
        << hessian << "\nGreen-Kubo\n"
        << predicted;
  }
}

TEST(Friction, FiniteAndPositiveSemiDefiniteDeepInTheMetastableRegion) {
  const mdp::Mdp m = mdp::GridWorld();
  const geometry::FrictionTensor z = geometry::ComputeFriction(m, mdp::SolveMaxEnt(m, Eigen::Vector2d(0.9, 0.9), {}));
  ASSERT_TRUE(z.zeta.allFinite());
  EXPECT_GT(z.zeta(0, 0), 1e20);                        // the exact friction on the ridge is astronomically large
  EXPECT_NEAR(z.zeta(0, 0) / z.zeta(1, 1), 1.0, 1e-6);  // mirror symmetry
  const Eigen::Vector2d eig = Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d>(z.metric).eigenvalues();
  EXPECT_GE(eig.minCoeff(), -1e-9 * eig.maxCoeff());
  EXPECT_LT(z.accuracy, 1e-9);
}

TEST(MetricField, ThreadsChunksAndResumeGiveTheSameField) {
  const mdp::Mdp m = mdp::GridWorld({5, 0.0});
  const geometry::GridAxes grid = geometry::GridAxes::Uniform(2, -1.0, 1.0, 9);
  geometry::MetricFieldOptions o;
  o.threads = 1;
  o.progress = false;
  const geometry::MetricField one = geometry::SampleMetricField(m, grid, o);
  o.threads = 2;
  o.chunk_size = 7;
  const std::string dir = (std::filesystem::temp_directory_path() / "taskgeo_field_resume").string();
  std::filesystem::remove_all(dir);
  o.checkpoint_dir = dir;
  geometry::MetricFieldSummary s;
  const geometry::MetricField two = geometry::SampleMetricField(m, grid, o, &s);
  EXPECT_EQ(s.chunks, 12);
  EXPECT_EQ(s.chunks_resumed, 0);
  // Warm starts differ between chunkings; the answers agree to the solver tolerance.
  EXPECT_LT((one.zeta - two.zeta).cwiseAbs().maxCoeff(), 1e-9 * one.zeta.cwiseAbs().maxCoeff());
  EXPECT_LT((one.gain - two.gain).cwiseAbs().maxCoeff(), 1e-12);
  // Chunk files are named chunk-<index>-<CRC-32>.npy: remove chunk 3.
  std::vector<std::string> chunk_files;
  for (const auto& e : std::filesystem::directory_iterator(dir))
    if (e.path().filename().string().rfind("chunk-", 0) == 0) chunk_files.push_back(e.path().string());
  std::sort(chunk_files.begin(), chunk_files.end());
  ASSERT_EQ(chunk_files.size(), 12u);
  std::filesystem::remove(chunk_files[3]);
  const geometry::MetricField resumed = geometry::SampleMetricField(m, grid, o, &s);
  EXPECT_EQ(s.chunks_resumed, 11);
  EXPECT_EQ((resumed.zeta - two.zeta).cwiseAbs().maxCoeff(), 0.0);
  // A checkpoint of another job is refused, naming what differs.
  o.maxent.alpha = 0.3;
  try {
    geometry::SampleMetricField(m, grid, o);
    ADD_FAILURE() << "a checkpoint of alpha 0.2 was resumed at alpha 0.3";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("/maxent/alpha: 0.2 in the checkpoint, 0.3 now"), std::string::npos)
        << e.what();
  }
  // So is a chunk whose bytes changed (its checksum fails).
  o.maxent.alpha = 0.2;
  std::string bytes = ReadFile(chunk_files[5]);
  bytes[bytes.size() - 9] ^= 1;
  WriteFileAtomically(chunk_files[5], bytes);
  EXPECT_THROW(geometry::SampleMetricField(m, grid, o), Error);
  std::filesystem::remove_all(dir);
}

TEST(MetricField, ShardsAssembleTheFieldOfOneProcessExactly) {
  const mdp::Mdp m = mdp::GridWorld({5, 0.0});
  const geometry::GridAxes grid = geometry::GridAxes::Uniform(2, -1.0, 1.0, 9);
  geometry::MetricFieldOptions o;
  o.threads = 2;
  o.chunk_size = 4;  // 21 chunks, the last of 1 point
  o.progress = false;
  const geometry::MetricField one = geometry::SampleMetricField(m, grid, o);
  // Three shards without a checkpoint; the root takes the others' chunks
  // as an MPI run's rank 0 receives them.
  geometry::MetricField root;
  for (int i = 0; i < 3; ++i) {
    o.shard = Shard{i, 3};
    geometry::MetricFieldSummary s;
    geometry::MetricField part = geometry::SampleMetricField(m, grid, o, &s);
    EXPECT_EQ(s.chunks_computed, 7);
    EXPECT_EQ(s.chunks_missing, 14);
    EXPECT_EQ(s.points_computed, i == 2 ? 6 * 4 + 1 : 28);  // shard 2 owns chunk 20, the 1-point one
    if (i == 0) {
      root = std::move(part);
      continue;
    }
    for (int64_t c = i; c < geometry::NumChunks(grid, o); c += 3)
      geometry::RestoreChunkData(geometry::ChunkData(part, o, c), o, c, root, "chunk " + std::to_string(c));
  }
  EXPECT_EQ((root.zeta - one.zeta).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((root.gain - one.gain).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((root.feature_mean - one.feature_mean).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((root.residual - one.residual).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_THROW(geometry::RestoreChunkData(std::vector<double>(5, 0.0), o, 0, root, "short"), Error);
  o.shard = Shard{3, 3};
  EXPECT_THROW(geometry::SampleMetricField(m, grid, o), Error);
  // The memory estimate: the field's records once (1 + 2 + 4 + 4 = 11
  // doubles per point at L = 2) with each point's status and reason string,
  // per thread a chunk's records twice and the chain, the pieces.
  o.shard = Shard{};
  EXPECT_EQ(geometry::MetricFieldBytes(m, grid, o, 0),
            81 * (11 * 8.0 + sizeof(geometry::PointStatus) + sizeof(std::string)) + 3 * 8.0 * (1 << 17));
  EXPECT_GT(geometry::MetricFieldBytes(m, grid, o, 2),
            geometry::MetricFieldBytes(m, grid, o, 0) + 2 * (2 * 4 * 11 * 8.0));
}

TEST(MetricField, SaveLoadRoundTrip) {
  const mdp::Mdp m = mdp::GridWorld({4, 0.0});
  geometry::MetricFieldOptions o;
  o.progress = false;
  const geometry::MetricField f = geometry::SampleMetricField(m, geometry::GridAxes::Uniform(2, -0.5, 0.5, 5), o);
  const std::string path = (std::filesystem::temp_directory_path() / "taskgeo_field_io.npy").string();
  geometry::SaveMetricField(path, f);
  const geometry::MetricField g = geometry::LoadMetricField(path);
  EXPECT_EQ(g.grid.axes, f.grid.axes);
  EXPECT_EQ((g.zeta - f.zeta).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((g.feature_mean - f.feature_mean).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(g.alpha, f.alpha);
  EXPECT_THROW(geometry::LoadMetricField(path + ".missing.npy"), Error);
  // A companion from another field (a mixed set) fails F.json's checksum.
  geometry::MetricField other = f;
  other.gain.array() += 1.0;
  const std::string other_path = (std::filesystem::temp_directory_path() / "taskgeo_field_other.npy").string();
  geometry::SaveMetricField(other_path, other);
  const std::string gain = path.substr(0, path.size() - 4) + ".gain.npy";
  std::filesystem::copy_file(other_path.substr(0, other_path.size() - 4) + ".gain.npy", gain,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_THROW(geometry::LoadMetricField(path), Error);
}

// A field whose metric is negative definite is refused on loading even
// with consistent checksums: LoadMetricField checks g = (zeta + zeta^T)/2
// for positive semi-definiteness within the stored accuracy.
TEST(MetricField, LoadRefusesANonPositiveMetric) {
  const mdp::Mdp m = mdp::GridWorld({4, 0.0});
  geometry::MetricFieldOptions o;
  o.progress = false;
  geometry::MetricField f = geometry::SampleMetricField(m, geometry::GridAxes::Uniform(2, -0.5, 0.5, 3), o);
  const std::string path = (std::filesystem::temp_directory_path() / "taskgeo_field_negated.npy").string();
  geometry::SaveMetricField(path, f);
  EXPECT_NO_THROW(geometry::LoadMetricField(path));
  f.zeta = -f.zeta;
  geometry::SaveMetricField(path, f);
  try {
    geometry::LoadMetricField(path);
    ADD_FAILURE() << "a negated field was loaded";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("not positive semi-definite at lambda = (-0.5, -0.5)"), std::string::npos)
        << e.what();
  }
}

}  // namespace
