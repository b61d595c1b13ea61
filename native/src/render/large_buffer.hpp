// Large per-call work buffers of the renderer (decoded textures, projected vertices):
// left uninitialised (the caller writes every element it reads), and on Linux backed by
// transparent huge pages where the system allows them. A render touches about 30 MB of such
// memory for a 750k-triangle scene (100 MB while the triangle setups were stored); in 4 KiB
// pages each MB is 256 page faults, and 2 MiB pages make the whole a few dozen.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <memory>
#include <new>
#include <type_traits>

#include "strata/workers.hpp"

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace strata::render_internal {

template <class T>
class LargeBuffer {
  static_assert(std::is_trivially_default_constructible_v<T> && std::is_trivially_destructible_v<T>,
                "a LargeBuffer holds plain values only");

 public:
  LargeBuffer() = default;
  explicit LargeBuffer(std::size_t count) { reset(count); }

  // `count` uninitialised elements (the previous ones are released); throws OutOfMemory
  void reset(std::size_t count) {
    data_.reset();
    if (count == 0) return;
    if (count > std::size_t(-1) / sizeof(T)) throw OutOfMemory(std::size_t(-1));
    constexpr std::size_t huge_page = std::size_t(1) << 21;
    const std::size_t bytes = count * sizeof(T);
    const std::size_t align = bytes >= huge_page ? huge_page : alignof(std::max_align_t);
    const std::size_t rounded = (bytes + align - 1) / align * align;  // aligned_alloc needs a multiple
    void* p = std::aligned_alloc(align, rounded);
    if (!p) throw OutOfMemory(rounded);
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    if (align == huge_page) madvise(p, rounded, MADV_HUGEPAGE);  // a hint: without it, small pages
#endif
    data_.reset(static_cast<T*>(p));
  }
  T* get() const { return data_.get(); }
  T& operator[](std::size_t i) const { return data_.get()[i]; }

 private:
  struct Free {
    void operator()(T* p) const { std::free(p); }
  };
  std::unique_ptr<T, Free> data_;
};

}  // namespace strata::render_internal
