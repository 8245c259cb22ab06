#include "core/output_policy.h"

#include <system_error>

#include "core/atomic_file.h"
#include "core/error.h"

namespace vdtm {
namespace {

namespace fs = std::filesystem;

// `inner` equals `outer` or lies inside it (both resolved).
bool IsSameOrInside(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty() && std::next(o) == outer.end()) break;  // trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

fs::path ResolvedPath(const fs::path& path) {
  std::error_code error;
  fs::path absolute = fs::absolute(path, error);
  if (error) absolute = path;
  fs::path resolved = fs::weakly_canonical(absolute, error);
  if (error) resolved = absolute.lexically_normal();
  return resolved;
}

void OutputPolicy::AddInput(const fs::path& path, const std::string& role) {
  if (path.empty()) return;
  std::error_code error;
  inputs_.push_back(Input{path, ResolvedPath(path), role, fs::is_directory(path, error)});
}

void OutputPolicy::CheckAgainstInputs(const fs::path& output, const std::string& flag) const {
  const fs::path resolved = ResolvedPath(output);
  std::error_code error;
  const std::string via =
      resolved == fs::absolute(output, error) ? "" : " (it resolves to " + resolved.string() + ")";
  for (const Input& input : inputs_) {
    const bool same = resolved == input.resolved || fs::equivalent(output, input.given, error);
    if (same) {
      throw InputError(output.string(), flag + " is the " + input.role + " " + input.given.string() +
                                            via + "; vdtm never writes into its inputs");
    }
    if (input.is_folder && IsSameOrInside(resolved, input.resolved)) {
      throw InputError(output.string(), flag + " lies inside the " + input.role + " " +
                                            input.given.string() + via +
                                            "; vdtm never writes into its inputs");
    }
  }
}

void OutputPolicy::CheckFile(const fs::path& output, const std::string& flag) {
  CheckAgainstInputs(output, flag);
  Remember(output, flag, false);
  CheckReplaceableDestination(output);
}

void OutputPolicy::CheckFolder(const fs::path& folder, const std::string& flag) {
  CheckAgainstInputs(folder, flag);
  std::error_code error;
  const fs::file_status status = fs::status(folder, error);
  if (fs::exists(status) && !fs::is_directory(status)) {
    throw InputError(folder.string(), flag + " names something that is not a folder");
  }
  Remember(folder, flag, true);
}

void OutputPolicy::Remember(const fs::path& output, const std::string& flag, bool is_folder) {
  const fs::path resolved = ResolvedPath(output);
  for (const Output& earlier : outputs_) {
    if (earlier.resolved == resolved) {
      throw InputError(output.string(), flag + " names the same file as " + earlier.flag);
    }
    if (!is_folder && earlier.is_folder && IsSameOrInside(resolved, earlier.resolved)) {
      throw InputError(output.string(), flag + " lies inside the " + earlier.flag + " folder " +
                                            earlier.given.string() + ", whose files the command writes");
    }
  }
  outputs_.push_back(Output{output, resolved, flag, is_folder});
}

}  // namespace vdtm
