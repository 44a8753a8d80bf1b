#pragma once

#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>

#include "fdi/export.hpp"

namespace fdi {

/// Writes `content` to `file` whole or not at all: to a temporary file beside it, flushed, then
/// renamed over the target. Throws RunError naming the file.
FDI_EXPORT void WriteFileAtomically(const std::filesystem::path& file, std::string_view content);

/// The most ReadTextFile reads unless told otherwise.
inline constexpr std::uint64_t kMaxTextFileBytes = std::uint64_t{16} << 20;

/// Reads a whole text file of at most `max_bytes` bytes; throws DataError naming it when it
/// cannot be read or holds more. The size is checked while reading, so an endless input (a FIFO,
/// /dev/zero) stops at the limit too.
FDI_EXPORT std::string ReadTextFile(const std::filesystem::path& file,
                                    std::uint64_t max_bytes = kMaxTextFileBytes);

/// `target.fdi-TAG.PID`: a name beside `target` that only this process uses, for what is written
/// before it is renamed into place (TAG: partial, tmp, old). It is registered as a Temporary by
/// its writer, and RemoveLeftovers recognises it by its pattern.
FDI_EXPORT std::filesystem::path Sibling(const std::filesystem::path& target, std::string_view tag);

/// The file fdi puts in every folder it writes (run and bench folders, their temporary
/// siblings): `--force` replaces only a folder that holds it.
inline constexpr std::string_view kFolderMarker = ".fdi-folder";

/// Whether `folder` is a folder fdi wrote (it holds kFolderMarker).
FDI_EXPORT bool IsFdiFolder(const std::filesystem::path& folder);

/// Removes from `dir` what fdi processes that no longer run left there (a SIGKILL, a power cut):
/// the names Sibling makes whose process id is not alive, when a file, or a folder that holds
/// kFolderMarker or nothing. Says so on stderr for each; returns how many were removed. Names
/// of live processes, and names fdi does not make, are left alone.
FDI_EXPORT int RemoveLeftovers(const std::filesystem::path& dir);

/// A file or folder being written that is not yet in place: while it lives, an interruption of
/// the process (RemoveTemporaries, from the `fdi` command's SIGINT/SIGTERM handling) removes
/// the path. It does not remove the path itself: its owner renames or removes it.
class FDI_EXPORT Temporary {
 public:
  explicit Temporary(std::filesystem::path path);
  ~Temporary();
  Temporary(const Temporary&) = delete;
  Temporary& operator=(const Temporary&) = delete;

 private:
  std::uint64_t id_;
};

/// Removes every live Temporary's path, and makes every later Temporary wait for good (the
/// process is about to exit). Returns how many paths it removed. Safe to call from any thread
/// while others write.
FDI_EXPORT int RemoveTemporaries() noexcept;

/// A file a chain reads, and what names it (the config file, "[plant] scenario", ...).
struct InputFile {
  std::filesystem::path path;
  std::string origin;
};

/// Whether `a` and `b` name one file: the same normalised absolute path, or the same file
/// through links.
FDI_EXPORT bool SameFile(const std::filesystem::path& a, const std::filesystem::path& b);

/// Throws ConfigError when `target` is one of `inputs`, or (for a folder `target`) holds one:
/// `what` names the output in the message ("the model file of [model.speed]").
FDI_EXPORT void RefuseInput(const std::filesystem::path& target, std::span<const InputFile> inputs,
                            std::string_view what);

/// Refuses to replace an existing `target` without `force`, and, with `force`, one that fdi did
/// not write (`written_by_fdi` false; `kind` says what fdi would have written). Throws
/// ConfigError whose message starts with `what` ("The run folder"); does nothing when `target`
/// does not exist.
FDI_EXPORT void CheckReplace(std::string_view what, const std::filesystem::path& target, bool force,
                             bool written_by_fdi, std::string_view kind);

/// The "format" of a JSON file holding an object (as fdi's model files do: "fdi.mlp"), or "" when
/// the file is not such JSON.
FDI_EXPORT std::string JsonFormat(const std::filesystem::path& file);

/// Throws RunError when the file system holding `file` has less than `bytes` free; `what` says
/// what would be written ("3600000 samples of 14 channels").
FDI_EXPORT void CheckFreeSpace(const std::filesystem::path& file, std::uintmax_t bytes,
                               std::string_view what);

}  // namespace fdi
