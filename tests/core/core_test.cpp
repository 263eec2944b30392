// The core layer's guards: checksums, number text, memory estimates, .npy
// decoding of damaged headers, and file sets written as a whole.
#include <gtest/gtest.h>

#include <filesystem>

#include "taskgeo/core/checksum.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/npy.h"
#include "taskgeo/core/parse.h"
#include "taskgeo/core/resources.h"

namespace taskgeo {
namespace {

TEST(Checksum, Crc32CheckValueAndContinuation) {
  // The CRC-32 (IEEE) check value: crc("123456789") = 0xCBF43926.
  EXPECT_EQ(Crc32("123456789"), 0xcbf43926u);
  EXPECT_EQ(Crc32Hex(Crc32("123456789")), "cbf43926");
  EXPECT_EQ(Crc32("6789", Crc32("12345")), Crc32("123456789"));
  EXPECT_EQ(Crc32(""), 0u);
}

TEST(Parse, FormatNumberIsTheShortestRoundTrip) {
  EXPECT_EQ(FormatNumber(0.2), "0.2");
  EXPECT_EQ(FormatNumber(1e-300), "1e-300");
  EXPECT_EQ(FormatNumber(0.0), "0");
  EXPECT_EQ(std::strtod(FormatNumber(0.1 + 0.2).c_str(), nullptr), 0.1 + 0.2);
  EXPECT_THROW(ParseFinite("", "--alpha"), Error);
}

TEST(Resources, OversizeRequestsFailNamingTheSize) {
  EXPECT_NO_THROW(RequireMemory(1e3, "a small request"));
  try {
    RequireMemory(1e30, "a grid of 1e29 points");
    ADD_FAILURE() << "1e30 bytes accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("a grid of 1e29 points needs about 1e+12 EB"), std::string::npos) << e.what();
  }
  EXPECT_EQ(FormatBytes(512), "512 B");
  EXPECT_EQ(FormatBytes(2.5e9), "2.5 GB");
}

TEST(Npy, DamagedHeadersAreRefused) {
  const std::string good = EncodeNpy({{2, 3}, {1, 2, 3, 4, 5, 6}});
  EXPECT_EQ(DecodeNpy(good, "good").data.size(), 6u);
  std::string bad = good;
  bad.replace(bad.find("(2, 3)"), 6, "(2, x)");
  EXPECT_THROW(DecodeNpy(bad, "letter in shape"), Error);
  bad = good;
  bad.replace(bad.find("(2, 3)"), 6, "(9999999999999999, 3)");
  EXPECT_THROW(DecodeNpy(bad, "huge shape"), Error);
  EXPECT_THROW(DecodeNpy(good.substr(0, good.size() - 8), "truncated"), Error);
}

TEST(Files, AFileSetReplacesTheOldOneWholeOrNotAtAll) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / "taskgeo_file_set";
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string a = (dir / "a.txt").string(), last = (dir / "last.txt").string();
  WriteFileSetAtomically({{a, "old a"}, {last, "old last"}});
  EXPECT_EQ(ReadFile(a), "old a");
  // A member that cannot be renamed into place (its name is a directory):
  // the old last file is gone before any member moves, so no last file
  // sits beside members of another set; no temporary file remains.
  const std::string blocked = (dir / "blocked").string();
  fs::create_directories(blocked);
  EXPECT_THROW(WriteFileSetAtomically({{a, "new a"}, {blocked, "x"}, {last, "new last"}}), Error);
  EXPECT_FALSE(fs::exists(last));
  for (const auto& e : fs::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp."), std::string::npos) << e.path();
  EXPECT_THROW(RequireWritable(blocked, "--out"), Error);
  EXPECT_THROW(RequireWritable((dir / "none" / "f.npy").string(), "--out"), Error);
  EXPECT_NO_THROW(RequireWritable(a, "--out"));
  WriteFileSetAtomically({{a, "new a"}, {last, "new last"}});
  EXPECT_EQ(ReadFile(a) + ReadFile(last), "new anew last");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace taskgeo
