// The roi component: the surgeon's bounding box in, the bone surface inside it out (METHOD §2,
// Algorithm 1; the algorithm is lamina/roi/roi.hpp, this is only its DDS glue). A box that
// arrives before the volume is kept and processed once the volume is complete; every new box
// revision (and every new volume) recomputes; a bad box or a box outside the volume is logged
// as an error and published nowhere.
//
// Ports (v = `volume_topic_prefix`, default "lamina/volume"; p = `topic_prefix`, default
// "lamina/roi"):
//   in   v/info             lamina::VolumeInfo    latched  once per volume
//   in   v/chunks           lamina::VolumeChunk   bulk     once per volume (assembled,
//                                                          checksum-verified)
//   in   p/box              lamina::BoundingBox   command  per box edit
//   out  p/mesh             lamina::SurfaceMesh   latched  per box edit (frame I, LPS mm)
//   out  p/filtered/info    lamina::VolumeInfo    latched  per box edit (the median-filtered ROI)
//   out  p/filtered/chunks  lamina::VolumeChunk   bulk     per box edit; writer history keeps
//                                                          the last `filtered_history_chunks`
// The filtered ROI's volume_id is "<box_id>@<revision>" (the box id cut to fit 64 characters;
// the sampler matches it to the box edit), its source_uri the source volume's id, modality "roi".
// Both filtered outputs are written only with publish_filtered (they are always declared).
//
// Parameters (table with ranges: README.md):
//   topic_prefix, volume_topic_prefix   see above
//   window_level, window_width          reconstruction window (default 690 / 900)
//   isoline                             on the window's 0..255 gray scale (default 170)
//   fill                                "in_box_min" (default) or an intensity, e.g. -1000
//   median_threads                      0 = all cores (default)
//   publish_filtered                    default true
//   chunk_mib                           filtered ROI chunk size (default 2)
//   filtered_history_chunks             default 64 (128 MiB at 2 MiB chunks)
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::roi {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::roi
