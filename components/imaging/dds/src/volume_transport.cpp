#include "lamina/imaging_dds/volume_transport.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::imaging {

namespace {
constexpr std::size_t kMaxEarlyChunks = 4096;  // bounded memory for chunks without info
}

lamina::VolumeInfo make_volume_info(const Volume& volume, const VolumeDescription& d) {
  if (d.chunk_bytes == 0 || d.chunk_bytes % sizeof(std::int16_t) != 0) {
    throw core::InvalidArgument("chunk size must be a positive even number of bytes, got " +
                                std::to_string(d.chunk_bytes));
  }
  lamina::VolumeInfo info;
  info.volume_id(d.volume_id);
  for (int a = 0; a < 3; ++a) {
    info.dims()[a] = volume.dims()[a];
    info.spacing_mm()[a] = volume.spacing_mm()[a];
    info.origin_mm()[a] = volume.origin_mm()[a];
  }
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) info.direction()[3 * r + c] = volume.direction()(r, c);
  }
  info.pixel_type(lamina::PIXEL_INT16);
  const auto range = volume.intensity_range();
  info.intensity_min(range.min);
  info.intensity_max(range.max);
  const std::uint64_t total =
      static_cast<std::uint64_t>(volume.voxel_count()) * sizeof(std::int16_t);
  info.total_bytes(total);
  info.chunk_bytes(d.chunk_bytes);
  info.chunk_count(static_cast<std::uint32_t>((total + d.chunk_bytes - 1) / d.chunk_bytes));
  info.checksum(volume.checksum());
  info.source_uri(d.source_uri.size() > 256 ? d.source_uri.substr(d.source_uri.size() - 256)
                                            : d.source_uri);
  info.modality(d.modality);
  info.header().frame_id("I");
  return info;
}

void fill_volume_chunk(const Volume& volume, const lamina::VolumeInfo& info, std::uint32_t index,
                       lamina::VolumeChunk& chunk) {
  if (index >= info.chunk_count())
    throw std::out_of_range("chunk index " + std::to_string(index) + " of " +
                            std::to_string(info.chunk_count()));
  const std::uint64_t offset = static_cast<std::uint64_t>(index) * info.chunk_bytes();
  const std::uint64_t size =
      std::min<std::uint64_t>(info.chunk_bytes(), info.total_bytes() - offset);
  chunk.volume_id(info.volume_id());
  chunk.index(index);
  chunk.count(info.chunk_count());
  chunk.offset_bytes(offset);
  chunk.data().resize(size);
  std::memcpy(chunk.data().data(), reinterpret_cast<const unsigned char*>(volume.data()) + offset,
              size);
}

Volume empty_volume_like(const lamina::VolumeInfo& info) {
  Volume::Dims dims{info.dims()[0], info.dims()[1], info.dims()[2]};
  Eigen::Vector3d spacing(info.spacing_mm()[0], info.spacing_mm()[1], info.spacing_mm()[2]);
  Eigen::Vector3d origin(info.origin_mm()[0], info.origin_mm()[1], info.origin_mm()[2]);
  Eigen::Matrix3d direction;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) direction(r, c) = info.direction()[3 * r + c];
  }
  return Volume(dims, spacing, origin, direction, std::int16_t{0});
}

bool VolumeAssembler::fail(const std::string& why) {
  error_ = why;
  state_ = State::Failed;
  voxels_.clear();
  have_.clear();
  return false;
}

