#include "fdi/io.hpp"
#include "fdi/run_folder.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "fdi/error.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using ::fdi::test::ErrorOf;
using ::fdi::test::ReadText;
using ::fdi::test::TempDir;
using ::fdi::test::WriteText;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

// The names in `dir`, sorted (hidden ones included).
std::vector<std::string> Names(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir))
    names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

// Every path below `dir`, relative to it, sorted.
std::vector<std::string> Tree(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::recursive_directory_iterator(dir)) {
    names.push_back(entry.path().lexically_relative(dir).string());
  }
  std::sort(names.begin(), names.end());
  return names;
}

// A binary string of every byte value, in a random order (fixed seed).
std::string Bytes(std::size_t size, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> byte(0, 255);
  std::string text(size, '\0');
  for (char& c : text) c = static_cast<char>(byte(rng));
  return text;
}

// ---- WriteFileAtomically ---------------------------------------------------------------------

TEST(Io, WriteFileAtomicallyWritesContent) {
  TempDir dir;
  const std::string content = "line 1\r\nline 2\n" + std::string(1, '\0') + Bytes(70000, 1);
  WriteFileAtomically(dir / "out.bin", content);
  EXPECT_EQ(ReadText(dir / "out.bin"), content);
}

TEST(Io, WriteFileAtomicallyWritesEmptyContent) {
  TempDir dir;
  WriteFileAtomically(dir / "empty.txt", "");
  ASSERT_TRUE(fs::is_regular_file(dir / "empty.txt"));
  EXPECT_EQ(fs::file_size(dir / "empty.txt"), 0u);
}

TEST(Io, WriteFileAtomicallyReplacesExistingFile) {
  TempDir dir;
  WriteText(dir / "out.txt", std::string(1000, 'o'));
  WriteFileAtomically(dir / "out.txt", "new");
  EXPECT_EQ(ReadText(dir / "out.txt"), "new");
}

TEST(Io, WriteFileAtomicallyLeavesNoTemporaryFile) {
  TempDir dir;
  WriteFileAtomically(dir / "out.txt", "a");
  WriteFileAtomically(dir / "out.txt", "b");
  WriteFileAtomically(dir / "other.txt", "c");
  EXPECT_THAT(Names(dir.path()), ElementsAre("other.txt", "out.txt"));
}

TEST(Io, WriteFileAtomicallyInMissingDirectoryThrowsRunErrorNamingFile) {
  TempDir dir;
  const fs::path file = dir / "missing/out.txt";
  try {
    WriteFileAtomically(file, "x");
    FAIL() << "expected a RunError";
  } catch (const RunError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + file.string() + "'"));
  }
  EXPECT_TRUE(Names(dir.path()).empty());
}

TEST(Io, WriteFileAtomicallyOverAFolderThrowsAndLeavesNoTemporary) {
  TempDir dir;
  fs::create_directory(dir / "folder");
  const fs::path file = dir / "folder";
  try {
    WriteFileAtomically(file, "x");
    FAIL() << "expected a RunError";
  } catch (const RunError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + file.string() + "'"));
  }
  EXPECT_THAT(Names(dir.path()), ElementsAre("folder"));
  EXPECT_TRUE(fs::is_directory(dir / "folder"));
}

// ---- ReadTextFile ----------------------------------------------------------------------------

TEST(Io, ReadTextFileReadsWholeFileExactly) {
  TempDir dir;
  const std::string content = "a\r\nb\n" + std::string(3, '\0') + Bytes(200000, 2);
  WriteText(dir / "in.bin", content);
  EXPECT_EQ(ReadTextFile(dir / "in.bin"), content);
}

TEST(Io, ReadTextFileReadsEmptyFile) {
  TempDir dir;
  WriteText(dir / "empty.txt", "");
  EXPECT_EQ(ReadTextFile(dir / "empty.txt"), "");
}

TEST(Io, ReadTextFileOfMissingFileThrowsDataErrorNamingIt) {
  TempDir dir;
  const fs::path file = dir / "absent.csv";
  try {
    ReadTextFile(file);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + file.string() + "'"));
  }
}

TEST(Io, ReadTextFileOfFolderThrowsDataError) {
  TempDir dir;
  std::string text;
  try {
    text = ReadTextFile(dir.path());
  } catch (const DataError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + dir.path().string() + "'"));
    return;
  }
  ADD_FAILURE() << "ReadTextFile of a folder returned '" << text << "' instead of throwing";
}

