// File-system helpers shared by the dataset readers.
#pragma once

#include <string>
#include <vector>

namespace civnav::datasets {

/// Natural order of names: runs of digits compare by value ("img2" < "img10"), the rest byte-wise;
/// names equal by that rule fall back to plain byte order, so the order is total.
bool NaturalLess(const std::string& a, const std::string& b);

/// The regular files of `folder` whose extension (lower-cased, with the dot) is one of `extensions`
/// (all files when empty), in natural order of their names. Throws std::runtime_error naming the
/// folder when it cannot be read.
std::vector<std::string> ListFilesNaturally(const std::string& folder,
                                            const std::vector<std::string>& extensions);

}  // namespace civnav::datasets
