// Durable files: SHA-256 against the published test vectors, checksummed trees, random ids,
// the names the service accepts; and the CLI's messages as the service reads them.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>

#include "helpers/mesh_checks.h"
#include "nuoffset/errors.h"
#include "nuoffset/service/child_process.h"
#include "nuoffset/service/durable_files.h"

namespace fs = std::filesystem;
using namespace nuoffset;

TEST(DurableFiles, Sha256MatchesTheStandardVectors) {
  const fs::path dir = checks::scratchDir("sha_vectors");
  fs::create_directories(dir / "sub");
  writeFileDurably((dir / "abc").string(), "abc");
  writeFileDurably((dir / "sub" / "empty").string(), "");
  // FIPS 180-2 examples.
  EXPECT_EQ(sha256OfFile((dir / "abc").string()),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(sha256OfFile((dir / "sub" / "empty").string()),
            "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  const auto files = checksumTree(dir.string());
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].name, "abc");
  EXPECT_EQ(files[0].size, 3u);
  EXPECT_EQ(files[1].name, "sub/empty");
  syncTree(dir.string());
  renameFolderDurably((dir / "sub").string(), (dir / "moved").string());
  EXPECT_TRUE(fs::exists(dir / "moved" / "empty"));
  EXPECT_THROW(sha256OfFile((dir / "missing").string()), IoError);
}

TEST(DurableFiles, RandomIdsAre128BitHex) {
  std::set<std::string> seen;
  for (int i = 0; i < 1000; ++i) {
    const std::string id = randomId128();
    ASSERT_EQ(id.size(), 32u);
    EXPECT_EQ(id.find_first_not_of("0123456789abcdef"), std::string::npos);
    seen.insert(id);
  }
  EXPECT_EQ(seen.size(), 1000u);
}

TEST(DurableFiles, SafeNames) {
  for (const char* ok : {"cube.stl", "Part_2-b+c.STL", "a"}) EXPECT_TRUE(isSafeFileName(ok)) << ok;
  for (const std::string& bad :
       {std::string(""), std::string(".."), std::string("../x.stl"), std::string("/etc/passwd"),
        std::string("a/b"), std::string("a\\b"), std::string(".hidden"), std::string("a b.stl"),
        std::string("a\0b", 3), std::string(129, 'a')})
    EXPECT_FALSE(isSafeFileName(bad)) << bad;
}

TEST(ChildProcess, ReadsTheCliMessageAndItsJsonPath) {
  CliMessage m = lastCliMessage(
      "job: part 1/2 done\nvdb_nuoffset: error: job.json: parts[2].at: must be [x, y]\n");
  EXPECT_EQ(m.kind, "error");
  EXPECT_EQ(m.message, "job.json: parts[2].at: must be [x, y]");
  EXPECT_EQ(m.path, "parts[2].at");
  m = lastCliMessage("vdb_nuoffset: error: job.json: parts[0] ('cube'): cube.stl: leaves\n");
  EXPECT_EQ(m.path, "parts[0]");
  m = lastCliMessage("vdb_nuoffset: I/O error: cube.stl: write failed (disk full?)\n");
  EXPECT_EQ(m.kind, "I/O error");
  EXPECT_EQ(m.path, "");
  m = lastCliMessage("Segmentation fault\n");
  EXPECT_EQ(m.kind, "");
  EXPECT_EQ(m.message, "Segmentation fault");
  const std::vector<std::string> cmd = workerCommand("/bin/exe", size_t(1) << 30);
  ASSERT_EQ(cmd.size(), 4u);
  EXPECT_EQ(cmd[1], "--progress-json");
  EXPECT_EQ(cmd[2], "--memory-budget");
  EXPECT_GE(std::stod(cmd[3]), 1.0);
}

TEST(ChildProcess, RunsAndReportsExitAndProgressLines) {
  ChildProcess c({"/bin/sh", "-c", "echo '{\"progress\": 0.5}' >&2; echo oops >&2; exit 3"}, "/");
  std::vector<std::string> lines;
  const ChildExit e = c.wait([&](const std::string& l) { lines.push_back(l); });
  EXPECT_EQ(e.code, 3);
  EXPECT_EQ(lines, std::vector<std::string>{"{\"progress\": 0.5}"});
  EXPECT_EQ(e.tail, "oops\n");
  ChildProcess k({"/bin/sleep", "30"}, "/");
  k.terminate();
  EXPECT_EQ(k.wait({}).signal, 15);
}