TEST(Io, ReadTextFileReadsUpToItsLimitAndRefusesMore) {
  TempDir dir;
  WriteText(dir / "at.txt", std::string(1000, 'a'));
  EXPECT_EQ(ReadTextFile(dir / "at.txt", 1000).size(), 1000u);
  WriteText(dir / "over.txt", std::string(1001, 'a'));
  try {
    ReadTextFile(dir / "over.txt", 1000);
    FAIL() << "expected a DataError";
  } catch (const DataError& e) {
    EXPECT_EQ(std::string(e.what()), "'" + (dir / "over.txt").string() +
                                         "' is larger than 1000 bytes, the most fdi reads of "
                                         "such a file.");
  }
}

TEST(Io, ReadTextFileStopsAtItsLimitOnAnEndlessDevice) {
  const std::string message = ErrorOf([] { ReadTextFile("/dev/zero", 1 << 20); });
  EXPECT_EQ(message, "'/dev/zero' is larger than 1 MiB, the most fdi reads of such a file.");
}

// Writes `bytes` bytes into the FIFO `file` from a thread, until the reader has closed it.
class FifoWriter {
 public:
  FifoWriter(const fs::path& file, std::size_t bytes)
      : thread_([file, bytes] {
          // The reader may close early: a write then fails with EPIPE instead of killing the
          // test with SIGPIPE.
          sigset_t pipe;
          sigemptyset(&pipe);
          sigaddset(&pipe, SIGPIPE);
          pthread_sigmask(SIG_BLOCK, &pipe, nullptr);
          const int fd = ::open(file.c_str(), O_WRONLY);
          if (fd < 0) return;
          const std::string chunk(4096, 'x');
          for (std::size_t sent = 0; sent < bytes;) {
            const ssize_t n = ::write(fd, chunk.data(), std::min(chunk.size(), bytes - sent));
            if (n <= 0) break;
            sent += static_cast<std::size_t>(n);
          }
          ::close(fd);
        }) {}
  ~FifoWriter() { thread_.join(); }

 private:
  std::thread thread_;
};

TEST(Io, ReadTextFileReadsAFifoAndStopsAtItsLimit) {
  TempDir dir;
  const fs::path fifo = dir / "fifo";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  {
    FifoWriter writer(fifo, 10000);
    EXPECT_EQ(ReadTextFile(fifo, 10000), std::string(10000, 'x'));
  }
  {
    FifoWriter writer(fifo, std::size_t{4} << 20);
    EXPECT_EQ(ErrorOf([&] { ReadTextFile(fifo, 1 << 20); }),
              "'" + fifo.string() + "' is larger than 1 MiB, the most fdi reads of such a file.");
  }
}

TEST(Io, ReadTextFileReadsSixteenMebibytesByDefault) {
  TempDir dir;
  WriteText(dir / "big.txt", std::string(kMaxTextFileBytes + 1, 'a'));
  EXPECT_THAT(ErrorOf([&] { ReadTextFile(dir / "big.txt"); }), HasSubstr("larger than 16 MiB"));
}

// ---- RunFolder -------------------------------------------------------------------------------

TEST(Io, RunFolderRefusesExistingTargetWithoutForce) {
  TempDir dir;
  const fs::path target = dir / "run";
  fs::create_directory(target);
  WriteText(target / "old.txt", "old");
  try {
    RunFolder folder(target, false);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + target.string() + "'"));
    EXPECT_THAT(e.what(), HasSubstr("--force"));
  }
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
  EXPECT_THAT(Tree(target), ElementsAre("old.txt"));
  EXPECT_EQ(ReadText(target / "old.txt"), "old");
}

TEST(Io, RunFolderWritesToStagingAndTargetAppearsAtCommit) {
  TempDir dir;
  const fs::path target = dir / "run";
  RunFolder folder(target, false);
  EXPECT_EQ(folder.target(), target);
  const fs::path file = folder.File("result.csv");
  EXPECT_EQ(file.filename(), "result.csv");
  EXPECT_NE(file.parent_path(), target);
  EXPECT_EQ(file.parent_path().parent_path(), dir.path()) << "staging is a sibling of the target";
  WriteFileAtomically(file, "t,x\n");
  WriteFileAtomically(folder.File("config.ini"), "[run]\n");
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(fs::is_regular_file(file));

  folder.Commit();
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
  EXPECT_THAT(Tree(target), ElementsAre(kFolderMarker, "config.ini", "result.csv"));
  EXPECT_TRUE(IsFdiFolder(target));
  EXPECT_EQ(ReadText(target / "result.csv"), "t,x\n");
  EXPECT_FALSE(fs::exists(file.parent_path()));
}

