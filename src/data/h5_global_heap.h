// Checks the global heap object behind a variable-length string attribute before HDF5 reads it.
//
// HDF5 1.10 (Debian 12's) loops forever on a global heap collection whose object list does not
// advance (an object of size 0), found by fuzzing `ReadPartInfo` (docs/reliability.md). A call
// inside HDF5 cannot be bounded from outside, so refold walks the collection itself, with the
// library's own rule, and refuses the file before HDF5 sees the heap.
#pragma once

#include <hdf5.h>

#include <string>

namespace refold::h5 {

// Throws InputError("<what>: …") when the global heap object that the scalar variable-length
// string attribute `attr` points to is missing, out of the file, or inside a collection whose
// object list HDF5 could not walk to its end. `loc` is any id in the attribute's file.
void CheckVlenStringHeap(hid_t loc, hid_t attr, const std::string& name, const std::string& what);

}  // namespace refold::h5
