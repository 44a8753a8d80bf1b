// Damaged and foreign library files on the plugin path: each is refused before it is mapped,
// with a message naming the file, and never stops the others from loading or being listed. A
// library mapped past the end of its file kills the process that maps it (SIGBUS), so the
// damaged ones are opened in a child process (a death test) that reports what it got.

#include <elf.h>
#include <link.h>
#include <sys/stat.h>
#include <unistd.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "fdi/error.hpp"
#include "fdi/loader.hpp"
#include "fdi_test_support.hpp"

namespace fdi {
namespace {

namespace fs = std::filesystem;
using ::testing::AllOf;
using ::testing::ExitedWithCode;
using ::testing::HasSubstr;
using ::testing::Not;

const fs::path kIntact = fs::path(FDI_SHIPPED_PLUGIN_DIR) / "libfdi_linear.so";

// `bytes` written to `file`, readable by all and writable by its owner only (the loader refuses
// a library others may write, whatever the umask).
void WriteLibrary(const fs::path& file, const std::string& bytes) {
  test::WriteText(file, bytes);
  fs::permissions(file, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                            fs::perms::others_read);
}

// A copy of the intact library at `file`, cut to `length` bytes when given. (Copied and cut
// in place: a debug build's library is tens of megabytes.)
void CopyIntact(const fs::path& file, std::optional<std::uintmax_t> length = std::nullopt) {
  fs::copy_file(kIntact, file);
  if (length) fs::resize_file(file, *length);
}

// `value`'s bytes written over `file`'s at `offset`.
template <class T>
void Patch(const fs::path& file, std::size_t offset, T value) {
  std::fstream out(file, std::ios::in | std::ios::out | std::ios::binary);
  out.seekp(static_cast<std::streamoff>(offset));
  out.write(reinterpret_cast<const char*>(&value), sizeof value);
}

ElfW(Ehdr) IntactHeader() {
  ElfW(Ehdr) header{};
  std::ifstream in(kIntact, std::ios::binary);
  in.read(reinterpret_cast<char*>(&header), sizeof header);
  return header;
}

// Makes the library file at its argument.
using Damage = std::function<void(const fs::path&)>;

Damage Cut(std::uintmax_t length) {
  return [length](const fs::path& file) { CopyIntact(file, length); };
}

template <class T>
Damage Patched(std::size_t offset, T value) {
  return [offset, value](const fs::path& file) {
    CopyIntact(file);
    Patch(file, offset, value);
  };
}

// Opens plugin `name` in the child process of a death test: it exits 0 with the ConfigError's
// message on stderr, or 1 when the library loaded.
void OpenInChild(const PluginLoader& loader, const std::string& name) {
  try {
    loader.Open(name);
  } catch (const ConfigError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    std::_Exit(0);
  }
  std::fprintf(stderr, "the library was loaded\n");
  std::_Exit(1);
}

// Plugin `name` in `dir` is refused with a ConfigError that names `file` and says `what`.
void ExpectRefused(const fs::path& dir, const std::string& name, const fs::path& file,
                   const std::string& what) {
  const PluginLoader loader({dir.string()}, /*use_environment=*/false);
  EXPECT_EXIT(OpenInChild(loader, name), ExitedWithCode(0),
              AllOf(HasSubstr("Plugin library '" + file.string() + "'"), HasSubstr(what)));
}

// A folder holding libfdi_linear.so made by `damage`, refused with a message that says `what`.
void ExpectLinearRefused(const Damage& damage, const std::string& what) {
  test::TempDir dir;
  damage(dir / "libfdi_linear.so");
  ExpectRefused(dir.path(), "linear", dir / "libfdi_linear.so", what);
}

TEST(DamagedLibrary, TruncatedCopiesAreRefusedBeforeTheyAreMapped) {
  const ElfW(Ehdr) header = IntactHeader();
  const std::uintmax_t size = fs::file_size(kIntact);
  const std::uintmax_t in_program_headers = header.e_phoff + header.e_phentsize * 3 / 2;
  ASSERT_LT(in_program_headers, size / 2);
  const auto long_but = [](std::uintmax_t length) {
    return "is damaged: it is " + std::to_string(length) + " bytes long but its ";
  };
  {
    SCOPED_TRACE("empty");
    ExpectLinearRefused(Cut(0), "is damaged: it is empty (0 bytes); rebuild or reinstall it.");
  }
  {
    SCOPED_TRACE("inside the ELF header");
    ExpectLinearRefused(Cut(20),
                        "is damaged: it is 20 bytes long, shorter than an ELF header, "
                        "which is " +
                            std::to_string(sizeof header) + " bytes");
  }
  {
    SCOPED_TRACE("inside the program headers");
    ExpectLinearRefused(Cut(in_program_headers),
                        long_but(in_program_headers) + "program header table ends at byte " +
                            std::to_string(header.e_phoff + header.e_phnum * header.e_phentsize));
  }
  {
    SCOPED_TRACE("mid-file");
    ExpectLinearRefused(Cut(size / 2), long_but(size / 2));
    ExpectLinearRefused(Cut(size / 2), "(a truncated copy?); rebuild or reinstall it.");
  }
  {
    SCOPED_TRACE("one byte short");
    ExpectLinearRefused(Cut(size - 1), long_but(size - 1));
    ExpectLinearRefused(Cut(size - 1), "ends at byte " + std::to_string(size));
  }
}

TEST(DamagedLibrary, ForeignFilesAreRefusedSayingWhatTheyAre) {
  {
    SCOPED_TRACE("magic");
    ExpectLinearRefused(Patched(1, 'X'),
                        "is not a shared library: it does not begin with the ELF signature");
  }
  {
    SCOPED_TRACE("machine");
    const std::uint16_t other = IntactHeader().e_machine == EM_AARCH64 ? EM_X86_64 : EM_AARCH64;
    ExpectLinearRefused(Patched(offsetof(ElfW(Ehdr), e_machine), other),
                        "is built for " + std::string(other == EM_AARCH64 ? "AArch64" : "x86-64"));
  }
  {
    SCOPED_TRACE("class");
    const unsigned char other = sizeof(void*) == 8 ? ELFCLASS32 : ELFCLASS64;
    ExpectLinearRefused(Patched(EI_CLASS, other), "-bit library, but this fdi is ");
  }
  {
    SCOPED_TRACE("type");
    ExpectLinearRefused(Patched(offsetof(ElfW(Ehdr), e_type), std::uint16_t{ET_EXEC}),
                        "is an executable (ELF type EXEC), not a shared library");
  }
  {
    SCOPED_TRACE("text file");
    ExpectLinearRefused(
        [](const fs::path& file) { WriteLibrary(file, "#!/bin/sh\necho not a library\n"); },
        "is not a shared library");
  }
  {
    SCOPED_TRACE("folder");
    test::TempDir dir;
    fs::create_directory(dir / "libfdi_x.so");
    ExpectRefused(dir.path(), "x", dir / "libfdi_x.so", "is a folder, not a library file");
  }
}

TEST(DamagedLibrary, UnreadableLibraryIsRefused) {
  if (::geteuid() == 0) GTEST_SKIP() << "root reads every file";
  test::TempDir dir;
  fs::copy_file(kIntact, dir / "libfdi_linear.so");
  fs::permissions(dir / "libfdi_linear.so", fs::perms::owner_write);
  const PluginLoader loader({dir.path().string()}, false);
  EXPECT_EXIT(OpenInChild(loader, "linear"), ExitedWithCode(0),
              HasSubstr("Cannot read plugin library '" + (dir / "libfdi_linear.so").string() +
                        "': Permission denied"));
}

TEST(DamagedLibrary, ALinkIsCheckedAsTheFileItLeadsTo) {
  test::TempDir dir;
  fs::create_directory(dir / "store");
  const std::uintmax_t size = fs::file_size(kIntact);
  CopyIntact(dir / "store/linear.so.1", size / 2);
  fs::create_directory(dir / "path");
  fs::create_symlink("../store/linear.so.1", dir / "path/libfdi_linear.so");
  ExpectRefused(dir / "path", "linear", dir / "path/libfdi_linear.so",
                "(a link to '" + (dir / "store/linear.so.1").string() + "') is damaged: it is " +
                    std::to_string(size / 2) + " bytes long");

  // A link to nowhere is the library found, not a reason to load another copy.
  fs::create_symlink("../store/absent.so", dir / "path/libfdi_difference.so");
  const PluginLoader loader({(dir / "path").string(), FDI_SHIPPED_PLUGIN_DIR}, false);
  EXPECT_EXIT(
      OpenInChild(loader, "difference"), ExitedWithCode(0),
      HasSubstr("Cannot read plugin library '" + (dir / "path/libfdi_difference.so").string() +
                "' (a link to '../store/absent.so'): No such file or directory."));

  // An intact library behind a link loads under the link's name.
  fs::rename(dir / "store/linear.so.1", dir / "store/old");
  CopyIntact(dir / "store/linear.so.1");
  const auto plugin = PluginLoader({(dir / "path").string()}, false).Open("linear");
  EXPECT_EQ(plugin->name(), "linear");
  EXPECT_EQ(plugin->file(), dir / "path/libfdi_linear.so");
}

TEST(DamagedLibrary, TheIntactCopyLoadsAndIsMappedFromItsFile) {
  test::TempDir dir;
  const fs::path copy = dir / "libfdi_linear.so";
  CopyIntact(copy);
  {
    const auto plugin = PluginLoader({dir.path().string()}, false).Open("linear");
    EXPECT_EQ(plugin->name(), "linear");
    EXPECT_EQ(plugin->role(), Role::kModel);
    EXPECT_EQ(plugin->file(), copy);
    EXPECT_TRUE(test::Mapped(copy.string()));
  }
  EXPECT_FALSE(test::Mapped(copy.string()));
}

TEST(DamagedLibrary, ALibraryReplacedAfterListingIsCheckedAsItIsWhenOpened) {
  test::TempDir dir;
  const fs::path file = dir / "libfdi_linear.so";
  CopyIntact(file);
  const PluginLoader loader({dir.path().string()}, false);
  bool listed = false;
  for (const auto& listing : loader.List()) {
    listed = listed || (listing.name == "linear" && listing.plugin && listing.file == file);
  }
  ASSERT_TRUE(listed);
  // Replaced the way an install does it: a new file renamed over the old one.
  CopyIntact(dir / "new", fs::file_size(kIntact) / 2);
  fs::rename(dir / "new", file);
  EXPECT_EXIT(OpenInChild(loader, "linear"), ExitedWithCode(0),
              AllOf(HasSubstr("Plugin library '" + file.string() + "' is damaged"),
                    Not(HasSubstr("/proc/"))));
}

// The dynamic loader knows a loaded library by the path it was opened by: libraries opened
// through descriptors must each keep a path of their own while they are loaded.
TEST(DamagedLibrary, EveryLoadedLibraryKeepsAPathOfItsOwn) {
  const auto open = [](const std::string& name) {
    return PluginLoader({FDI_SHIPPED_PLUGIN_DIR}, false).Open(name);
  };
  const auto first = open("linear");
  EXPECT_EQ(open("linear")->name(), "linear") << "a second loader of a loaded library";
  EXPECT_EQ(open("never_alarm")->name(), "never_alarm") << "after the second one let go";
  std::vector<std::shared_ptr<const Plugin>> held;
  for (const std::string name :
       {"difference", "fixed_threshold", "two_sided_cusum", "csv_replay"}) {
    held.push_back(open(name));
    EXPECT_EQ(held.back()->name(), name);
    EXPECT_EQ(open("never_alarm")->name(), "never_alarm") << "after " << name;
  }
}

// List() in a child process: one line per plugin, "name: ok" or "name: file: problem".
void ListInChild(const PluginLoader& loader) {
  std::fprintf(stderr, "\n");
  for (const auto& listing : loader.List()) {
    if (listing.plugin) {
      std::fprintf(stderr, "%s: ok\n", listing.name.c_str());
    } else {
      std::fprintf(stderr, "%s: %s: %s\n", listing.name.c_str(), listing.file.c_str(),
                   listing.problem.c_str());
    }
  }
  std::_Exit(0);
}

TEST(DamagedLibrary, ListShowsEveryGoodPluginAndWhyEachBrokenOneCannotBeUsed) {
  test::TempDir dir;
  std::vector<std::string> good;
  for (const auto& entry : fs::directory_iterator(FDI_SHIPPED_PLUGIN_DIR)) {
    const std::string file = entry.path().filename().string();
    if (!file.starts_with("libfdi_") || !file.ends_with(".so")) continue;
    fs::copy_file(entry.path(), dir / file);
    if (file == "libfdi_linear.so") {
      fs::resize_file(dir / file, fs::file_size(dir / file) / 2);
    } else {
      good.push_back(file.substr(7, file.size() - 10));
    }
  }
  ASSERT_GE(good.size(), 5u);
  WriteLibrary(dir / "libfdi_notes.so", "not a library\n");
  fs::create_directory(dir / "libfdi_folder.so");
  fs::copy_file(std::string(FDI_TEST_PLUGIN_DIR) + "/libfdi_schema_thrower.so",
                dir / "libfdi_schema_thrower.so");

  std::vector<::testing::Matcher<const std::string&>> expected;
  for (const auto& name : good) expected.push_back(HasSubstr("\n" + name + ": ok\n"));
  const std::string linear = (dir / "libfdi_linear.so").string();
  expected.push_back(
      HasSubstr("linear: " + linear + ": Plugin library '" + linear + "' is damaged: it is "));
  expected.push_back(HasSubstr("notes: " + (dir / "libfdi_notes.so").string() +
                               ": Plugin library '" + (dir / "libfdi_notes.so").string() +
                               "' is not a shared library"));
  expected.push_back(HasSubstr("folder: " + (dir / "libfdi_folder.so").string() +
                               ": Plugin library '" + (dir / "libfdi_folder.so").string() +
                               "' is a folder"));
  expected.push_back(
      HasSubstr("libfdi_schema_thrower.so' failed while declaring its "
                "parameters: the parameter declarations refused"));
  const PluginLoader loader({dir.path().string()}, false);
  EXPECT_EXIT(ListInChild(loader), ExitedWithCode(0), ::testing::AllOfArray(expected));
}

}  // namespace
}  // namespace fdi