TEST(Io, RunFolderCreatesMissingParents) {
  TempDir dir;
  const fs::path target = dir / "a/b/run";
  {
    RunFolder folder(target, false);
    WriteFileAtomically(folder.File("x.txt"), "x");
    folder.Commit();
  }
  EXPECT_EQ(ReadText(target / "x.txt"), "x");
  EXPECT_THAT(Names(dir / "a/b"), ElementsAre("run"));
}

TEST(Io, RunFolderWithoutCommitLeavesNoTargetAndNoStaging) {
  TempDir dir;
  const fs::path target = dir / "run";
  {
    RunFolder folder(target, false);
    WriteFileAtomically(folder.File("partial.csv"), "t\n1\n");
    ASSERT_FALSE(Names(dir.path()).empty()) << "the staging folder exists while writing";
  }
  EXPECT_TRUE(Names(dir.path()).empty());
}

TEST(Io, RunFolderUnwoundByExceptionLeavesNoTargetAndNoStaging) {
  TempDir dir;
  const fs::path target = dir / "run";
  EXPECT_THROW(
      {
        RunFolder folder(target, false);
        WriteFileAtomically(folder.File("partial.csv"), "t\n");
        throw RunError("a stage failed");
      },
      RunError);
  EXPECT_TRUE(Names(dir.path()).empty());
}

TEST(Io, RunFolderForceReplacesExistingFolderOnlyAtCommit) {
  TempDir dir;
  const fs::path target = dir / "run";
  fs::create_directories(target / "sub");
  WriteText(target / kFolderMarker, "");
  WriteText(target / "old.txt", "old");
  WriteText(target / "sub/deep.txt", "deep");
  WriteText(target / "same.txt", "before");

  RunFolder folder(target, true);
  WriteFileAtomically(folder.File("new.txt"), "new");
  WriteFileAtomically(folder.File("same.txt"), "after");
  // Until Commit the old run is untouched.
  EXPECT_THAT(Tree(target),
              ElementsAre(kFolderMarker, "old.txt", "same.txt", "sub", "sub/deep.txt"));
  EXPECT_EQ(ReadText(target / "same.txt"), "before");

  folder.Commit();
  EXPECT_THAT(Tree(target), ElementsAre(kFolderMarker, "new.txt", "same.txt"));
  EXPECT_EQ(ReadText(target / "same.txt"), "after");
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
}

TEST(Io, RunFolderForceWithoutCommitKeepsTheOldFolder) {
  TempDir dir;
  const fs::path target = dir / "run";
  fs::create_directory(target);
  WriteText(target / kFolderMarker, "");
  WriteText(target / "old.txt", "old");
  {
    RunFolder folder(target, true);
    WriteFileAtomically(folder.File("new.txt"), "new");
  }
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
  EXPECT_THAT(Tree(target), ElementsAre(kFolderMarker, "old.txt"));
}

TEST(Io, RunFolderForceRefusesAFolderFdiDidNotWrite) {
  TempDir dir;
  const fs::path target = dir / "mine";
  fs::create_directory(target);
  WriteText(target / "chain.ini", "[plant]\n");
  WriteText(target / "data.csv", "t\n0\n");
  try {
    RunFolder folder(target, true);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + target.string() + "'"));
    EXPECT_THAT(e.what(), HasSubstr("--force does not replace it"));
    EXPECT_THAT(e.what(), HasSubstr(".fdi-folder"));
  }
  EXPECT_THAT(Tree(target), ElementsAre("chain.ini", "data.csv"));
  EXPECT_THAT(Names(dir.path()), ElementsAre("mine"));
}

