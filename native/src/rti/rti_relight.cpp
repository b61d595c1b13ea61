// relight folder reader (the web RTI format of the relight project, CNR-ISTI Visual Computing Lab).
//
// A folder holds info.json and plane_<i>.jpg (or .png): every image carries three coefficient
// planes in its R, G, B channels. info.json: width, height, type ("ptm", "hsh"; others are
// refused), colorspace ("rgb", "lrgb"), nplanes, and materials[0].scale / .bias (one per
// plane; older files have top-level scale/bias). A plane's coefficient is
// (byte / 255 - bias) * scale, in 0..1 intensity units.
//   rgb:  plane p is term p / 3 of channel p % 3
//   lrgb: planes 0..2 are the colour, plane 3 + t is luminance term t
// relight orders PTM terms 1, x, y, x^2, xy, y^2; they are put into the PTM file order here.
// JPEG rows run top to bottom; read_image returns them bottom first, as we keep them.
#include <cmath>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>

#include "rti_internal.hpp"
#include "strata/image_io.hpp"

namespace strata {
namespace {

using namespace rti_detail;

using Json = nlohmann::json;

// the first `count` numbers of a JSON array (more may follow: relight writes some extra ones)
bool number_array(const Json* j, std::size_t count, std::vector<double>& out) {
  if (!j || !j->is_array() || j->size() < count) return false;
  out.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    if (!(*j)[i].is_number()) return false;
    out[i] = (*j)[i].get<double>();
    if (!std::isfinite(out[i])) return false;
  }
  return true;
}

const Json* field(const Json& object, const char* key) {
  if (!object.is_object()) return nullptr;
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

// relight's PTM term order (1, x, y, x^2, xy, y^2) -> ours (x^2, y^2, xy, x, y, 1)
constexpr int relight_to_ptm[6] = {5, 3, 4, 0, 2, 1};

}  // namespace

Status read_relight(const std::string& folder_or_info_json, Rti& out) {
  out = Rti{};
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path folder = folder_or_info_json;
  if (!fs::is_directory(folder, ec)) folder = folder.parent_path();
  const fs::path info_path = folder / "info.json";
  const std::string what = "relight RTI '" + folder.string() + "'";
  std::vector<unsigned char> bytes;
  if (!fs::exists(info_path, ec)) return Status::io(what + ": no info.json in the folder");
  if (fs::file_size(info_path, ec) > (1u << 24)) return Status::invalid(what + ": info.json is larger than 16 MiB");
  STRATA_TRY(read_whole_file(info_path.string(), "relight info.json", bytes));
  // nlohmann-json: locale-proof numbers; its parser keeps no recursion, and the input is bounded above
  Json info;
  try {
    info = Json::parse(bytes.begin(), bytes.end());
  } catch (const Json::parse_error& e) {
    return Status::invalid(what + ": info.json is not valid JSON (near byte " + std::to_string(e.byte) + ")");
  }
  if (!info.is_object()) return Status::invalid(what + ": info.json is not a JSON object");

  auto integer = [&](const char* key, long& v) {
    const Json* j = field(info, key);
    if (!j || !j->is_number()) return false;
    const double d = j->get<double>();
    if (d != std::floor(d) || std::fabs(d) > 1e9) return false;
    v = static_cast<long>(d);
    return true;
  };
  long width = 0, height = 0, nplanes = 0;
  if (!integer("width", width) || !integer("height", height))
    return Status::invalid(what + ": info.json needs integer 'width' and 'height'");
  if (!integer("nplanes", nplanes)) return Status::invalid(what + ": info.json needs an integer 'nplanes'");
  const Json* type_json = field(info, "type");
  const Json* space_json = field(info, "colorspace");
  if (!type_json || !type_json->is_string()) return Status::invalid(what + ": info.json needs a 'type'");
  if (!space_json || !space_json->is_string()) return Status::invalid(what + ": info.json needs a 'colorspace'");
  const std::string type = type_json->get<std::string>(), space = space_json->get<std::string>();
  RtiBasis basis;
  if (type == "ptm")
    basis = RtiBasis::ptm;
  else if (type == "hsh")
    basis = RtiBasis::hsh;
  else
    return Status::invalid(what + ": basis type '" + type.substr(0, 32) +
                           "' is not supported (only 'ptm' and 'hsh')");
  RtiColor color;
  if (space == "rgb")
    color = RtiColor::rgb;
  else if (space == "lrgb")
    color = RtiColor::lrgb;
  else
    return Status::invalid(what + ": colour space '" + space.substr(0, 32) +
                           "' is not supported (only 'rgb' and 'lrgb')");
  const long colour_planes = color == RtiColor::lrgb ? 3 : 0;
  const long terms = color == RtiColor::rgb ? nplanes / 3 : nplanes - 3;
  if (color == RtiColor::rgb && nplanes % 3 != 0)
    return Status::invalid(what + ": 'nplanes' " + std::to_string(nplanes) + " is not a multiple of 3 for rgb");
  const bool terms_ok = basis == RtiBasis::ptm ? terms == 6 : (terms == 4 || terms == 9);
  if (!terms_ok)
    return Status::invalid(what + ": " + std::to_string(nplanes) + " planes give " + std::to_string(terms) + " " +
                           type + " terms, which is not supported (ptm: 6, hsh: 4 or 9)");
  STRATA_TRY(check_rti_size(width, height, int(nplanes), what));

  std::vector<double> scale, bias;
  const Json* materials = field(info, "materials");
  const Json* scale_json = field(info, "scale");
  const Json* bias_json = field(info, "bias");
  if (materials && materials->is_array() && !materials->empty()) {
    scale_json = field((*materials)[0], "scale");
    bias_json = field((*materials)[0], "bias");
  }
  if (!number_array(scale_json, std::size_t(nplanes), scale) || !number_array(bias_json, std::size_t(nplanes), bias))
    return Status::invalid(what + ": info.json needs 'scale' and 'bias' arrays of " + std::to_string(nplanes) +
                           " numbers (in materials[0])");
  std::string ext = "jpg";
  if (const Json* f = field(info, "format"); f && f->is_string() && !f->get<std::string>().empty())
    ext = f->get<std::string>();
  if (ext != "jpg" && ext != "jpeg" && ext != "png")
    return Status::invalid(what + ": plane image format '" + ext.substr(0, 16) + "' is not supported (jpg or png)");

  const std::size_t pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
  out.width = static_cast<int>(width);
  out.height = static_cast<int>(height);
  out.basis = basis;
  out.color = color;
  out.terms = static_cast<int>(terms);
  out.format = "relight " + type + " " + space;
  out.coefficients.assign(pixels * static_cast<std::size_t>(out.stride()), 0.0f);
  if (color == RtiColor::lrgb) out.rgb.assign(pixels * 3, 0.0f);

  const long images = (nplanes + 2) / 3;
  for (long image = 0; image < images; ++image) {
    const fs::path plane_path = folder / ("plane_" + std::to_string(image) + "." + ext);
    ImageFile plane;
    ImageFile header;
    STRATA_TRY(read_image_info(plane_path.string(), header));
    if (header.width != width || header.height != height)
      return Status::invalid(what + ": " + plane_path.filename().string() + " is " + std::to_string(header.width) +
                             " x " + std::to_string(header.height) + " but info.json says " + std::to_string(width) +
                             " x " + std::to_string(height));
    STRATA_TRY(read_image(plane_path.string(), plane));
    for (int c = 0; c < 3; ++c) {
      const long p = image * 3 + c;
      if (p >= nplanes) break;
      const float s = static_cast<float>(scale[p]), b = static_cast<float>(bias[p]);
      for (std::size_t i = 0; i < pixels; ++i) {
        // 8-bit planes: read_image gives byte / 255; round to the stored byte before dequantising
        const float byte = std::round(plane.rgba[i * 4 + c] * 255.0f) / 255.0f;
        if (p < colour_planes) {
          out.rgb[i * 3 + p] = byte;
          continue;
        }
        const float value = (byte - b) * s;
        const long plane_term = color == RtiColor::rgb ? p / 3 : p - colour_planes;
        const int channel = color == RtiColor::rgb ? static_cast<int>(p % 3) : 0;
        const int term = basis == RtiBasis::ptm ? relight_to_ptm[plane_term] : static_cast<int>(plane_term);
        out.coefficients[i * out.stride() + channel * terms + term] = value;
      }
    }
  }
  return {};
}

Status read_rti(const std::string& path, Rti& out) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path p = path;
  if (fs::is_directory(p, ec) || p.filename() == "info.json") return read_relight(path, out);
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::io("cannot open RTI file '" + path + "'");
  char head[8] = {};
  in.read(head, sizeof head);
  if (std::strncmp(head, "PTM_", 4) == 0) return read_ptm(path, out);
  if (std::strncmp(head, "#HSH", 4) == 0) return read_hsh(path, out);
  if (std::strncmp(head, "#PTM", 4) == 0)
    return Status::invalid("RTI '" + path + "': universal-RTI PTM files (#PTM1.2) are not supported; "
                           "use the .ptm file or a relight folder");
  return Status::invalid("RTI '" + path + "' is neither a PTM (PTM_1.2), an HSH .rti (#HSH1.2) nor a relight "
                         "folder (info.json)");
}

