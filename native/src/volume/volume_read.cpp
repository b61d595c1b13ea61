// Volume readers: TIFF stacks (OpenImageIO), MetaImage .mhd/.mha, headerless raw.
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "strata/volume.hpp"

namespace strata {
namespace {

namespace fs = std::filesystem;

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return s;
}

Status check_volume_size(long nx, long ny, long nz, const std::string& what) {
  if (nx <= 0 || ny <= 0 || nz <= 0 || nx > 65536 || ny > 65536 || nz > 65536)
    return Status::invalid(what + ": dimensions " + std::to_string(nx) + " x " + std::to_string(ny) + " x " +
                           std::to_string(nz) + " are not valid");
  const double voxels = double(nx) * double(ny) * double(nz);
  if (voxels > double(max_volume_voxels))
    return Status::memory(what + ": " + std::to_string(nx) + " x " + std::to_string(ny) + " x " + std::to_string(nz) +
                          " voxels is more than the " + std::to_string(max_volume_voxels >> 20) +
                          " M voxels Strata accepts (crop or downsample the volume first)");
  return {};
}

std::size_t type_size(VoxelType t) {
  switch (t) {
    case VoxelType::u8:
    case VoxelType::i8: return 1;
    case VoxelType::u16:
    case VoxelType::i16: return 2;
    case VoxelType::u32:
    case VoxelType::i32:
    case VoxelType::f32: return 4;
    case VoxelType::f64: return 8;
  }
  return 1;
}

float decode(const unsigned char* p, VoxelType t, bool big_endian) {
  unsigned char b[8];
  const std::size_t n = type_size(t);
  for (std::size_t i = 0; i < n; ++i) b[i] = big_endian ? p[n - 1 - i] : p[i];  // little-endian hosts
  switch (t) {
    case VoxelType::u8: return float(b[0]);
    case VoxelType::i8: return float(static_cast<int8_t>(b[0]));
    case VoxelType::u16: { uint16_t v; std::memcpy(&v, b, 2); return float(v); }
    case VoxelType::i16: { int16_t v; std::memcpy(&v, b, 2); return float(v); }
    case VoxelType::u32: { uint32_t v; std::memcpy(&v, b, 4); return float(v); }
    case VoxelType::i32: { int32_t v; std::memcpy(&v, b, 4); return float(v); }
    case VoxelType::f32: { float v; std::memcpy(&v, b, 4); return std::isfinite(v) ? v : 0.0f; }
    case VoxelType::f64: { double v; std::memcpy(&v, b, 8); return std::isfinite(v) ? float(v) : 0.0f; }
  }
  return 0.0f;
}

// reads nx*ny*nz voxels of `type` from `path` at `offset`; the file must hold them all
Status read_voxels(const std::string& path, std::size_t offset, VoxelType type, bool big_endian, Volume& out,
                   const std::string& what, Progress* progress) {
  std::error_code ec;
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) return Status::io(what + ": cannot open the data file '" + path + "'");
  const std::size_t voxels = out.voxel_count();
  const std::size_t need = voxels * type_size(type);
  if (size < offset || size - offset < need)
    return Status::invalid(what + ": the data file '" + path + "' has " + std::to_string(size - std::min<std::uintmax_t>(size, offset)) +
                           " bytes of voxels but " + std::to_string(out.nx) + " x " + std::to_string(out.ny) + " x " +
                           std::to_string(out.nz) + " voxels of " + std::to_string(type_size(type)) +
                           " bytes need " + std::to_string(need) + " (truncated, or the dimensions are wrong)");
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::io(what + ": cannot open the data file '" + path + "'");
  in.seekg(static_cast<std::streamoff>(offset));
  out.values.resize(voxels);
  const std::size_t slice = static_cast<std::size_t>(out.nx) * out.ny;
  std::vector<unsigned char> buffer(slice * type_size(type));
  for (int z = 0; z < out.nz; ++z) {
    if (!in.read(reinterpret_cast<char*>(buffer.data()), static_cast<std::streamsize>(buffer.size())))
      return Status::io(what + ": reading '" + path + "' failed at slice " + std::to_string(z));
    float* dst = out.values.data() + slice * z;
    for (std::size_t i = 0; i < slice; ++i) dst[i] = decode(buffer.data() + i * type_size(type), type, big_endian);
    if (!Progress::step(progress, double(z + 1) / out.nz)) return Status::cancelled();
  }
  return {};
}

