#include "lamina/imaging_dds/volume_transport.hpp"

#include <algorithm>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

using lamina::imaging::Volume;
using lamina::imaging::VolumeAssembler;

namespace {
Volume oblique_volume() {
  Volume::Dims dims{37, 23, 11};
  Eigen::Matrix3d direction =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  lamina::imaging::VoxelBuffer voxels(37 * 23 * 11);
  for (size_t i = 0; i < voxels.size(); ++i)
    voxels[i] = static_cast<std::int16_t>((i * 7919) % 4000 - 1000);
  return Volume(dims, Eigen::Vector3d(0.3, 0.45, 1.2), Eigen::Vector3d(-12.5, 40.0, 7.25),
                direction, voxels);
}

std::vector<lamina::VolumeChunk> chunks_of(const Volume& v, const lamina::VolumeInfo& info) {
  std::vector<lamina::VolumeChunk> out(info.chunk_count());
  for (std::uint32_t i = 0; i < info.chunk_count(); ++i)
    lamina::imaging::fill_volume_chunk(v, info, i, out[i]);
  return out;
}

lamina::imaging::VolumeDescription small_chunks() {
  lamina::imaging::VolumeDescription d;
  d.volume_id = "vol-1";
  d.chunk_bytes = 1000;  // many chunks, the last one short
  return d;
}
}  // namespace

TEST(VolumeTransport, InfoCarriesGeometryAndChunking) {
  const auto v = oblique_volume();
  const auto info = lamina::imaging::make_volume_info(v, small_chunks());
  EXPECT_EQ(info.dims()[0], 37u);
  EXPECT_DOUBLE_EQ(info.spacing_mm()[1], 0.45);
  EXPECT_DOUBLE_EQ(info.origin_mm()[2], 7.25);
  EXPECT_DOUBLE_EQ(info.direction()[3 * 1 + 2], v.direction()(1, 2));
  EXPECT_EQ(info.total_bytes(), 37u * 23 * 11 * 2);
  EXPECT_EQ(info.chunk_count(), (info.total_bytes() + 999) / 1000);
  EXPECT_EQ(info.checksum().to_string(), v.checksum());
}

TEST(VolumeTransport, ShuffledDuplicatedChunksRebuildTheIdenticalVolume) {
  const auto v = oblique_volume();
  const auto info = lamina::imaging::make_volume_info(v, small_chunks());
  auto chunks = chunks_of(v, info);
  chunks.push_back(chunks[3]);
  std::mt19937 rng(42);
  std::shuffle(chunks.begin(), chunks.end(), rng);
  VolumeAssembler a;
  // Half the chunks arrive before the info (different writers, no ordering between them).
  const size_t half = chunks.size() / 2;
  for (size_t i = 0; i < half; ++i) ASSERT_TRUE(a.on_chunk(chunks[i]));
  EXPECT_EQ(a.state(), VolumeAssembler::State::WaitingForInfo);
  ASSERT_TRUE(a.on_info(info)) << a.error();
  for (size_t i = half; i < chunks.size(); ++i) ASSERT_TRUE(a.on_chunk(chunks[i])) << a.error();
  ASSERT_EQ(a.state(), VolumeAssembler::State::Complete) << a.error();
  auto out = a.take_volume();
  ASSERT_TRUE(out.has_value());
  EXPECT_EQ(out->voxels(), v.voxels());
  EXPECT_EQ(out->dims(), v.dims());
  EXPECT_TRUE(out->direction().isApprox(v.direction(), 0));
  EXPECT_EQ(out->origin_mm(), v.origin_mm());
  EXPECT_EQ(out->checksum(), v.checksum());
}

TEST(VolumeTransport, CorruptedByteIsCaughtByTheChecksum) {
  const auto v = oblique_volume();
  const auto info = lamina::imaging::make_volume_info(v, small_chunks());
  auto chunks = chunks_of(v, info);
  chunks[5].data()[17] ^= 0x01;
  VolumeAssembler a;
  ASSERT_TRUE(a.on_info(info));
  bool ok = true;
  for (const auto& c : chunks) ok = a.on_chunk(c) && ok;
  EXPECT_FALSE(ok);
  EXPECT_EQ(a.state(), VolumeAssembler::State::Failed);
  EXPECT_NE(a.error().find("checksum"), std::string::npos) << a.error();
  EXPECT_FALSE(a.take_volume().has_value());
}

TEST(VolumeTransport, InconsistentChunksAndInfoAreErrors) {
  const auto v = oblique_volume();
  auto info = lamina::imaging::make_volume_info(v, small_chunks());
  auto chunks = chunks_of(v, info);
  {
    VolumeAssembler a;
    ASSERT_TRUE(a.on_info(info));
    auto bad = chunks[2];
    bad.data().pop_back();
    EXPECT_FALSE(a.on_chunk(bad));
    EXPECT_NE(a.error().find("chunk 2"), std::string::npos) << a.error();
  }
  {
    VolumeAssembler a;
    auto bad_info = info;
    bad_info.total_bytes(bad_info.total_bytes() + 2);
    EXPECT_FALSE(a.on_info(bad_info));
    EXPECT_NE(a.error().find("does not match dims"), std::string::npos) << a.error();
  }
  {
    VolumeAssembler a;
    auto bad_info = info;
    bad_info.spacing_mm()[0] = 0.0;
    EXPECT_FALSE(a.on_info(bad_info));
  }
}

TEST(VolumeTransport, ANewVolumeIdRestartsAssembly) {
  const auto v = oblique_volume();
  auto d = small_chunks();
  const auto first = lamina::imaging::make_volume_info(v, d);
  d.volume_id = "vol-2";
  const auto second = lamina::imaging::make_volume_info(v, d);
  VolumeAssembler a;
  ASSERT_TRUE(a.on_info(first));
  auto chunks = chunks_of(v, first);
  a.on_chunk(chunks[0]);
  ASSERT_TRUE(a.on_info(second));
  EXPECT_EQ(a.chunks_received(), 0u);
  for (auto c : chunks_of(v, second)) ASSERT_TRUE(a.on_chunk(c));
  EXPECT_EQ(a.state(), VolumeAssembler::State::Complete);
  EXPECT_EQ(a.info()->volume_id().to_string(), "vol-2");
}
