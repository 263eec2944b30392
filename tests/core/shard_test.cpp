// Shards (item i to shard i mod N) and file sets written in pieces.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include "taskgeo/core/checksum.h"
#include "taskgeo/core/error.h"
#include "taskgeo/core/files.h"
#include "taskgeo/core/npy.h"
#include "taskgeo/core/shard.h"

namespace taskgeo {
namespace {

TEST(Shard, EveryItemToExactlyOneShard) {
  for (int n = 1; n <= 7; ++n)
    for (int64_t item = 0; item < 50; ++item) {
      int owners = 0;
      for (int i = 0; i < n; ++i) owners += Shard{i, n}.Owns(item) ? 1 : 0;
      EXPECT_EQ(owners, 1) << item << " of " << n;
      EXPECT_TRUE((Shard{int(item % n), n}.Owns(item)));
    }
}

TEST(Shard, ParsesIndexSlashCountAndSlurmArrays) {
  const Shard s = Shard::Parse("2/5", "--shard");
  EXPECT_EQ(s.index, 2);
  EXPECT_EQ(s.count, 5);
  EXPECT_EQ(s.ToString(), "2/5");
  for (const char* bad : {"5/5", "-1/2", "1/0", "1", "/2", "1/", "a/b", "1/2/3", "1 /2", ""})
    EXPECT_THROW(Shard::Parse(bad, "--shard"), Error) << bad;
  ::setenv("SLURM_ARRAY_TASK_ID", "12", 1);
  ::setenv("SLURM_ARRAY_TASK_MIN", "10", 1);
  ::setenv("SLURM_ARRAY_TASK_COUNT", "4", 1);
  const Shard a = Shard::Parse("array", "--shard");
  EXPECT_EQ(a.index, 2);
  EXPECT_EQ(a.count, 4);
  ::setenv("SLURM_ARRAY_TASK_ID", "14", 1);  // --array=10,14 style: a gap
  EXPECT_THROW(Shard::Parse("array", "--shard"), Error);
  for (const char* v : {"SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT"}) ::unsetenv(v);
  EXPECT_THROW(Shard::Parse("array", "--shard"), Error);
}

TEST(Shard, FromLauncherPrefersMpirunThenSrun) {
  ::setenv("SLURM_PROCID", "3", 1);
  EXPECT_TRUE(Shard::FromLauncher().IsWhole());  // the batch script itself: no step size
  ::setenv("SLURM_STEP_NUM_TASKS", "4", 1);
  EXPECT_EQ(Shard::FromLauncher().ToString(), "3/4");
  ::setenv("OMPI_COMM_WORLD_RANK", "1", 1);
  ::setenv("OMPI_COMM_WORLD_SIZE", "2", 1);
  EXPECT_EQ(Shard::FromLauncher().ToString(), "1/2");
  for (const char* v : {"SLURM_PROCID", "SLURM_STEP_NUM_TASKS", "OMPI_COMM_WORLD_RANK", "OMPI_COMM_WORLD_SIZE"})
    ::unsetenv(v);
  EXPECT_TRUE(Shard::FromLauncher().IsWhole());
}

TEST(FileSet, StreamedPiecesEqualTheWholeAndAFailureLeavesNothing) {
  const std::string dir = (std::filesystem::temp_directory_path() / "taskgeo_streamed_set").string();
  std::filesystem::remove_all(dir);
  MakeDirectories(dir);
  const NpyArray array{{3, 2}, {1, 2, 3, 4, 5, 6}};
  const std::string whole = EncodeNpy(array);
  uint32_t crc = 0;
  WriteFileSetAtomically(std::vector<StreamedFile>{
      {dir + "/a.npy",
       [&](const std::function<void(std::string_view)>& write) {
    write(NpyHeader(array.shape));
    for (const double x : array.data) write(std::string_view(reinterpret_cast<const char*>(&x), sizeof x));
       }},
      {dir + "/b.txt", [&](const std::function<void(std::string_view)>& write) {
         crc = Crc32(ReadFile(dir + "/a.npy.tmp." + std::to_string(::getpid())));  // written before b's producer runs
         write(Crc32Hex(crc));
       }}});
  EXPECT_EQ(ReadFile(dir + "/a.npy"), whole);
  EXPECT_EQ(crc, Crc32(whole));
  EXPECT_EQ(ReadFile(dir + "/b.txt"), Crc32Hex(Crc32(whole)));
  // A producer that throws: the old set stays, no temporary is left.
  EXPECT_THROW(WriteFileSetAtomically(std::vector<StreamedFile>{
                   {dir + "/a.npy", [](const std::function<void(std::string_view)>& write) { write("partial"); }},
                   {dir + "/b.txt", [](const std::function<void(std::string_view)>&) { throw Error("no"); }}}),
               Error);
  EXPECT_EQ(ReadFile(dir + "/a.npy"), whole);
  int files = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(files, 2);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace taskgeo