// "slice10.tif" after "slice9.tif"
bool natural_less(const std::string& a, const std::string& b) {
  std::size_t i = 0, j = 0;
  while (i < a.size() && j < b.size()) {
    if (std::isdigit(static_cast<unsigned char>(a[i])) && std::isdigit(static_cast<unsigned char>(b[j]))) {
      std::size_t i2 = i, j2 = j;
      while (i2 < a.size() && std::isdigit(static_cast<unsigned char>(a[i2]))) ++i2;
      while (j2 < b.size() && std::isdigit(static_cast<unsigned char>(b[j2]))) ++j2;
      const std::string na = a.substr(i, i2 - i), nb = b.substr(j, j2 - j);
      const std::string ta = na.substr(std::min(na.find_first_not_of('0'), na.size()));
      const std::string tb = nb.substr(std::min(nb.find_first_not_of('0'), nb.size()));
      if (ta.size() != tb.size()) return ta.size() < tb.size();
      if (ta != tb) return ta < tb;
      i = i2, j = j2;
    } else {
      if (a[i] != b[j]) return a[i] < b[j];
      ++i, ++j;
    }
  }
  return a.size() - i < b.size() - j;
}

// one TIFF slice (the current subimage of `in`), first channel, into out.values at slice z
Status read_slice(OIIO::ImageInput& in, const std::string& name, int z, Volume& out) {
  const OIIO::ImageSpec& spec = in.spec();
  std::vector<float> pixels(static_cast<std::size_t>(spec.width) * spec.height);
  // values as stored: read in the file's own type, then convert (OIIO's float conversion would
  // map 16-bit data to 0..1)
  const OIIO::TypeDesc type = spec.format;
  std::vector<unsigned char> raw(pixels.size() * type.size());
  if (!in.read_image(in.current_subimage(), 0, 0, 1, type, raw.data()))
    return Status::io("TIFF slice '" + name + "': " + in.geterror());
  for (std::size_t i = 0; i < pixels.size(); ++i) {
    const unsigned char* p = raw.data() + i * type.size();
    float v = 0;
    switch (type.basetype) {
      case OIIO::TypeDesc::UINT8: v = float(*p); break;
      case OIIO::TypeDesc::INT8: v = float(static_cast<int8_t>(*p)); break;
      case OIIO::TypeDesc::UINT16: { uint16_t x; std::memcpy(&x, p, 2); v = float(x); break; }
      case OIIO::TypeDesc::INT16: { int16_t x; std::memcpy(&x, p, 2); v = float(x); break; }
      case OIIO::TypeDesc::UINT32: { uint32_t x; std::memcpy(&x, p, 4); v = float(x); break; }
      case OIIO::TypeDesc::INT32: { int32_t x; std::memcpy(&x, p, 4); v = float(x); break; }
      case OIIO::TypeDesc::FLOAT: std::memcpy(&v, p, 4); break;
      case OIIO::TypeDesc::DOUBLE: { double x; std::memcpy(&x, p, 8); v = float(x); break; }
      case OIIO::TypeDesc::HALF: {
        float f = 0;
        OIIO::convert_pixel_values(OIIO::TypeDesc::HALF, p, OIIO::TypeDesc::FLOAT, &f, 1);
        v = f;
        break;
      }
      default: return Status::invalid("TIFF slice '" + name + "': pixel type " + type.c_str() + " is not supported");
    }
    pixels[i] = std::isfinite(v) ? v : 0.0f;
  }
  // rows top first in the file -> y from the bottom
  const std::size_t w = static_cast<std::size_t>(out.nx);
  float* dst = out.values.data() + w * out.ny * z;
  for (int row = 0; row < out.ny; ++row)
    std::memcpy(dst + w * (out.ny - 1 - row), pixels.data() + w * row, w * sizeof(float));
  return {};
}

}  // namespace

