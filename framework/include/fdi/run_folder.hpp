#pragma once

#include <filesystem>
#include <string_view>

#include "fdi/export.hpp"

namespace fdi {

/// A run folder written whole or not at all. Files are written into a temporary sibling folder;
/// Commit() renames it to the target. Without Commit (an error, an exception) the temporary
/// folder is removed and the target is untouched. An existing target is refused unless `force`,
/// and then replaced only at Commit.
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
};

}  // namespace fdi
