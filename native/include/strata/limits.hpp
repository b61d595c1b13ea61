// Every size limit Strata enforces, in one table (docs/hardening.md lists them with their
// messages). Each is checked before memory is allocated; the binding's argument ranges come
// from here too, so a limit is changed in one place.
#pragma once

#include <cstddef>
#include <cstdint>

namespace strata {

// images: textures, renders, height maps, baked maps
constexpr int max_image_side = 32768;
constexpr std::size_t max_image_pixels = std::size_t(1) << 28;  // 268M pixels = 1 GiB at RGBA8

// layers one render takes (a per-pixel presence mask is 64 bits)
constexpr std::size_t max_render_layers = 64;
// windows per export (the inside flags are one bit per window)
constexpr std::size_t max_windows = 64;
// material slots of one object: Blender's own limit
constexpr int max_materials = 32767;
// an image channel index (R, G, B, A)
constexpr int max_channel = 3;

// RTIs: pixels (64 M), checked before allocating; coefficient planes of the largest basis
constexpr std::size_t max_rti_pixels = std::size_t(1) << 26;
constexpr int max_rti_planes = 10;  // rgb HSH 3rd order: 27 + 3

// CT volumes: 512^3 voxels (2 GiB of float32), a side, a raw file's header
constexpr std::size_t max_volume_voxels = std::size_t(1) << 29;
constexpr int max_volume_side = 65536;
constexpr long long max_raw_header_bytes = 1ll << 40;
// mesh smoothing iterations (volume meshes, height-to-normal)
constexpr int max_smoothing_iterations = 1000;

// worker threads a call may ask for (0: all cores)
constexpr int max_threads = 1024;

}  // namespace strata
