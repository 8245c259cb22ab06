// vdtm never writes into its inputs. An OutputPolicy knows a command's inputs (photos, masks,
// model, mesh, views, camera path) and refuses, before any work is done, an output that is one of
// them or lies inside one of their folders. Paths are compared after resolving them: absolute,
// symbolic links followed, "." and ".." removed (std::filesystem::weakly_canonical), and an
// existing output that is a hard link to an input counts as that input.
// Writing itself (atomic, checked, regular files only) is core/atomic_file.h.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace vdtm {

// Absolute, symbolic links followed where the path exists, "." and ".." removed.
std::filesystem::path ResolvedPath(const std::filesystem::path& path);

class OutputPolicy {
 public:
  // `role` names the input in messages ("photos folder", "mesh file"). Empty paths are ignored.
  // A folder protects everything inside it; a file protects itself.
  void AddInput(const std::filesystem::path& path, const std::string& role);

  // Throws InputError naming `output` (as given) when it is an input, lies inside an input
  // folder, is an output checked before under another flag, or lies inside an output folder
  // checked before (refine -o DIR --json DIR/images.txt); the message names `flag` and the other
  // path. Also checks that the output could replace what is there (core/atomic_file.h: a
  // regular file or nothing, in an existing folder).
  void CheckFile(const std::filesystem::path& output, const std::string& flag);
  // The same for a folder that receives outputs (it need not exist yet): refused when it is or
  // lies inside an input folder, or is an input file.
  void CheckFolder(const std::filesystem::path& folder, const std::string& flag);

 private:
  struct Input {
    std::filesystem::path given;
    std::filesystem::path resolved;
    std::string role;
    bool is_folder = false;
  };
  struct Output {
    std::filesystem::path given;
    std::filesystem::path resolved;
    std::string flag;
    bool is_folder = false;
  };
  void CheckAgainstInputs(const std::filesystem::path& output, const std::string& flag) const;
  // Refuses a second output on the same path, or a file inside an earlier output folder (whose
  // command writes files of its own there), then records this one.
  void Remember(const std::filesystem::path& output, const std::string& flag, bool is_folder);

  std::vector<Input> inputs_;
  std::vector<Output> outputs_;
};

}  // namespace vdtm
