// The voxel storage type. A std::vector whose allocator default-initialises instead of
// zeroing, so that a fresh 128 MiB buffer costs nothing until it is written: a receiver or a
// reader fills every voxel anyway, and on this VM zeroing first costs ~330 ms of page faults.
// No Eigen here, so ITK's translation unit can use it too.
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

namespace lamina::imaging {

template <class T>
struct DefaultInitAllocator : std::allocator<T> {
  template <class U>
  struct rebind {
    using other = DefaultInitAllocator<U>;
  };
  DefaultInitAllocator() noexcept = default;
  template <class U>
  DefaultInitAllocator(const DefaultInitAllocator<U>&) noexcept {}
  // Value-initialisation (`resize(n)`, `VoxelBuffer(n)`) leaves the values indeterminate;
  // an explicit value (`resize(n, 0)`) is honoured.
  template <class U>
  void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U;
  }
  template <class U, class... Args>
  void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

using VoxelBuffer = std::vector<std::int16_t, DefaultInitAllocator<std::int16_t>>;

// `count` voxels with indeterminate values, backed by transparent huge pages where the kernel
// allows (advice only), for buffers that are about to be filled completely.
VoxelBuffer allocate_voxels(std::size_t count);

}  // namespace lamina::imaging
