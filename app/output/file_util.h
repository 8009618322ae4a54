// Files that a crash never leaves half-written, and process statistics.
#pragma once

#include <cstddef>
#include <functional>
#include <iosfwd>
#include <string>

namespace swirl {

// Writes `bytes` to `path + ".tmp"`, flushes, closes and renames it to `path`. On any failure (disk full,
// permissions, a file-size limit) the temporary is removed and std::runtime_error names the path and
// the system's reason.
void writeFileAtomically(const std::string& path, const std::string& bytes);

// The same for a file written as a stream: `write` writes it to the stream, and the bytes go to the temporary
// through a buffer of its own, so a large file (a spray frame's 22 MB of VDB) is never held in memory whole. If
// `write` throws, the temporary is removed and the exception passes on.
void writeFileAtomically(const std::string& path, const std::function<void(std::ostream&)>& write);

// Per-frame file names: stem.NNNN.extension (1-based frame, 4 digits: Houdini $F4, Blender sequences).
std::string frameFileName(const std::string& stem, int frame, const std::string& extension);

// Creates `dir` (and parents) and checks that files can be created in it.
void ensureWritableDirectory(const std::string& dir);

// Peak resident memory of this process (VmHWM), bytes; 0 where unknown.
std::size_t peakMemoryBytes();
// Bytes of the process resident now (VmRSS of /proc/self/status); 0 where that is not available.
std::size_t residentMemoryBytes();

}  // namespace swirl
