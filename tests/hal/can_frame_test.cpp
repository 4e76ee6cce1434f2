#include "mqrbf/hal/can_frame.hpp"

#include <cstddef>

#include <gtest/gtest.h>

namespace mqrbf::hal {
namespace {

TEST(CanFrame, FdPayloadSizesAreTheOnesADlcCanSay) {
  // ISO 11898-1 DLC 9…15 ↦ 12, 16, 20, 24, 32, 48, 64 bytes.
  const std::size_t dlc_sizes[] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 12, 16, 20, 24, 32, 48, 64};
  std::size_t next = 0;
  for (std::size_t size = 0; size <= 70; ++size) {
    const bool expected = next < std::size(dlc_sizes) && dlc_sizes[next] == size;
    EXPECT_EQ(is_fd_payload_size(size), expected) << "size " << size;
    next += expected ? 1 : 0;
  }
}

TEST(CanFrame, FdPaddedSizeRoundsUpToTheNextDlcSize) {
  EXPECT_EQ(fd_padded_size(0), 0u);
  EXPECT_EQ(fd_padded_size(8), 8u);
  EXPECT_EQ(fd_padded_size(9), 12u);
  EXPECT_EQ(fd_padded_size(17), 20u);
  EXPECT_EQ(fd_padded_size(25), 32u);
  EXPECT_EQ(fd_padded_size(33), 48u);
  EXPECT_EQ(fd_padded_size(64), 64u);
  EXPECT_EQ(fd_padded_size(65), 0u);
}

TEST(CanFrame, ValidityFollowsTheFormat) {
  EXPECT_TRUE(is_valid(CanFrame{.id = 0x7FF, .size = 8}));
  EXPECT_FALSE(is_valid(CanFrame{.id = 0x800, .size = 8}));
  EXPECT_TRUE(is_valid(CanFrame{.id = 0x800, .size = 8, .extended_id = true}));
  EXPECT_FALSE(is_valid(CanFrame{.id = 0x2000'0000, .size = 8, .extended_id = true}));
  EXPECT_FALSE(is_valid(CanFrame{.id = 1, .size = 9}));
  EXPECT_TRUE(is_valid(CanFrame{.id = 1, .size = 12, .format = FrameFormat::fd}));
  EXPECT_FALSE(is_valid(CanFrame{.id = 1, .size = 13, .format = FrameFormat::fd}));
  EXPECT_FALSE(is_valid(CanFrame{.id = 1, .size = 8, .bit_rate_switch = true}));
  EXPECT_FALSE(is_valid(CanFrame{.id = 1, .format = FrameFormat::fd, .remote_request = true}));
}

TEST(CanFrame, EqualityIgnoresBytesPastTheSize) {
  const CanFrame a{.id = 0x181, .size = 2, .data = {1, 2, 3}};
  const CanFrame b{.id = 0x181, .size = 2, .data = {1, 2, 9}};
  EXPECT_EQ(a, b);
  EXPECT_NE(a, (CanFrame{.id = 0x181, .size = 2, .data = {1, 7}}));
  EXPECT_NE(a, (CanFrame{.id = 0x181, .size = 2, .data = {1, 2}, .format = FrameFormat::fd}));
  EXPECT_NE(a, (CanFrame{.id = 0x182, .size = 2, .data = {1, 2}}));
}

}  // namespace
}  // namespace mqrbf::hal