// --- writer (tests and export)

namespace {

Status write_plane_image(const std::string& path, const std::vector<unsigned char>& rgb, int width, int height,
                         const std::string& ext);

}  // namespace

Status write_relight(const std::string& folder, const Rti& rti, const std::string& image_format) {
  STRATA_TRY(rti.validate());
  if (rti.color == RtiColor::lum) return Status::invalid("relight writer: a luminance-only RTI has no relight form");
  if (image_format != "jpg" && image_format != "png")
    return Status::invalid("relight writer: image format must be 'jpg' or 'png'");
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) return Status::io("cannot create folder '" + folder + "': " + ec.message());
  const bool lrgb = rti.color == RtiColor::lrgb;
  const int terms = rti.terms;
  const int nplanes = lrgb ? 3 + terms : 3 * terms;
  const std::size_t pixels = rti.pixel_count();
  // plane p's value at pixel i
  auto value = [&](int p, std::size_t i) -> float {
    if (lrgb && p < 3) return rti.rgb[i * 3 + p];
    const int plane_term = lrgb ? p - 3 : p / 3;
    const int channel = lrgb ? 0 : p % 3;
    const int term = rti.basis == RtiBasis::ptm ? relight_to_ptm[plane_term] : plane_term;
    return rti.pixel(i)[channel * terms + term];
  };
  std::vector<double> scale(nplanes, 1.0), bias(nplanes, 0.0);
  for (int p = 0; p < nplanes; ++p) {
    if (lrgb && p < 3) continue;  // colour planes are stored as plain bytes
    double lo = 1e30, hi = -1e30;
    for (std::size_t i = 0; i < pixels; ++i) {
      lo = std::fmin(lo, value(p, i));
      hi = std::fmax(hi, value(p, i));
    }
    // value = (byte / 255 - bias) * scale; bytes 0..255 span [lo, hi]
    scale[p] = hi > lo ? hi - lo : 1.0;
    bias[p] = -lo / scale[p];
  }
  const int images = (nplanes + 2) / 3;
  std::vector<unsigned char> rgb(pixels * 3);
  for (int image = 0; image < images; ++image) {
    std::fill(rgb.begin(), rgb.end(), 0);
    for (int c = 0; c < 3; ++c) {
      const int p = image * 3 + c;
      if (p >= nplanes) break;
      for (std::size_t i = 0; i < pixels; ++i) {
        double b = lrgb && p < 3 ? value(p, i) * 255.0 : (value(p, i) / scale[p] + bias[p]) * 255.0;
        b = std::round(b);
        rgb[i * 3 + c] = static_cast<unsigned char>(b < 0 ? 0 : (b > 255 ? 255 : b));
      }
    }
    STRATA_TRY(write_plane_image((fs::path(folder) / ("plane_" + std::to_string(image) + "." + image_format)).string(),
                                 rgb, rti.width, rti.height, image_format));
  }
  nlohmann::ordered_json info;  // relight's own key order
  info["width"] = rti.width;
  info["height"] = rti.height;
  info["format"] = image_format;
  info["type"] = rti.basis == RtiBasis::ptm ? "ptm" : "hsh";
  info["colorspace"] = lrgb ? "lrgb" : "rgb";
  info["nplanes"] = nplanes;
  info["quality"] = 100;
  info["materials"] = {{{"range", std::vector<double>(nplanes, 1.0)}, {"scale", scale}, {"bias", bias}}};
  const std::string json = info.dump(2) + "\n";  // locale-proof, round-trip exact numbers
  std::ofstream f(fs::path(folder) / "info.json", std::ios::binary);
  if (!(f << json)) return Status::io("cannot write '" + (fs::path(folder) / "info.json").string() + "'");
  return {};
}

}  // namespace strata

// the plane image writer needs OpenImageIO directly: 3-channel 8-bit JPEG without chroma subsampling
#include <OpenImageIO/imageio.h>

namespace strata {
namespace {

Status write_plane_image(const std::string& path, const std::vector<unsigned char>& rgb, int width, int height,
                         const std::string& ext) {
  auto out = OIIO::ImageOutput::create(path);
  if (!out) return Status::io("cannot write '" + path + "': no writer for ." + ext);
  OIIO::ImageSpec spec(width, height, 3, OIIO::TypeDesc::UINT8);
  if (ext == "jpg") {
    spec.attribute("Compression", "jpeg:100");
    spec.attribute("jpeg:subsampling", "4:4:4");
  }
  // rows bottom first in memory: write from the top row with a negative stride
  const OIIO::stride_t row = static_cast<OIIO::stride_t>(width) * 3;
  const unsigned char* top = rgb.data() + static_cast<std::size_t>(height - 1) * row;
  const bool ok = out->open(path, spec) && out->write_image(OIIO::TypeDesc::UINT8, top, 3, -row);
  const bool closed = out->close();
  if (!ok || !closed) return Status::io("cannot write '" + path + "': " + out->geterror());
  return {};
}

}  // namespace
}  // namespace strata