Status read_tiff_stack(const std::string& folder_or_file, Volume& out, Progress* progress) {
  out = Volume{};
  std::error_code ec;
  std::vector<std::string> files;
  const bool folder = fs::is_directory(folder_or_file, ec);
  const std::string what = std::string(folder ? "TIFF stack '" : "TIFF '") + folder_or_file + "'";
  if (folder) {
    for (const auto& entry : fs::directory_iterator(folder_or_file, ec)) {
      const std::string ext = lower(entry.path().extension().string());
      if (entry.is_regular_file() && (ext == ".tif" || ext == ".tiff")) files.push_back(entry.path().string());
    }
    if (ec) return Status::io(what + ": cannot list the folder: " + ec.message());
    std::sort(files.begin(), files.end(), [](const std::string& a, const std::string& b) {
      return natural_less(fs::path(a).filename().string(), fs::path(b).filename().string());
    });
    if (files.empty()) return Status::invalid(what + ": the folder holds no .tif/.tiff slices");
  } else {
    files.push_back(folder_or_file);
  }
  // the first slice fixes the size; a single file may hold every slice as a page
  auto first = OIIO::ImageInput::open(files[0]);
  if (!first) return Status::io(what + ": cannot read '" + files[0] + "': " + OIIO::geterror());
  const int width = first->spec().width, height = first->spec().height;
  int pages = 1;
  if (!folder)
    while (pages < 65536 && first->seek_subimage(pages, 0)) ++pages;
  const long depth = folder ? long(files.size()) : long(pages);
  STRATA_TRY(check_volume_size(width, height, depth, what));
  if (depth < 2) return Status::invalid(what + ": a volume needs at least 2 slices, found 1");
  out.nx = width;
  out.ny = height;
  out.nz = static_cast<int>(depth);
  out.values.assign(out.voxel_count(), 0.0f);
  for (int z = 0; z < out.nz; ++z) {
    std::unique_ptr<OIIO::ImageInput> in;
    OIIO::ImageInput* reader = first.get();
    const std::string name = folder ? files[z] : files[0] + " page " + std::to_string(z);
    if (folder && z > 0) {
      in = OIIO::ImageInput::open(files[z]);
      if (!in) return Status::io(what + ": cannot read slice '" + files[z] + "': " + OIIO::geterror());
      reader = in.get();
    } else if (!reader->seek_subimage(folder ? 0 : z, 0)) {
      return Status::io(what + ": cannot read " + name);
    }
    if (reader->spec().width != width || reader->spec().height != height)
      return Status::invalid(what + ": slice '" + name + "' is " + std::to_string(reader->spec().width) + " x " +
                             std::to_string(reader->spec().height) + " but the first is " + std::to_string(width) +
                             " x " + std::to_string(height) + " (inconsistent stack)");
    STRATA_TRY(read_slice(*reader, name, z, out));
    if (!Progress::step(progress, double(z + 1) / out.nz)) return Status::cancelled();
  }
  return {};
}

Status read_raw_volume(const std::string& path, const RawLayout& layout, Volume& out, Progress* progress) {
  out = Volume{};
  const std::string what = "raw volume '" + path + "'";
  STRATA_TRY(check_volume_size(layout.nx, layout.ny, layout.nz, what));
  for (double s : layout.spacing)
    if (!(s > 0.0) || !std::isfinite(s)) return Status::invalid(what + ": voxel spacing must be positive");
  out.nx = layout.nx;
  out.ny = layout.ny;
  out.nz = layout.nz;
  out.spacing = layout.spacing;
  return read_voxels(path, layout.header_bytes, layout.type, layout.big_endian, out, what, progress);
}

