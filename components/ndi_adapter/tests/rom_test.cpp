#include <gtest/gtest.h>

#include "lamina/ndi_adapter/protocol.hpp"
#include "lamina/ndi_adapter/rom.hpp"

using namespace lamina::ndi;

TEST(Rom, BuiltinImagesRoundTrip) {
  for (const char* id : {"M_B", "M_R", "M_P"}) {
    const auto image = make_rom_image(builtin_tool(id));
    ASSERT_EQ(image.size(), kRomSize);
    EXPECT_EQ(image[0], 'N');
    const auto d = parse_rom_image(image);
    EXPECT_EQ(d.part_number, id);
    EXPECT_EQ(d.manufacturer, "NDI");
    EXPECT_EQ(d.markers_mm.size(), 4u);
    EXPECT_EQ(d.markers_mm, builtin_tool(id).markers_mm);
  }
  EXPECT_EQ(parse_rom_image(load_rom("builtin:M_P")).main_type, 2);
}

TEST(Rom, ChecksumIsTheByteSumFromOffsetSix) {
  auto image = make_rom_image(builtin_tool("M_R"));
  uint32_t sum = 0;
  for (std::size_t i = 6; i < image.size(); ++i) sum += image[i];
  EXPECT_EQ(image[4] | (image[5] << 8), static_cast<int>(sum & 0xFFFF));
  image[100] ^= 0x01;
  EXPECT_THROW(parse_rom_image(image), NdiError);
}

TEST(Rom, RefusesBadImages) {
  EXPECT_THROW(parse_rom_image(std::vector<uint8_t>(100, 0)), NdiError);
  auto image = make_rom_image(builtin_tool("M_B"));
  image[0] = 'X';
  EXPECT_THROW(parse_rom_image(image), NdiError);
  EXPECT_THROW(builtin_tool("M_Z"), NdiError);
  EXPECT_THROW(load_rom("/nonexistent/tool.rom"), NdiError);
}