bool VolumeAssembler::on_info(const lamina::VolumeInfo& info) {
  if (info_ && info_->volume_id() == info.volume_id() && info_->checksum() == info.checksum() &&
      state_ != State::Failed) {
    return true;  // the same volume announced again (a second latched reader, a republish)
  }
  error_.clear();
  volume_.reset();
  const std::string id = info.volume_id().to_string();
  if (info.pixel_type() != lamina::PIXEL_INT16)
    return fail("volume '" + id + "': only int16 voxels are supported");
  const std::uint64_t voxels =
      static_cast<std::uint64_t>(info.dims()[0]) * info.dims()[1] * info.dims()[2];
  if (voxels == 0) return fail("volume '" + id + "': zero dimensions");
  if (info.total_bytes() != voxels * sizeof(std::int16_t)) {
    std::ostringstream os;
    os << "volume '" << id << "': total_bytes " << info.total_bytes() << " does not match dims ("
       << voxels * sizeof(std::int16_t) << " expected)";
    return fail(os.str());
  }
  if (info.chunk_bytes() == 0 ||
      info.chunk_count() != (info.total_bytes() + info.chunk_bytes() - 1) / info.chunk_bytes()) {
    return fail("volume '" + id + "': chunk_count and chunk_bytes do not cover total_bytes");
  }
  for (int a = 0; a < 3; ++a) {
    if (!(info.spacing_mm()[a] > 0.0) || !std::isfinite(info.spacing_mm()[a]) ||
        !std::isfinite(info.origin_mm()[a])) {
      return fail("volume '" + id + "': spacing must be positive and origin finite");
    }
  }
  // Direction orthonormality is checked by the Volume constructor once the voxels are in.
  info_ = info;
  voxels_ = allocate_voxels(voxels);
  have_.assign(info.chunk_count(), false);
  received_count_ = 0;
  state_ = State::Receiving;
  auto early = early_.find(id);
  if (early != early_.end()) {
    auto pending = std::move(early->second);
    early_.erase(early);
    for (const auto& c : pending) {
      if (!accept(c)) return false;
    }
  }
  early_.clear();  // chunks of any other volume are stale now
  if (state_ == State::Receiving && received_count_ == info_->chunk_count()) finish();
  return state_ != State::Failed;
}

bool VolumeAssembler::on_chunk(const lamina::VolumeChunk& chunk) {
  const std::string id = chunk.volume_id().to_string();
  if (!info_ || info_->volume_id() != chunk.volume_id() || state_ == State::Failed) {
    auto& list = early_[id];
    if (list.size() < kMaxEarlyChunks) list.push_back(chunk);
    return true;
  }
  if (state_ == State::Complete) return true;  // a duplicate after completion
  if (!accept(chunk)) return false;
  if (received_count_ == info_->chunk_count()) finish();
  return state_ != State::Failed;
}

bool VolumeAssembler::accept(const lamina::VolumeChunk& c) {
  const auto& info = *info_;
  const std::string id = info.volume_id().to_string();
  if (c.count() != info.chunk_count() || c.index() >= info.chunk_count()) {
    return fail("volume '" + id + "': chunk " + std::to_string(c.index()) + "/" +
                std::to_string(c.count()) + " does not match the announced " +
                std::to_string(info.chunk_count()) + " chunks");
  }
  const std::uint64_t offset = static_cast<std::uint64_t>(c.index()) * info.chunk_bytes();
  const std::uint64_t size =
      std::min<std::uint64_t>(info.chunk_bytes(), info.total_bytes() - offset);
  if (c.offset_bytes() != offset || c.data().size() != size) {
    return fail("volume '" + id + "': chunk " + std::to_string(c.index()) + " has offset " +
                std::to_string(c.offset_bytes()) + " and " + std::to_string(c.data().size()) +
                " bytes, expected " + std::to_string(offset) + " and " + std::to_string(size));
  }
  if (have_[c.index()]) return true;
  std::memcpy(reinterpret_cast<unsigned char*>(voxels_.data()) + offset, c.data().data(), size);
  have_[c.index()] = true;
  ++received_count_;
  return true;
}

void VolumeAssembler::finish() {
  const auto& info = *info_;
  Volume::Dims dims{info.dims()[0], info.dims()[1], info.dims()[2]};
  Eigen::Vector3d spacing(info.spacing_mm()[0], info.spacing_mm()[1], info.spacing_mm()[2]);
  Eigen::Vector3d origin(info.origin_mm()[0], info.origin_mm()[1], info.origin_mm()[2]);
  Eigen::Matrix3d direction;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) direction(r, c) = info.direction()[3 * r + c];
  }
  try {
    Volume v(dims, spacing, origin, direction, std::move(voxels_));
    const std::string sum = v.checksum();
    if (sum != info.checksum().to_string()) {
      fail("volume '" + info.volume_id().to_string() + "': checksum " + sum +
           " does not match the announced " + info.checksum().to_string());
      return;
    }
    volume_ = std::move(v);
    have_.clear();
    state_ = State::Complete;
  } catch (const std::exception& e) {
    fail("volume '" + info.volume_id().to_string() + "': " + e.what());
  }
}

std::optional<Volume> VolumeAssembler::take_volume() {
  if (state_ != State::Complete) return std::nullopt;
  auto out = std::move(volume_);
  volume_.reset();
  return out;
}

}  // namespace lamina::imaging