Status read_metaimage(const std::string& path, Volume& out, Progress* progress) {
  out = Volume{};
  const std::string what = "MetaImage '" + path + "'";
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::io("cannot open " + what);
  std::map<std::string, std::string> fields;
  std::string line;
  std::size_t header_end = 0;
  bool local = false;
  for (int n = 0; n < 200 && std::getline(in, line); ++n) {
    header_end = static_cast<std::size_t>(in.tellg());
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::size_t eq = line.find('=');
    if (eq == std::string::npos) continue;
    auto trim = [](std::string s) {
      const std::size_t a = s.find_first_not_of(" \t"), b = s.find_last_not_of(" \t");
      return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
    };
    const std::string key = trim(line.substr(0, eq)), value = trim(line.substr(eq + 1));
    fields[key] = value;
    if (key == "ElementDataFile") {  // always the last header field
      local = value == "LOCAL";
      break;
    }
  }
  auto field = [&](const char* key) -> std::string {
    auto it = fields.find(key);
    return it == fields.end() ? std::string() : it->second;
  };
  if (field("ElementDataFile").empty())
    return Status::invalid(what + ": not a MetaImage header (no ElementDataFile line)");
  if (!field("NDims").empty() && field("NDims") != "3")
    return Status::invalid(what + ": NDims is " + field("NDims") + "; a CT volume needs 3");
  if (lower(field("CompressedData")) == "true")
    return Status::invalid(what + ": compressed MetaImage data is not supported (save it uncompressed)");
  if (!field("ElementNumberOfChannels").empty() && field("ElementNumberOfChannels") != "1")
    return Status::invalid(what + ": only single-channel volumes are read");
  long dims[3] = {0, 0, 0};
  {
    std::istringstream s(field("DimSize"));
    if (!(s >> dims[0] >> dims[1] >> dims[2])) return Status::invalid(what + ": DimSize needs three integers");
  }
  STRATA_TRY(check_volume_size(dims[0], dims[1], dims[2], what));
  for (const char* key : {"ElementSpacing", "ElementSize"}) {
    if (field(key).empty()) continue;
    std::istringstream s(field(key));
    double sp[3];
    if (!(s >> sp[0] >> sp[1] >> sp[2]) || !(sp[0] > 0) || !(sp[1] > 0) || !(sp[2] > 0) || !std::isfinite(sp[0] + sp[1] + sp[2]))
      return Status::invalid(what + ": " + key + " needs three positive numbers");
    out.spacing = {sp[0], sp[1], sp[2]};
    break;
  }
  for (const char* key : {"Offset", "Origin", "Position"}) {
    if (field(key).empty()) continue;
    std::istringstream s(field(key));
    double o[3];
    if (s >> o[0] >> o[1] >> o[2] && std::isfinite(o[0] + o[1] + o[2])) out.origin = {o[0], o[1], o[2]};
    break;
  }
  static const std::map<std::string, VoxelType> types = {
      {"MET_UCHAR", VoxelType::u8},  {"MET_CHAR", VoxelType::i8},  {"MET_USHORT", VoxelType::u16},
      {"MET_SHORT", VoxelType::i16}, {"MET_UINT", VoxelType::u32}, {"MET_INT", VoxelType::i32},
      {"MET_FLOAT", VoxelType::f32}, {"MET_DOUBLE", VoxelType::f64}};
  const auto type = types.find(field("ElementType"));
  if (type == types.end())
    return Status::invalid(what + ": ElementType '" + field("ElementType") + "' is not supported");
  std::string msb = lower(field("BinaryDataByteOrderMSB"));
  if (msb.empty()) msb = lower(field("ElementByteOrderMSB"));
  const bool big_endian = msb == "true";
  out.nx = static_cast<int>(dims[0]);
  out.ny = static_cast<int>(dims[1]);
  out.nz = static_cast<int>(dims[2]);
  std::string data_path = path;
  std::size_t offset = header_end;
  if (!local) {
    const std::string file = field("ElementDataFile");
    if (file == "LIST" || file.find('%') != std::string::npos)
      return Status::invalid(what + ": slice-list data files are not supported (one data file only)");
    data_path = (fs::path(path).parent_path() / file).string();
    offset = 0;
    if (!field("HeaderSize").empty() && field("HeaderSize") != "-1") {
      std::istringstream s(field("HeaderSize"));
      long long header = -1;
      if (!(s >> header) || header < 0 || !(s >> std::ws).eof())
        return Status::invalid(what + ": HeaderSize '" + field("HeaderSize") + "' is not a byte count (or -1)");
      offset = static_cast<std::size_t>(header);
    }
  }
  if (field("HeaderSize") == "-1") {  // the data is the file's last bytes
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(data_path, ec);
    const std::size_t need = out.voxel_count() * type_size(type->second);
    offset = !ec && size >= need ? static_cast<std::size_t>(size - need) : 0;
  }
  return read_voxels(data_path, offset, type->second, big_endian, out, what, progress);
}