TEST(Io, RunFolderCommitKeepsResultsWhenAFolderFdiDidNotWriteAppeared) {
  TempDir dir;
  const fs::path target = dir / "run";
  RunFolder folder(target, true);
  const fs::path file = folder.File("result.csv");
  WriteFileAtomically(file, "r");
  fs::create_directory(target);  // someone else's folder took the name meanwhile
  WriteText(target / "theirs.txt", "theirs");
  EXPECT_THROW(folder.Commit(), RunError);
  EXPECT_THAT(Tree(target), ElementsAre("theirs.txt"));
  EXPECT_EQ(ReadText(file), "r");
}

TEST(Io, RunFolderForceOnMissingTargetCreatesIt) {
  TempDir dir;
  const fs::path target = dir / "run";
  RunFolder folder(target, true);
  WriteFileAtomically(folder.File("a.txt"), "a");
  folder.Commit();
  EXPECT_THAT(Tree(target), ElementsAre(kFolderMarker, "a.txt"));
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
}

TEST(Io, RunFolderRefusesRegularFileTarget) {
  TempDir dir;
  const fs::path target = dir / "run";
  WriteText(target, "a file");
  try {
    RunFolder folder(target, false);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + target.string() + "'"));
  }
  EXPECT_EQ(ReadText(target), "a file");
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
}

TEST(Io, RunFolderForceRefusesRegularFileTarget) {
  TempDir dir;
  const fs::path target = dir / "run";
  WriteText(target, "a file");
  try {
    RunFolder folder(target, true);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + target.string() + "'"));
    EXPECT_THAT(e.what(), HasSubstr("not a folder"));
  }
  EXPECT_EQ(ReadText(target), "a file");
  EXPECT_THAT(Names(dir.path()), ElementsAre("run"));
}

TEST(Io, RunFolderCommitKeepsResultsWhenTargetAppeared) {
  TempDir dir;
  const fs::path target = dir / "run";
  RunFolder folder(target, false);
  const fs::path file = folder.File("result.csv");
  WriteFileAtomically(file, "r");
  fs::create_directory(target);  // Another run took the name meanwhile.
  try {
    folder.Commit();
    FAIL() << "expected a RunError";
  } catch (const RunError& e) {
    EXPECT_THAT(e.what(), HasSubstr("'" + target.string() + "'"));
    EXPECT_THAT(e.what(), HasSubstr("'" + file.parent_path().string() + "'"));
  }
  EXPECT_TRUE(fs::is_empty(target));
  EXPECT_EQ(ReadText(file), "r");
}

TEST(Io, RunFolderAcceptsTargetWithTrailingSeparator) {
  TempDir dir;
  const fs::path target = dir.path().string() + "/run/";
  bool committed = true;
  std::string why;
  try {
    RunFolder folder(target, false);
    WriteFileAtomically(folder.File("a.txt"), "a");
    folder.Commit();
  } catch (const Error& e) {
    committed = false;
    why = e.what();
  }
  const bool clean =
      committed && fs::is_directory(dir / "run") &&
      Tree(dir / "run") == std::vector<std::string>{std::string(kFolderMarker), "a.txt"} &&
      Names(dir.path()) == std::vector<std::string>{"run"};
  ASSERT_TRUE(clean) << why;
  EXPECT_EQ(ReadText(dir / "run/a.txt"), "a");
}

// The id of a process that ran and is gone (a child that exited and was reaped).
pid_t GonePid() {
  const pid_t child = ::fork();
  if (child == 0) _exit(0);
  int status = 0;
  ::waitpid(child, &status, 0);
  return child;
}

std::string Name(const std::string& base, const std::string& tag, pid_t pid) {
  return base + ".fdi-" + tag + "." + std::to_string(pid);
}

// ---- Leftovers, temporaries ------------------------------------------------------------------

TEST(Io, SiblingNamesCarryTheTagAndThisProcess) {
  EXPECT_EQ(Sibling("runs/a", "partial"), fs::path(Name("runs/a", "partial", ::getpid())));
}

