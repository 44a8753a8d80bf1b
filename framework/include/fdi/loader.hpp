#pragma once

#include <filesystem>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "fdi/export.hpp"
#include "fdi/params.hpp"
#include "fdi/plugin_abi.hpp"
#include "fdi/stage.hpp"

namespace fdi {

/// Deleter of every plugin-made object: it holds the library, so the library stays mapped until
/// the last instance made from it is destroyed. The object is deleted first (its destructor is
/// plugin code), then the deleter lets go of the library at once, so an emptied `Instance`
/// (after reset()) keeps nothing loaded.
struct StageDeleter {
  mutable std::shared_ptr<const void> library;
  void operator()(Stage* stage) const noexcept {
    delete stage;
    library.reset();
  }
};

template <class T>
using Instance = std::unique_ptr<T, StageDeleter>;

/// A plugin library opened and checked: its info record, its declared parameters, its factory.
class FDI_EXPORT Plugin {
 public:
  Plugin(std::shared_ptr<const void> library, const PluginInfo& info, PluginCreateFunction* create,
         std::filesystem::path file);
  ~Plugin();
  Plugin(const Plugin&) = delete;
  Plugin& operator=(const Plugin&) = delete;

  const std::string& name() const { return name_; }
  Role role() const { return role_; }
  const std::string& version() const { return version_; }
  const std::string& description() const { return description_; }
  /// The library file, or "(built in)" for plugins compiled into the executable.
  const std::filesystem::path& file() const { return file_; }
  const ParamSchema& schema() const { return schema_; }

  /// Creates an instance; an exception from the plugin's constructor becomes a ConfigError that
  /// names the section and plugin.
  Instance<Stage> Create(const Params& params) const;

 private:
  std::shared_ptr<const void> library_;
  PluginCreateFunction* create_;
  std::string name_;
  Role role_;
  std::string version_;
  std::string description_;
  std::filesystem::path file_;
  ParamSchema schema_;
};

/// Finds plugin libraries `libfdi_<name>.so` on the search path, checks their info record before
/// anything else (ABI version, build fingerprint, role) and opens them. The search path is, in
/// order: the `--plugin-path` entries, `FDI_PLUGIN_PATH`, the install dir, the build tree. A config
/// names plugins, never files, so only this path decides what code may be loaded; a library or
/// folder writable by others is refused, and so is a library whose ELF headers do not fit its
/// file (a truncated copy would be mapped past its end and kill the process).
class FDI_EXPORT PluginLoader {
 public:
  struct SearchDir {
    std::filesystem::path dir;
    std::string origin;  // "--plugin-path", "FDI_PLUGIN_PATH", "install dir", "build tree"
  };

  /// `plugin_path`: entries from the command line, each may hold several folders separated by ':'.
  explicit PluginLoader(const std::vector<std::string>& plugin_path = {},
                        bool use_environment = true);
  /// A loader over the plugins compiled into this executable (FDI_STATIC_PLUGIN), no files.
  static PluginLoader BuiltIn();

  const std::vector<SearchDir>& search_path() const { return search_path_; }

  /// Opens plugin `name`; when `expected` is given, refuses a plugin of another role. `context`
  /// names who asked (a config section) for the messages.
  std::shared_ptr<const Plugin> Open(std::string_view name, const Role* expected = nullptr,
                                     std::string_view context = "") const;

  struct Listing {
    std::string name;
    std::filesystem::path file;            // the library found, opened or not
    std::shared_ptr<const Plugin> plugin;  // null when it could not be opened
    std::string problem;                   // why not
  };
  /// Every plugin on the search path (the first of each name wins), opened to read its info. A
  /// library that cannot be opened (damaged, unreadable, not a plugin, built for another fdi)
  /// is listed with its problem; it never stops the listing of the others.
  std::vector<Listing> List() const;

 private:
  struct BuiltInTag {};
  explicit PluginLoader(BuiltInTag);
  /// The first library of plugin `name` on the search path, or an empty path.
  std::filesystem::path Find(std::string_view name) const;
  /// Opens the library file once and checks it (ownership, ELF headers against the file's size)
  /// before it is mapped; the dynamic loader then maps the file checked, by its descriptor.
  std::shared_ptr<const Plugin> OpenFile(const std::filesystem::path& file,
                                         std::string_view name) const;
  std::string Searched() const;

  std::vector<SearchDir> search_path_;
  bool built_in_ = false;
  mutable std::mutex mutex_;
  mutable std::map<std::string, std::weak_ptr<const Plugin>, std::less<>> cache_;
};

}  // namespace fdi
