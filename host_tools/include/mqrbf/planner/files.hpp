#pragma once
// Reading input files and writing output files, the same way for every command.
//
// Input: every file the tool reads (task, PLAN.json, blob, front CSV) is read whole but
// never more than kMaxInputBytes, so that /dev/zero, a huge file or a FIFO that never
// ends cannot exhaust memory; a directory, a block device or a socket is refused by
// name, and a read error (/proc/self/mem gives EIO) is an error, not an empty file.
// FIFOs and character devices are read (bounded): `mqrbf plan <(generate-task)`.
//
// Output: a file is written whole or not at all: a temporary file beside the target
// (in the target's own directory, so rename cannot cross file systems), fsync, rename.
//  - a symlink is followed, and its target replaced (the link stays a link);
//  - an existing file keeps its permission bits;
//  - a character device or FIFO (/dev/stdout, /dev/null, a pipe) is written directly,
//    without temporary or rename: there is nothing to replace;
//  - a directory, block device or socket is refused, untouched;
//  - on every error the temporary file is removed and the target is left as it was.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "mqrbf/planner/result.hpp"

namespace mqrbf::planner {

// Far above any task, plan, blob or front the tool writes (a plan of 32 joints and 256
// knots is about 0.5 MiB of JSON), far below what would strain memory once parsed.
inline constexpr std::size_t kMaxInputBytes = std::size_t{1} << 20;

// The file's bytes, or "PATH: ..." naming what is wrong (messages quote the path as
// escape::for_message does when it holds anything unprintable).
Result<std::string> read_input_file(const std::filesystem::path& path, std::size_t max_bytes = kMaxInputBytes);

// The same bytes in storage from operator new, aligned as parse_blob requires.
Result<std::vector<std::byte>> read_input_bytes(const std::filesystem::path& path,
                                                std::size_t max_bytes = kMaxInputBytes);

// Writes the contents as described above; Error "PATH: cannot write ... (reason)".
Result<bool> write_file_atomically(const std::filesystem::path& path, std::string_view contents);

// Whether write_file_atomically could write there now (the directory exists and is
// writable, the path is no directory...), with its error: checked before the work whose
// result is to be written, so a typo in -o costs no optimisation.
Result<bool> check_output_path(const std::filesystem::path& path);

// A path as messages show it: as is when printable, else escape::for_message.
std::string path_for_message(const std::filesystem::path& path);

}  // namespace mqrbf::planner
