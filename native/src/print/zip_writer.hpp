// Internal: a small zip (OPC) package writer for the 3MF, built in memory. Entries are stored
// (method 0: the PNGs, already compressed) or raw-deflated from independent chunks the pigz
// way: each non-final chunk ends with Z_SYNC_FLUSH (byte-aligned, not final), the last with
// Z_FINISH, so their concatenation is one valid deflate stream; CRCs combine with
// crc32_combine. No ZIP64: a package whose entries, offsets or central directory pass
// 4 GiB - 1 byte (or that has more than 65,535 entries) is refused with a clear message
// before anything is written.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "strata/status.hpp"

namespace strata::detail {

// one raw-deflated piece of an entry
struct DeflateChunk {
  std::vector<unsigned char> bytes;
  uint32_t crc = 0;         // CRC-32 of the uncompressed bytes
  uint64_t raw_size = 0;    // uncompressed size
};

// compresses `size` bytes at zlib `level` (0..9); `last` ends the deflate stream (Z_FINISH),
// otherwise the chunk ends byte-aligned and open (Z_SYNC_FLUSH) for the next one
Status deflate_chunk(const void* data, std::size_t size, bool last, int level, DeflateChunk& out);

// a byte range that the package refers to (not copied: it must outlive the writer's output)
struct ByteSpan {
  const void* data = nullptr;
  std::size_t size = 0;
};

class ZipWriter {
public:
  // adds an entry stored as it is (method 0); the bytes are referenced, not copied
  Status add_stored(const std::string& name, const void* data, std::size_t size);
  // adds a deflated entry made of chunks in order (the last one made with last = true)
  Status add_deflated(const std::string& name, std::vector<DeflateChunk> chunks);
  // the whole package as byte spans in file order (headers owned by the writer, entry bytes
  // referenced); valid while the writer and the referenced data live
  Status finish(std::vector<ByteSpan>& out);

  static constexpr uint64_t max_size = 0xFFFFFFFEull;  // without ZIP64

private:
  struct Entry {
    std::string name;
    uint16_t method = 0;
    uint32_t crc = 0;
    uint64_t compressed = 0, raw = 0, offset = 0;
    std::vector<ByteSpan> data;
    std::vector<DeflateChunk> chunks;  // owned compressed data
    std::string local_header;
  };
  Status add(Entry entry);
  std::vector<Entry> entries_;
  std::string central_;
  uint64_t offset_ = 0;
};

}  // namespace strata::detail
