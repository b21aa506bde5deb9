#pragma once
// `refold dataset check`: every part of a dataset read back and verified against meta.json
// (docs/data-format.md).

#include <string>
#include <vector>

namespace refold::data {

/// The problems of dataset `dir`, each naming its part or sequence (empty: the dataset is
/// sound): splits that overlap, leave out or name unknown sequences; missing, unreadable,
/// misnumbered or differently configured parts; sequences that fail ValidateSequence; stats
/// that disagree with what the parts hold; stray part files; an incomplete meta.json whose
/// parts are all present. InputError when meta.json itself cannot be read.
std::vector<std::string> CheckDataset(const std::string& dir);

}  // namespace refold::data