TEST(Io, RemoveLeftoversTakesOnlyWhatGoneFdiProcessesLeft) {
  TempDir dir;
  const pid_t gone = GonePid();
  const pid_t alive = ::getppid();
  WriteText(dir / Name("model.json", "tmp", gone), "half a model");
  WriteText(dir / Name("plant.csv", "partial", gone), "t\n0\n");
  fs::create_directories(dir / Name("run", "partial", gone) / "sub");
  WriteText(dir / Name("run", "partial", gone) / kFolderMarker, "");
  WriteText(dir / Name("run", "partial", gone) / "sub/traces.csv", "t\n");
  fs::create_directory(dir / Name("empty", "old", gone));
  // Kept: a live process's, a folder fdi did not mark, names fdi does not make, this process's.
  WriteText(dir / Name("other.json", "tmp", alive), "in progress");
  fs::create_directory(dir / Name("theirs", "partial", gone));
  WriteText(dir / Name("theirs", "partial", gone) / "data.csv", "mine");
  WriteText(dir / ("notes.tmp." + std::to_string(gone)), "notes");
  WriteText(dir / (Name("x", "tmp", gone) + "x"), "not a pid");
  WriteText(dir / Name("own", "tmp", ::getpid()), "mine");
  testing::internal::CaptureStderr();
  EXPECT_EQ(RemoveLeftovers(dir.path()), 4);
  const std::string said = testing::internal::GetCapturedStderr();
  EXPECT_THAT(said, HasSubstr("removed '" + (dir / Name("plant.csv", "partial", gone)).string() +
                              "', left by an fdi process that was stopped (pid " +
                              std::to_string(gone) + ")"));
  std::vector<std::string> expected{Name("other.json", "tmp", alive),
                                    Name("own", "tmp", ::getpid()), Name("theirs", "partial", gone),
                                    "notes.tmp." + std::to_string(gone),
                                    Name("x", "tmp", gone) + "x"};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(Names(dir.path()), expected);
  EXPECT_EQ(RemoveLeftovers(dir.path()), 0);
}

TEST(Io, RemoveTemporariesRemovesWhatIsBeingWrittenAndNothingElse) {
  TempDir dir;
  WriteText(dir / "keep.txt", "keep");
  // In a child: an interruption ends the process, and later Temporaries would wait for good.
  EXPECT_EXIT(
      {
        const Temporary folder(dir / "run.partial");
        fs::create_directories(dir / "run.partial/models");
        WriteText(dir / "run.partial/models/m.json", "{}");
        const Temporary file(dir / "out.csv.partial");
        WriteText(dir / "out.csv.partial", "t\n");
        { const Temporary gone(dir / "done.csv"); }  // released: not removed
        WriteText(dir / "done.csv", "t\n");
        const int removed = RemoveTemporaries();
        _exit(removed == 2 ? 0 : 10 + removed);
      },
      testing::ExitedWithCode(0), "");
  EXPECT_EQ(Names(dir.path()), (std::vector<std::string>{"done.csv", "keep.txt"}));
}

TEST(Io, ARunFolderBeingWrittenIsATemporary) {
  TempDir dir;
  EXPECT_EXIT(
      {
        RunFolder run(dir / "run", false);
        WriteFileAtomically(run.File("traces.csv"), "t\n");
        _exit(RemoveTemporaries() == 1 ? 0 : 1);
      },
      testing::ExitedWithCode(0), "");
  EXPECT_TRUE(Names(dir.path()).empty());
}

// ---- What fdi may write over -------------------------------------------------------------------

TEST(Io, SameFileSeesThroughSpellingsAndLinks) {
  TempDir dir;
  WriteText(dir / "a.csv", "t\n");
  fs::create_directory(dir / "sub");
  fs::create_hard_link(dir / "a.csv", dir / "hard.csv");
  fs::create_symlink(dir / "a.csv", dir / "soft.csv");
  EXPECT_TRUE(SameFile(dir / "a.csv", dir / "sub/../a.csv"));
  EXPECT_TRUE(SameFile(dir / "a.csv", dir / "hard.csv"));
  EXPECT_TRUE(SameFile(dir / "soft.csv", dir / "a.csv"));
  EXPECT_TRUE(SameFile(dir / "new.json", dir / "sub/../new.json"));  // neither exists
  EXPECT_FALSE(SameFile(dir / "a.csv", dir / "new.json"));
  WriteText(dir / "b.csv", "t\n");
  EXPECT_FALSE(SameFile(dir / "a.csv", dir / "b.csv"));
  // A relative path is taken from the current folder, also when nothing of it exists yet.
  const fs::path before = fs::current_path();
  fs::current_path(dir.path());
  EXPECT_TRUE(SameFile("new.json", dir / "new.json"));
  EXPECT_TRUE(SameFile("soft.csv", dir / "hard.csv"));
  EXPECT_FALSE(SameFile("new.json", dir / "sub/new.json"));
  fs::current_path(before);
}

