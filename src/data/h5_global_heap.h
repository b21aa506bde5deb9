// Reads a variable-length string attribute from its global heap object without HDF5's heap
// code.
//
// HDF5 1.10 (Debian 12's) loops forever on a global heap collection whose object list does not
// advance (an object of size 0), and its variable-length conversion allocates what a corrupt
// datatype claims before it reads (2.4 GB for an 18 kB file), both found by fuzzing
// `ReadPartInfo` (docs/reliability.md). A call inside HDF5 cannot be bounded from outside, so
// refold walks the collection itself, with the library's own rule, and takes the string from
// the object's bytes: nothing is allocated beyond the collection, itself bounded by the file.
#pragma once

#include <hdf5.h>

#include <string>

namespace refold::h5 {

// The value of the scalar variable-length string attribute `attr` (up to its first NUL, as
// HDF5 reads it). Throws InputError("<what>: …") when its global heap object is missing, out of
// the file, shorter than the string, or inside a collection whose object list HDF5 could not
// walk to its end. `loc` is any id in the attribute's file.
std::string ReadVlenStringFromHeap(hid_t loc, hid_t attr, const std::string& name,
                                   const std::string& what);

}  // namespace refold::h5
