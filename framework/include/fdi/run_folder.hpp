#pragma once

#include <filesystem>
#include <memory>
#include <string_view>

#include "fdi/export.hpp"
#include "fdi/io.hpp"

namespace fdi {

/// A run folder written whole or not at all. Files are written into a temporary sibling folder;
/// Commit() renames it to the target. Without Commit (an error, an exception) the temporary
/// folder is removed and the target is untouched; an interrupted process removes it too
/// (Temporary). An existing target is refused unless `force`, and then replaced only at Commit
/// and only if fdi wrote it: every run folder holds the file kFolderMarker. Leftovers of fdi
/// processes that were killed beside the target are removed first (RemoveLeftovers).
class FDI_EXPORT RunFolder {
 public:
  RunFolder(std::filesystem::path target, bool force);
  ~RunFolder();
  RunFolder(const RunFolder&) = delete;
  RunFolder& operator=(const RunFolder&) = delete;

  /// Where to write file `name` now (inside the temporary folder).
  std::filesystem::path File(std::string_view name) const;
  const std::filesystem::path& target() const { return target_; }
  void Commit();

 private:
  std::filesystem::path target_;
  std::filesystem::path staging_;
  bool force_;
  bool committed_ = false;
  std::unique_ptr<Temporary> registered_;  // the staging folder, until it is renamed
};

}  // namespace fdi
