// Volumes over DDS: a Volume becomes one VolumeInfo (latched) plus chunks of voxel bytes
// (bulk), and any number of receivers, joining at any time, rebuild the identical volume and
// verify it against the checksum in the info. This is glue (it knows the IDL types) shared by
// every imaging component's glue; the Volume itself stays free of DDS.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "lamina/imaging/volume.hpp"
#include "volume.h"

namespace lamina::imaging {

constexpr std::uint32_t kDefaultChunkBytes =
    2u << 20;  // 2 MiB: fits the 32 MiB SHM segment many times

struct VolumeDescription {
  std::string volume_id;
  std::string source_uri;
  std::string modality = "CT";
  std::uint32_t chunk_bytes = kDefaultChunkBytes;
};

// Metadata of `volume` as it travels; computes the checksum (one pass over the voxels).
lamina::VolumeInfo make_volume_info(const Volume& volume, const VolumeDescription& description);
// Chunk `index` of the voxel bytes (index < info.chunk_count()), written into `chunk` so that a
// caller can reuse one sample's buffer for all chunks.
void fill_volume_chunk(const Volume& volume, const lamina::VolumeInfo& info, std::uint32_t index,
                       lamina::VolumeChunk& chunk);

// Rebuilds a volume from its info and chunks, in any order, with duplicates ignored. Chunks
// of another volume id, or arriving before their info, are kept until the info says whether
// they belong. Every inconsistency is an error with a reason, never a silently wrong volume.
class VolumeAssembler {
 public:
  enum class State { WaitingForInfo, Receiving, Complete, Failed };

  // Starts (or restarts, for a new volume id) assembly. False, with error(), for bad info.
  bool on_info(const lamina::VolumeInfo& info);
  // False, with error(), for a chunk that contradicts the info.
  bool on_chunk(const lamina::VolumeChunk& chunk);

  State state() const { return state_; }
  const std::string& error() const { return error_; }
  std::uint32_t chunks_received() const { return received_count_; }
  std::uint32_t chunks_expected() const { return info_ ? info_->chunk_count() : 0; }
  const std::optional<lamina::VolumeInfo>& info() const { return info_; }
  // The verified volume once Complete; moves it out (the assembler then waits for new info).
  std::optional<Volume> take_volume();

 private:
  bool fail(const std::string& why);
  bool accept(const lamina::VolumeChunk& chunk);
  void finish();

  State state_ = State::WaitingForInfo;
  std::string error_;
  std::optional<lamina::VolumeInfo> info_;
  VoxelBuffer voxels_;
  std::vector<bool> have_;
  std::uint32_t received_count_ = 0;
  std::map<std::string, std::vector<lamina::VolumeChunk>>
      early_;  // by volume id, before their info
  std::optional<Volume> volume_;
};

// Geometry of an info as Eigen types (validated by the Volume constructor).
Volume empty_volume_like(const lamina::VolumeInfo& info);

}  // namespace lamina::imaging