Status read_volume(const std::string& path, Volume& out, Progress* progress) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return read_tiff_stack(path, out, progress);
  const std::string ext = lower(fs::path(path).extension().string());
  if (ext == ".mhd" || ext == ".mha") return read_metaimage(path, out, progress);
  if (ext == ".tif" || ext == ".tiff") return read_tiff_stack(path, out, progress);
  if (ext == ".vdb")
    return Status::invalid("volume '" + path + "': OpenVDB files are imported through Blender's own volume import");
  if (ext == ".raw")
    return Status::invalid("volume '" + path + "': a headerless .raw file needs its dimensions and voxel type "
                           "(give them, or add a MetaImage .mhd header next to it)");
  return Status::invalid("volume '" + path + "': unknown volume format '" + ext +
                         "' (a folder of TIFF slices, a multi-page .tif, .mhd/.mha, or .raw with dimensions)");
}

Status write_metaimage(const std::string& mhd_path, const Volume& volume, VoxelType type) {
  if (volume.values.size() != volume.voxel_count() || volume.voxel_count() == 0)
    return Status::invalid("MetaImage writer: the volume's values do not match its dimensions");
  static const char* names[] = {"MET_UCHAR", "MET_CHAR", "MET_USHORT", "MET_SHORT",
                                "MET_UINT",  "MET_INT",  "MET_FLOAT",  "MET_DOUBLE"};
  const fs::path raw = fs::path(mhd_path).replace_extension(".raw");
  std::ostringstream h;
  h << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\nCompressedData = False\n"
    << "Offset = " << volume.origin[0] << " " << volume.origin[1] << " " << volume.origin[2] << "\n"
    << "ElementSpacing = " << volume.spacing[0] << " " << volume.spacing[1] << " " << volume.spacing[2] << "\n"
    << "DimSize = " << volume.nx << " " << volume.ny << " " << volume.nz << "\n"
    << "ElementType = " << names[static_cast<int>(type)] << "\nElementDataFile = " << raw.filename().string() << "\n";
  std::ofstream hf(mhd_path, std::ios::binary);
  if (!(hf << h.str())) return Status::io("cannot write '" + mhd_path + "'");
  std::ofstream df(raw, std::ios::binary);
  if (!df) return Status::io("cannot write '" + raw.string() + "'");
  for (float v : volume.values) {
    unsigned char b[8];
    switch (type) {
      case VoxelType::u8: b[0] = static_cast<unsigned char>(std::clamp(v, 0.0f, 255.0f)); break;
      case VoxelType::i8: { const int8_t x = static_cast<int8_t>(std::clamp(v, -128.0f, 127.0f)); std::memcpy(b, &x, 1); break; }
      case VoxelType::u16: { const uint16_t x = static_cast<uint16_t>(std::clamp(v, 0.0f, 65535.0f)); std::memcpy(b, &x, 2); break; }
      case VoxelType::i16: { const int16_t x = static_cast<int16_t>(std::clamp(v, -32768.0f, 32767.0f)); std::memcpy(b, &x, 2); break; }
      case VoxelType::u32: { const uint32_t x = static_cast<uint32_t>(std::max(v, 0.0f)); std::memcpy(b, &x, 4); break; }
      case VoxelType::i32: { const int32_t x = static_cast<int32_t>(v); std::memcpy(b, &x, 4); break; }
      case VoxelType::f32: std::memcpy(b, &v, 4); break;
      case VoxelType::f64: { const double x = v; std::memcpy(b, &x, 8); break; }
    }
    df.write(reinterpret_cast<const char*>(b), static_cast<std::streamsize>(type_size(type)));
  }
  if (!df) return Status::io("cannot write '" + raw.string() + "' (disk full?)");
  return {};
}

}  // namespace strata
