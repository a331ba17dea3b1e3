// The volume component: loads the patient's volume (or the embedded phantom) once, in
// physical coordinates, and serves it to every imaging component over DDS so that a process
// joining late, on this machine or another, rebuilds the identical volume (checksum-verified)
// without a shared file system.
//
// Ports (prefix = `topic_prefix`, default "lamina/volume"):
//   out <prefix>/info    lamina::VolumeInfo   latched  once per volume
//   out <prefix>/chunks  lamina::VolumeChunk  bulk     once per volume, `chunk_mib` MiB each
//
// Parameters (defaults, ranges: README.md):
//   topic_prefix  topic prefix                          (default lamina/volume)
//   source        phantom | file | synthetic            (default phantom)
//   path          file or DICOM folder                  (required with source: file)
//   series_uid    DICOM series to pick in a folder with several (source: file)
//   phantom_spacing_mm, phantom_noise_hu, phantom_seed  (source: phantom)
//   synthetic_dims [nx, ny, nz]                          (source: synthetic, for benchmarks)
//   volume_id     default "<modality>-<first 8 hex digits of the checksum>", modality phantom,
//                 CT or synthetic
//   chunk_mib     chunk size in MiB (default 2)
//   wait_for_readers  publish only once this many chunk readers matched (default 0: at once;
//                     the bulk profile is transient local, so late joiners are served anyway)
//   timing_out    JSON file with CLOCK_MONOTONIC times of the first and last chunk write
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::volume {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::volume
