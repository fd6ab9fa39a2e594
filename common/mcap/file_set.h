#pragma once

// A recording as a set of files: the recorder's first file is the path it was given
// (run.mcap), the next ones carry an index (run-0001.mcap, run-0002.mcap, ...), whether the
// recorder rotated (recorder.max_file_bytes / max_file_seconds) or was restarted (it continues
// the numbering instead of overwriting). Readers take several files or a directory and treat
// them as one run, in this order. An index has 4 to 6 digits (up to 999 999 files): a longer
// number ending a name (a run id) is part of the name.

#include <string>
#include <vector>

namespace stewart::mcap {

// The path of file `index` of the set whose first file is `base` (index 0: base itself).
std::string FileSetPath(const std::string& base, int index);

// The indices of `base`'s set that exist, ascending (0: base itself; i: base's name without
// ".mcap", "-", i in 4 to 6 digits, ".mcap").
std::vector<int> FileSetIndices(const std::string& base);

// The name of the set a file belongs to: "dir/run.mcap" and "dir/run-0012.mcap" -> "run".
std::string FileSetStem(const std::string& path);

// The index the next file of `base`'s set gets: 0 when no file of the set exists, else one past
// the highest index present.
int NextFileIndex(const std::string& base);

// `paths` (files and directories; a directory stands for every .mcap file in it) as one
// ordered set: each set's base file, then its indexed files by index; other names by name.
// Throws std::runtime_error naming a path that does not exist or a directory with no .mcap.
std::vector<std::string> ExpandFileSet(const std::vector<std::string>& paths);

}  // namespace stewart::mcap
