// The core layer's text and file I/O: .npy round trips (through bytes and
// through a file), an atomic write that fails midway, and the strict parsers.
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <cmath>
#include <csignal>
#include <filesystem>
#include <limits>

#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/npy.h"
#include "taskgeo/core/parse.h"

namespace taskgeo {
namespace {

namespace fs = std::filesystem;

// A fresh directory under the system temporary one, removed on destruction.
struct TempDir {
  explicit TempDir(const std::string& name) : path(fs::temp_directory_path() / name) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~TempDir() { fs::remove_all(path); }
  std::string File(const std::string& name) const { return (path / name).string(); }
  bool HoldsTemporaries() const {
    for (const auto& e : fs::directory_iterator(path))
      if (e.path().filename().string().find(".tmp.") != std::string::npos) return true;
    return false;
  }
  fs::path path;
};

TEST(Npy, EveryDoubleSurvivesTheRoundTripBitForBit) {
  const double inf = std::numeric_limits<double>::infinity();
  NpyArray a{{2, 4}, {0.1, -0.0, 1e-310, std::numeric_limits<double>::max(), -inf, inf, 1.0 / 3.0, -2.5e-7}};
  const NpyArray b = DecodeNpy(EncodeNpy(a), "bytes");
  EXPECT_EQ(b.shape, a.shape);
  ASSERT_EQ(b.data.size(), a.data.size());
  for (size_t i = 0; i < a.data.size(); ++i) {
    EXPECT_EQ(std::signbit(b.data[i]), std::signbit(a.data[i])) << i;
    EXPECT_EQ(b.data[i], a.data[i]) << i;
  }
  // NaN too, and a file on disk; a 1-D and a 3-D shape.
  TempDir dir("taskgeo_npy_round_trip");
  const NpyArray c{{3}, {std::nan(""), 1.0, 2.0}};
  WriteNpy(dir.File("c.npy"), c);
  const NpyArray d = ReadNpy(dir.File("c.npy"));
  EXPECT_EQ(d.shape, c.shape);
  EXPECT_TRUE(std::isnan(d.data[0]));
  EXPECT_EQ(d.data[2], 2.0);
  const NpyArray e{{2, 1, 3}, {1, 2, 3, 4, 5, 6}};
  EXPECT_EQ(DecodeNpy(EncodeNpy(e), "3-D").shape, e.shape);
  // The format's own promise: the header (magic, version, length, dict) is
  // padded so that the data start on a 64-byte boundary.
  const std::string bytes = EncodeNpy(e);
  EXPECT_EQ(bytes.substr(0, 6), "\x93NUMPY");
  EXPECT_EQ((bytes.size() - 6 * sizeof(double)) % 64, 0u);
  EXPECT_THROW(ReadNpy(dir.File("absent.npy")), Error);
}

// A write that runs out of room (the file-size limit, so the kernel refuses
// the write itself, as on a full disk) leaves the old file whole and no
// temporary file behind.
TEST(Files, AWriteThatFailsMidwayLeavesTheOldFileWhole) {
  TempDir dir("taskgeo_atomic_failure");
  const std::string path = dir.File("out.bin");
  WriteFileAtomically(path, "old contents");
  rlimit saved{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &saved), 0);
  rlimit small = saved;
  small.rlim_cur = 4096;
  const auto handler = std::signal(SIGXFSZ, SIG_IGN);
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  bool threw = false;
  try {
    WriteFileAtomically(path, std::string(size_t{1} << 20, 'x'));
  } catch (const Error& e) {
    threw = true;
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  ::setrlimit(RLIMIT_FSIZE, &saved);
  std::signal(SIGXFSZ, handler);
  EXPECT_TRUE(threw);
  EXPECT_EQ(ReadFile(path), "old contents");
  EXPECT_FALSE(dir.HoldsTemporaries());
  // A directory that does not exist: refused, naming the path.
  EXPECT_THROW(WriteFileAtomically(dir.File("none/out.bin"), "x"), Error);
  WriteFileAtomically(path, "new");
  EXPECT_EQ(ReadFile(path), "new");
}

TEST(Parse, NumbersListsAndRangesAreStrict) {
  EXPECT_EQ(ParseFinite("0.2", "--alpha"), 0.2);
  EXPECT_EQ(ParseFinite("-1e-300", "--alpha"), -1e-300);
  for (const char* bad : {"0.2x", " ", "nan", "inf", "-inf", "1e999", "0x"}) {
    try {
      ParseFinite(bad, "--alpha");
      ADD_FAILURE() << "'" << bad << "' accepted";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("--alpha"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(ParseVector("1,-2.5,3e2", "--from"), (std::vector<double>{1, -2.5, 300}));
  EXPECT_EQ(ParseVector("0.5", "--from", 1), std::vector<double>{0.5});
  EXPECT_THROW(ParseVector("1,2", "--from", 3), Error);
  EXPECT_THROW(ParseVector("1,,2", "--from"), Error);
  EXPECT_THROW(ParseVector("1,2,", "--from"), Error);
  EXPECT_EQ(ParseRange("-1:1", "--range"), std::make_pair(-1.0, 1.0));
  EXPECT_THROW(ParseRange("1:1", "--range"), Error);
  EXPECT_THROW(ParseRange("1:-1", "--range"), Error);
  EXPECT_THROW(ParseRange("-1", "--range"), Error);
}

TEST(Parse, FormatVectorJoinsWithTheGivenDigits) {
  const Eigen::Vector3d v(0.1, -1.0 / 3.0, 1e-300);
  EXPECT_EQ(FormatVector(v), "0.1, -0.3333333333333333, 1e-300");
  EXPECT_EQ(FormatVector(v, 4, ","), "0.1,-0.3333,1e-300");
  EXPECT_EQ(FormatVector(Eigen::VectorXd()), "");
  // precision 0 reads back exactly.
  const Eigen::Vector2d w(0.1 + 0.2, std::nextafter(1.0, 2.0));
  const std::vector<double> back = ParseVector(FormatVector(w, 0, ","), "round trip");
  EXPECT_EQ(back[0], w[0]);
  EXPECT_EQ(back[1], w[1]);
}

}  // namespace
}  // namespace taskgeo