TEST(Io, RefuseInputNamesTheInputAndWhatNamesIt) {
  TempDir dir;
  WriteText(dir / "data.csv", "t\n");
  const std::vector<InputFile> inputs{{dir / "chain.ini", "the chain's config"},
                                      {dir / "data.csv", "[plant] file"}};
  try {
    RefuseInput(dir / "sub/../data.csv", inputs, "The model file of [model.y]");
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_THAT(e.what(), HasSubstr("The model file of [model.y] '"));
    EXPECT_THAT(e.what(), HasSubstr("' is [plant] file, which the chain reads"));
  }
  EXPECT_THAT(test::ConfigErrorOf([&] { RefuseInput(dir.path(), inputs, "The run folder"); }),
              HasSubstr("holds the chain's config ('" + (dir / "chain.ini").string() + "')"));
  RefuseInput(dir / "model.json", inputs, "The model file");  // not an input
  fs::create_directory(dir / "runs");
  RefuseInput(dir / "runs", inputs, "The run folder");  // holds none
}

TEST(Io, CheckReplaceNeedsForceAndWhatFdiWrote) {
  TempDir dir;
  CheckReplace("The file", dir / "absent.csv", false, false, "x");
  WriteText(dir / "a.csv", "t\n");
  EXPECT_EQ(test::ConfigErrorOf([&] { CheckReplace("The file", dir / "a.csv", false, true, "x"); }),
            "The file '" + (dir / "a.csv").string() +
                "' exists already; pass --force to replace it, or -o to pick another.");
  EXPECT_EQ(test::ConfigErrorOf(
                [&] { CheckReplace("The file", dir / "a.csv", true, false, "a CSV fdi wrote"); }),
            "The file '" + (dir / "a.csv").string() +
                "' exists and is not a CSV fdi wrote, so --force does not replace it: fdi "
                "replaces only what it wrote. Remove it yourself, or pick another with -o.");
  CheckReplace("The file", dir / "a.csv", true, true, "x");
  fs::create_symlink(dir / "nowhere", dir / "dangling");
  EXPECT_THAT(
      test::ConfigErrorOf([&] { CheckReplace("The file", dir / "dangling", false, true, "x"); }),
      HasSubstr("exists already"));
}

TEST(Io, JsonFormatReadsTheFormatOfAJsonObjectOnly) {
  TempDir dir;
  WriteText(dir / "m.json", " \n{\"weights\": [1, 2], \"format\": \"fdi.mlp\"}\n");
  WriteText(dir / "array.json", "[{\"format\": \"fdi.mlp\"}]");
  WriteText(dir / "number.json", "{\"format\": 3}");
  WriteText(dir / "broken.json", "{\"format\": \"fdi.mlp\"");
  WriteText(dir / "data.csv", "t,u\n0,1\n");
  EXPECT_EQ(JsonFormat(dir / "m.json"), "fdi.mlp");
  for (const char* name : {"array.json", "number.json", "broken.json", "data.csv", "absent"}) {
    EXPECT_EQ(JsonFormat(dir / name), "") << name;
  }
  EXPECT_EQ(JsonFormat(dir.path()), "");
}

TEST(Io, CheckFreeSpaceRefusesMoreThanTheDiskHolds) {
  TempDir dir;
  CheckFreeSpace(dir / "plant.csv", 1, "1 sample");
  const std::uintmax_t available = fs::space(dir.path()).available;
  try {
    CheckFreeSpace(dir / "plant.csv", available + (std::uintmax_t{1} << 40), "1e12 samples");
    FAIL() << "expected a RunError";
  } catch (const RunError& e) {
    EXPECT_THAT(e.what(), HasSubstr("Not enough free space for '" + (dir / "plant.csv").string() +
                                    "': 1e12 samples need about "));
    EXPECT_THAT(e.what(), HasSubstr(" MB free."));
  }
  // A file named relative to the current folder, which does not exist yet.
  const fs::path before = fs::current_path();
  fs::current_path(dir.path());
  EXPECT_THROW(CheckFreeSpace("plant.csv", available + (std::uintmax_t{1} << 40), "x"), RunError);
  fs::current_path(before);
}

}  // namespace
}  // namespace fdi
