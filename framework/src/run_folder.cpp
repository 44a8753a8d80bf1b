#include "fdi/run_folder.hpp"

#include <system_error>

#include "fdi/error.hpp"
#include "fdi/io.hpp"

namespace fdi {

namespace fs = std::filesystem;

namespace {
constexpr const char* kNotOurs = "a folder fdi wrote (it has no .fdi-folder file)";

// `runs/x/` names the folder `runs/x`.
fs::path FolderName(fs::path target) {
  target = target.lexically_normal();
  if (!target.has_filename() && target.has_parent_path()) target = target.parent_path();
  return target;
}
}  // namespace

RunFolder::RunFolder(fs::path target, bool force)
    : target_(FolderName(std::move(target))), staging_(Sibling(target_, "partial")), force_(force) {
  std::error_code ec;
  if (fs::exists(target_, ec) && !fs::is_directory(target_, ec)) {
    throw ConfigError("'" + target_.string() + "' exists and is not a folder; it is not replaced.");
  }
  CheckReplace("The run folder", target_, force_, IsFdiFolder(target_), kNotOurs);
  const fs::path parent = target_.has_parent_path() ? target_.parent_path() : fs::path(".");
  fs::create_directories(parent, ec);
  RemoveLeftovers(parent);
  registered_ = std::make_unique<Temporary>(staging_);
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec)) {
    throw RunError("Cannot create the run folder '" + staging_.string() + "': " + ec.message() +
                   ".");
  }
  WriteFileAtomically(staging_ / kFolderMarker, "This folder was written by fdi " FDI_VERSION
                                                "; fdi run --force may replace it.\n");
}

RunFolder::~RunFolder() {
  if (!committed_) {
    std::error_code ec;
    fs::remove_all(staging_, ec);
  }
}

fs::path RunFolder::File(std::string_view name) const {
  return staging_ / name;
}

void RunFolder::Commit() {
  FDI_DEMAND(!committed_, "a run folder is committed once");
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_, ec)) {
    if (!force_) {
      committed_ = true;  // keep the staging folder: it holds the results
      throw RunError("The run folder '" + target_.string() +
                     "' appeared while the run went on; the results stay in '" + staging_.string() +
                     "'.");
    }
    if (!IsFdiFolder(target_)) {
      committed_ = true;  // keep the staging folder: it holds the results
      throw RunError("The folder '" + target_.string() +
                     "' appeared while the run went on and is not " + kNotOurs +
                     "; the results stay in '" + staging_.string() + "'.");
    }
    // Not a Temporary: stopped between the two renames, the old folder stays (the next command
    // that writes here removes it) rather than going with the new one.
    old = Sibling(target_, "old");
    fs::remove_all(old, ec);
    fs::rename(target_, old, ec);
    if (ec) {
      throw RunError("Cannot move the old run folder '" + target_.string() +
                     "' aside: " + ec.message() + ".");
    }
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_, ec);
    throw RunError("Cannot rename '" + staging_.string() + "' to '" + target_.string() +
                   "': " + ec.message() + ".");
  }
  committed_ = true;
  registered_.reset();
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace fdi
