// Checks an HDF5 object header's chunks against the file before HDF5 reads them.
//
// HDF5 1.10 (Debian 12's) allocates the size that an object header chunk or continuation block
// claims before it reads it: a corrupt root group whose continuation claims 2 GB made H5Fopen
// ask for 2 GB of an 18 kB file (found by fuzzing, docs/reliability.md). A call inside HDF5
// cannot be bounded from outside, so refold walks the header itself by the file format's rules
// (superblock versions 0-3, object header versions 1 and 2) and refuses a chunk that does not
// lie inside the file, is larger than 64 MiB (refold's headers are a few kB), or is reached
// twice.
#pragma once

#include <hdf5.h>

#include <string>

namespace refold::h5 {

// Before H5Fopen: the superblock and the root group's object header of the file at `path`.
// Throws InputError("<path>: …") when either is corrupt as above. A file without an HDF5
// signature passes (H5Fis_hdf5 answers for those).
void CheckRootObjectHeader(const std::string& path);

// Before H5Dopen2 / H5Gopen2: the object header of the object that the hard link `name` of
// `loc` points to. Throws InputError("<what>: …"); a link that is not a hard link passes.
void CheckObjectHeader(hid_t loc, const std::string& name, const std::string& what);

}  // namespace refold::h5
