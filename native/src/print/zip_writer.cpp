// The 3MF's zip (OPC) container: local headers, entry bytes, central directory, end record.
// Everything little-endian; fixed timestamps (1980-01-01 00:00) so equal inputs give equal files.
#include "zip_writer.hpp"

#include <zlib.h>

#include <algorithm>
#include <limits>
#include <memory>
#include <new>

namespace strata::detail {
namespace {

constexpr uint16_t dos_time = 0, dos_date = (0 << 9) | (1 << 5) | 1;

void put16(std::string& s, uint16_t v) {
  s += char(v & 0xFF);
  s += char(v >> 8);
}

void put32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s += char((v >> (8 * i)) & 0xFF);
}

Status too_large(const std::string& what) {
  return Status::invalid("the 3MF package is too large: " + what +
                         " passes 4 GiB, the limit of a zip without ZIP64 extensions, which this "
                         "writer does not write; export OBJ + MTL instead, or reduce the mesh");
}

}  // namespace

Status deflate_chunk(const void* data, std::size_t size, bool last, int level, DeflateChunk& out) {
  out = DeflateChunk{};
  if (size > std::numeric_limits<uInt>::max() / 2) return Status::invalid("deflate chunk too large");
  z_stream z{};
  // raw deflate (negative window bits): zip entries carry no zlib header
  if (deflateInit2(&z, level, Z_DEFLATED, -15, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    return Status::memory("cannot start zlib's deflate");
  // level 1 retuned for the 3MF's number-heavy XML (deflateTune: good 8, max insert 8, nice 8,
  // chain 1): one hash-chain probe instead of 4; about 15-30 % less CPU than zlib's level 1 for
  // the same size on the three-plates model (docs/print-export.md)
  if (level == 1) deflateTune(&z, 8, 8, 8, 1);
  // compressed into an uninitialised buffer of the worst-case size, then kept at its real size
  const std::size_t bound = deflateBound(&z, uLong(size)) + 16;  // + the sync flush's empty block
  std::unique_ptr<Bytef[]> buffer(new (std::nothrow) Bytef[bound]);
  if (!buffer) {
    deflateEnd(&z);
    return Status::memory("out of memory compressing the 3MF");
  }
  z.next_in = static_cast<Bytef*>(const_cast<void*>(data));
  z.avail_in = uInt(size);
  z.next_out = buffer.get();
  z.avail_out = uInt(bound);
  const int r = deflate(&z, last ? Z_FINISH : Z_SYNC_FLUSH);
  const bool ok = last ? r == Z_STREAM_END : (r == Z_OK && z.avail_in == 0);
  out.bytes.assign(buffer.get(), buffer.get() + (bound - z.avail_out));
  deflateEnd(&z);
  if (!ok) return Status::io("zlib's deflate failed (" + std::to_string(r) + ")");
  out.crc = uint32_t(crc32(0L, static_cast<const Bytef*>(data), uInt(size)));
  out.raw_size = size;
  return {};
}

Status ZipWriter::add(Entry e) {
  if (entries_.size() >= 0xFFFF) return too_large("the number of entries");
  if (e.name.size() > 0xFFFF) return Status::invalid("zip entry name too long: " + e.name.substr(0, 80));
  if (e.compressed > max_size || e.raw > max_size) return too_large("entry " + e.name);
  e.offset = offset_;
  std::string& h = e.local_header;
  put32(h, 0x04034b50);
  put16(h, 20);  // version needed: deflate
  put16(h, 0);   // flags: sizes and CRC in the header, no data descriptor
  put16(h, e.method);
  put16(h, dos_time);
  put16(h, dos_date);
  put32(h, e.crc);
  put32(h, uint32_t(e.compressed));
  put32(h, uint32_t(e.raw));
  put16(h, uint16_t(e.name.size()));
  put16(h, 0);
  h += e.name;
  offset_ += h.size() + e.compressed;
  if (offset_ > max_size) return too_large("the package");
  std::string& c = central_;
  put32(c, 0x02014b50);
  put16(c, 20);  // made by: MS-DOS attributes, zip 2.0
  put16(c, 20);
  put16(c, 0);
  put16(c, e.method);
  put16(c, dos_time);
  put16(c, dos_date);
  put32(c, e.crc);
  put32(c, uint32_t(e.compressed));
  put32(c, uint32_t(e.raw));
  put16(c, uint16_t(e.name.size()));
  put16(c, 0);  // extra
  put16(c, 0);  // comment
  put16(c, 0);  // disk
  put16(c, 0);  // internal attributes
  put32(c, 0);  // external attributes
  put32(c, uint32_t(e.offset));
  c += e.name;
  entries_.push_back(std::move(e));
  return {};
}

Status ZipWriter::add_stored(const std::string& name, const void* data, std::size_t size) {
  Entry e;
  e.name = name;
  e.method = 0;
  e.raw = e.compressed = size;
  e.crc = uint32_t(crc32(0L, nullptr, 0));
  // zlib's crc32 takes uInt lengths: feed large entries in pieces
  const auto* p = static_cast<const Bytef*>(data);
  for (std::size_t done = 0; done < size;) {
    const std::size_t n = std::min<std::size_t>(size - done, 1u << 30);
    e.crc = uint32_t(crc32(e.crc, p + done, uInt(n)));
    done += n;
  }
  e.data.push_back({data, size});
  return add(std::move(e));
}

Status ZipWriter::add_deflated(const std::string& name, std::vector<DeflateChunk> chunks) {
  Entry e;
  e.name = name;
  e.method = 8;
  e.crc = uint32_t(crc32(0L, nullptr, 0));
  for (const DeflateChunk& c : chunks) {
    e.crc = uint32_t(crc32_combine(e.crc, c.crc, z_off_t(c.raw_size)));
    e.raw += c.raw_size;
    e.compressed += c.bytes.size();
  }
  e.chunks = std::move(chunks);
  return add(std::move(e));
}

Status ZipWriter::finish(std::vector<ByteSpan>& out) {
  out.clear();
  const uint64_t central_offset = offset_;
  if (central_offset + central_.size() + 22 > max_size) return too_large("the central directory");
  std::string end;
  put32(end, 0x06054b50);
  put16(end, 0);
  put16(end, 0);
  put16(end, uint16_t(entries_.size()));
  put16(end, uint16_t(entries_.size()));
  put32(end, uint32_t(central_.size()));
  put32(end, uint32_t(central_offset));
  put16(end, 0);
  central_ += end;
  // spans are taken only now: the entries no longer move
  for (const Entry& e : entries_) {
    out.push_back({e.local_header.data(), e.local_header.size()});
    for (const ByteSpan& s : e.data) out.push_back(s);
    for (const DeflateChunk& c : e.chunks) out.push_back({c.bytes.data(), c.bytes.size()});
  }
  out.push_back({central_.data(), central_.size()});
  return {};
}

}  // namespace strata::detail
