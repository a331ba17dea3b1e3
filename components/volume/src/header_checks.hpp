// The checks Lamina makes on a volume file before ITK reads it (no ITK here): every one of
// them guards a reader that would crash, hang, allocate gigabytes or return zeros for missing
// voxels on a malformed header (each found by a fuzz harness or a malformed-corpus case). The
// fuzz harnesses and tests can link them without ITK (lamina_volume_headers).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "itk_bridge.hpp"
#include "lamina/volume/volume_io_types.hpp"

namespace lamina::volume::detail {

std::string ascii_lower(std::string s);

// All throw VolumeError "'path': what".
// Geometry imaging::Volume would refuse (spacing, origin, direction), before hundreds of MB are
// read.
void check_geometry(const std::string& path, const RawGeometry& g);
// The path names a non-empty regular file.
void require_regular_file(const std::string& path);
// A MetaImage header of short ASCII "Key = value" lines up to ElementDataFile.
void check_metaimage_header_text(const std::string& path);
// A NIfTI-1 or NIfTI-2 header (the first `hdr_bytes` bytes of the file, at least 348).
void check_raw_nifti_header(const std::string& path, const unsigned char* hdr,
                            std::size_t hdr_bytes);
// The data size the header promises (`data_bytes`) against what is on disk (or in the gzip
// stream), for NIfTI, NIfTI .gz, MetaImage .mha and NRRD with attached data.
void check_uncompressed_size(const std::string& path, VolumeFormat format,
                             std::uint64_t data_bytes);

}  // namespace lamina::volume::detail
