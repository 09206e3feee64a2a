// Outputs never destroy: the one check every srmpc writer goes through before it creates or
// replaces a path (docs/reliability.md). A command registers the files and folders it reads
// (ProtectInput / ProtectInputTree); CheckOutputTarget then refuses, with srmpc::Error naming
// the path, a target that
//   - exists and is not what the writer expects: a symbolic link (never followed nor
//     replaced), a FIFO, a device, a socket, or a directory where a file is expected (or a file
//     where a directory is expected);
//   - resolves (weakly_canonical, or the same inode) to a registered input, contains one (a
//     folder to be replaced that holds an input), or is an existing file inside a registered
//     input tree.
// AtomicFileWriter and WriteFileAtomically call it for every file; folder writers (narx's
// OutputSet, the run files of a scenario) call it for every entry they replace.
#pragma once

#include <filesystem>
#include <string>

namespace srmpc {

enum class OutputKind {
  kFile,       // a file created or replaced
  kDirectory,  // a folder created or replaced as a whole (with everything in it)
  kFolder,     // an output folder that entries are written into (each entry checked itself)
};

// `label` names the input in messages, e.g. "--train". Registration lasts for the process.
void ProtectInput(const std::filesystem::path& path, const std::string& label);
// A folder whose files are all inputs (e.g. a --dataset folder): no existing file under it may
// be replaced, and the folder itself may not be replaced.
void ProtectInputTree(const std::filesystem::path& dir, const std::string& label);
// Forgets every registered input (tests).
void ClearProtectedInputs();

// Throws srmpc::Error unless writing `target` (as a file, or as a folder whose entries are
// written or replaced) is safe; `label` names the output in messages (e.g. "--out").
void CheckOutputTarget(const std::filesystem::path& target, OutputKind kind = OutputKind::kFile,
                       const std::string& label = "");

// True when `a` and `b` name the same place (same weakly_canonical path, or same inode).
bool SamePath(const std::filesystem::path& a, const std::filesystem::path& b);

}  // namespace srmpc
