// _strata.render, _strata.write_render and _strata.read_image_bytes: the native multi-layer
// renderer for Python, and the image files it reads and writes.
#include <memory>

#include "binding.hpp"
#include "strata/image_io.hpp"
#include "strata/render.hpp"

namespace strata::py {
namespace {

PyDoc_STRVAR(render_doc,
             "render(layers, view_matrix, projection_matrix, width, height, *, mode='LAYERS', shading='PBR',\n"
             "       v_alpha=0.5, path='PER_LAYER', diagnostics=False, blend_opacity=None, threads=0,\n"
             "       progress=None, section=None) -> dict\n--\n\n"
             "Render the layer view (the paper's multi-layer renderer) on the CPU.\n\n"
             "layers: list, outermost first, of dicts {'mesh': <mesh dict as for parse_mesh: positions,\n"
             "  tri_vertices, ... in world space>, 'materials': [material dict, ...] (indexed by\n"
             "  tri_materials; empty: a grey default), 'highlight': bool, 'tint': (r, g, b) or None,\n"
             "  'tint_strength': float, 'name': str}. Only 'mesh' is required.\n"
             "material dict: 'base_color', 'normal', 'roughness', 'metallic', 'occlusion': each None or\n"
             "  (pixels, width, height[, srgb]) with pixels float32 RGBA, bottom row first (Image.pixels),\n"
             "  or the width * height * 4 bytes of an 8-bit image (read_image_bytes; byte b is b / 255);\n"
             "  srgb defaults to True for base_color and False for the data maps. Factors:\n"
             "  'base_color_factor' (r, g, b[, a]) linear, 'normal_strength', 'roughness_factor',\n"
             "  'metallic_factor' (maps are multiplied by their factor); 'roughness_channel',\n"
             "  'metallic_channel', 'occlusion_channel' 0-3 pick one channel of the image. 'name',\n"
             "  'height' and 'height_strength' are accepted and ignored.\n"
             "A layer's optional 'rti' relights it from an RTI: {'planes': [float32 RGBA pixels, ...] (the\n"
             "  coefficient maps rti_bake(coefficients=True) returns, in the layer's UV space), 'width',\n"
             "  'height', 'basis' ('PTM'|'HSH'), 'color' ('RGB'|'LRGB'|'LUM'), 'terms', 'light' (x, y, z in\n"
             "  the RTI frame), 'mode' ('STANDARD'|'SPECULAR'|'DIFFUSE_GAIN'|'NORMALS'), 'kd', 'ks',\n"
             "  'exponent', 'gain'}: where the RTI saw the surface its relit colour replaces the PBR one\n"
             "  (shading 'NORMAL' and 'PBR').\n"
             "view_matrix, projection_matrix: 16 float32 each, row-major as mathutils rows; OpenGL clip\n"
             "  conventions. Camera: calc_matrix_camera(...) and matrix_world.inverted(); 3D View:\n"
             "  region_3d.window_matrix and region_3d.view_matrix.\n"
             "mode: 'LAYERS' (the selection rule) or 'ALPHA_BLEND' (every fragment blended in submission\n"
             "  order, opacity = the layer's weight, or blend_opacity when given). shading: 'GEOMETRY',\n"
             "  'NORMAL' or 'PBR'. path: 'PER_LAYER' (fast) or 'ABUFFER' (per-pixel fragment lists, the\n"
             "  reference); both give the same image. threads: 0 = all cores.\n"
             "section: None, or a world-space plane (a, b, c, d): the side a x + b y + c z + d > 0 is sawn\n"
             "  off. What is left is drawn; where a layer's nearest remaining fragment faces away, the\n"
             "  pixel shows the cut: the tint of the innermost such layer, lit flat (docs/section.md).\n"
             "  Alpha blending shows the clipped shells.\n\n"
             "Returns {'width', 'height', 'pixels': memoryview of float32 RGBA, sRGB, straight alpha,\n"
             "bottom row first (Image.pixels.foreach_set takes it)}, and with diagnostics=True also\n"
             "'fragment_count' (uint32 per pixel), 'front_layer' (int32 per pixel, -1 = none),\n"
             "'layer_depth' (float32, layer-major, window depth 0..1, 1 = none) and 'fragments' (total).\n"
             "Runs without the GIL; with progress= a strata.Progress, cancel() makes it raise\n"
             "strata.Cancelled. Bad input raises strata.Error naming the argument by its path (e.g.\n"
             "\"layers[2] ('Core').materials[0].base_color[1]: ...\"); NaN vertices are refused before rendering.");

PyDoc_STRVAR(read_image_bytes_doc,
             "read_image_bytes(filepath) -> (pixels, width, height) or None\n--\n\n"
             "Read an image file of 8 bits a channel (PNG, JPEG, TGA, BMP, TIFF, ... through OpenImageIO)\n"
             "as its bytes: pixels is a bytearray of width * height * 4 bytes, RGBA, bottom row first\n"
             "(grey spread to rgb, alpha 255 where the file has none), the bytes Blender holds for the\n"
             "same file. render and export_print take (pixels, width, height[, srgb]) with these bytes\n"
             "wherever they take Image.pixels, at a quarter of the memory. None: the file holds another\n"
             "depth (16-bit, float); read it through Blender then. A file that cannot be read raises\n"
             "strata.Error. Runs without the GIL.");

PyDoc_STRVAR(write_render_doc,
             "write_render(filepath, pixels, width, height) -> None\n--\n\n"
             "Write a render result (float32 RGBA, sRGB, straight alpha, bottom row first) to a .png\n"
             "(8 bits per channel) or .exr (half float, converted to linear light) through OpenImageIO.");

// all the Python-owned buffers the LayerViews point into, alive until the render returns
struct Inputs {
  std::vector<std::unique_ptr<MeshBuffers>> meshes;
  std::vector<std::unique_ptr<Buffer>> images;
  std::vector<LayerView> layers;
};

// (pixels, width, height[, srgb]) -> ImageView over a held buffer
bool parse_image(PyObject* module, const DictArgument& dict, const char* key, bool default_srgb, Inputs& inputs,
                 ImageView& out) {
  out = ImageView{nullptr, 0, 0, default_srgb};
  PyObject* item = dict.get(key);
  if (!item) return true;
  auto buffer = std::make_unique<Buffer>();
  if (!read_image_tuple(module, item, dict.path(key), /*with_srgb=*/true, *buffer, out)) return false;
  inputs.images.push_back(std::move(buffer));
  return true;
}

// an optional number of `dict` into out (left as it is when absent)
bool optional_float(PyObject* module, const DictArgument& dict, const char* key, float& out,
                    double min = -unbounded, double max = unbounded) {
  PyObject* item = dict.get(key);
  return !item || read_float(module, item, dict.path(key), out, min, max);
}

bool optional_channel(PyObject* module, const DictArgument& dict, const char* key, int& out) {
  PyObject* item = dict.get(key);
  return !item || read_int(module, item, dict.path(key), out, 0, max_channel);
}

bool optional_numbers(PyObject* module, const DictArgument& dict, const char* key, float* out, std::size_t min_count,
                      std::size_t max_count) {
  PyObject* item = dict.get(key);
  return !item || read_numbers(module, item, dict.path(key), out, min_count, max_count);
}

bool parse_material(PyObject* module, PyObject* value, const std::string& path, Inputs& inputs, MaterialView& m) {
  DictArgument dict;
  if (!dict.open(module, value, path,
                 {"name", "base_color", "base_color_factor", "normal", "normal_strength", "roughness",
                  "roughness_factor", "roughness_channel", "metallic", "metallic_factor", "metallic_channel",
                  "occlusion", "occlusion_channel", "height", "height_strength"}))
    return false;
  return parse_image(module, dict, "base_color", true, inputs, m.base_color) &&
         optional_numbers(module, dict, "base_color_factor", m.base_color_factor, 3, 4) &&
         parse_image(module, dict, "normal", false, inputs, m.normal) &&
         optional_float(module, dict, "normal_strength", m.normal_strength) &&
         parse_image(module, dict, "roughness", false, inputs, m.roughness) &&
         optional_float(module, dict, "roughness_factor", m.roughness_factor) &&
         optional_channel(module, dict, "roughness_channel", m.roughness_channel) &&
         parse_image(module, dict, "metallic", false, inputs, m.metallic) &&
         optional_float(module, dict, "metallic_factor", m.metallic_factor) &&
         optional_channel(module, dict, "metallic_channel", m.metallic_channel) &&
         parse_image(module, dict, "occlusion", false, inputs, m.occlusion) &&
         optional_channel(module, dict, "occlusion_channel", m.occlusion_channel);
}

// the optional 'rti' of a layer: {'planes': [pixels, ...], 'width', 'height', 'basis', 'color',
// 'terms', 'light', 'mode', 'kd', 'ks', 'exponent', 'gain'} (see render's docstring)
bool parse_rti_view(PyObject* module, PyObject* value, const std::string& path, Inputs& inputs, RtiView& rti) {
  DictArgument dict;
  if (!dict.open(module, value, path,
                 {"planes", "width", "height", "basis", "color", "terms", "light", "mode", "kd", "ks", "exponent",
                  "gain"}))
    return false;
  int basis = 0, color = 0, mode = 0, width = 0, height = 0, terms = 0;
  RelightParams params;
  PyObject *basis_item = dict.require("basis"), *color_item = basis_item ? dict.require("color") : nullptr;
  PyObject *width_item = color_item ? dict.require("width") : nullptr,
           *height_item = width_item ? dict.require("height") : nullptr,
           *terms_item = height_item ? dict.require("terms") : nullptr;
  if (!terms_item) return false;
  if (!read_choice(module, basis_item, dict.path("basis"), {"PTM", "HSH"}, basis) ||
      !read_choice(module, color_item, dict.path("color"), {"RGB", "LRGB", "LUM"}, color) ||
      (dict.get("mode") && !read_choice(module, dict.get("mode"), dict.path("mode"),
                                        {"STANDARD", "SPECULAR", "DIFFUSE_GAIN", "NORMALS"}, mode)) ||
      !read_int(module, width_item, dict.path("width"), width, 1, max_image_side) ||
      !read_int(module, height_item, dict.path("height"), height, 1, max_image_side) ||
      !read_int(module, terms_item, dict.path("terms"), terms, 1, max_rti_planes * 3) ||
      !optional_numbers(module, dict, "light", params.light.data(), 3, 3) ||
      !optional_float(module, dict, "kd", params.kd) || !optional_float(module, dict, "ks", params.ks) ||
      !optional_float(module, dict, "exponent", params.exponent) || !optional_float(module, dict, "gain", params.gain))
    return false;
  static const RelightMode modes[] = {RelightMode::standard, RelightMode::specular_enhancement,
                                      RelightMode::diffuse_gain, RelightMode::normals};
  params.mode = modes[mode];
  const RtiBasis b = basis == 0 ? RtiBasis::ptm : RtiBasis::hsh;
  const RtiColor c = color == 0 ? RtiColor::rgb : (color == 1 ? RtiColor::lrgb : RtiColor::lum);
  if (b == RtiBasis::ptm ? terms != 6 : (terms != 4 && terms != 9))
    return fail(module, dict.path("terms"), std::to_string(terms) + " does not fit the basis (PTM: 6, HSH: 4 or 9)");
  PyObject* planes = dict.require("planes");
  std::size_t count = 0;
  if (!planes || !read_list(module, planes, dict.path("planes"), max_rti_planes, count, "float32 RGBA pixel buffers"))
    return false;
  const int needed = rti_coefficient_planes(c, terms);
  if (count != std::size_t(needed))
    return fail(module, dict.path("planes"),
                "holds " + std::to_string(count) + " planes; this RTI needs " + std::to_string(needed));
  for (std::size_t i = 0; i < count; ++i) {
    PyObject* plane = PySequence_GetItem(planes, Py_ssize_t(i));
    if (!plane) return false;
    auto buffer = std::make_unique<Buffer>();
    const std::string name = item_path(dict.path("planes"), i);
    const bool ok = buffer->acquire(module, plane, name.c_str(), Element::float32, 4);
    Py_DECREF(plane);
    if (!ok) return false;
    const std::size_t expected = std::size_t(width) * std::size_t(height);
    if (buffer->count() != expected)
      return fail(module, name, "holds " + std::to_string(buffer->count()) + " RGBA pixels but " +
                                    std::to_string(width) + " x " + std::to_string(height) + " needs " +
                                    std::to_string(expected));
    rti.planes[i] = buffer->floats();
    inputs.images.push_back(std::move(buffer));
  }
  rti.plane_count = needed;
  rti.width = width;
  rti.height = height;
  rti.setup = rti_relight_setup(b, c, terms, params);
  return true;
}

bool parse_layer(PyObject* module, PyObject* value, std::size_t index, Inputs& inputs, LayerView& layer) {
  DictArgument dict;
  if (!dict.open(module, value, named_item_path("layers", index, value),
                 {"mesh", "materials", "highlight", "tint", "tint_strength", "name", "rti"}))
    return false;
  if (PyObject* rti = dict.get("rti"))
    if (!parse_rti_view(module, rti, dict.path("rti"), inputs, layer.rti)) return false;
  if (PyObject* name = dict.get("name"))
    if (!read_string(module, name, dict.path("name"), layer.name)) return false;
  PyObject* mesh = dict.require("mesh");
  if (!mesh) return false;
  auto buffers = std::make_unique<MeshBuffers>();
  if (!parse_mesh(module, mesh, dict.path("mesh"), *buffers)) return false;
  layer.mesh = buffers->view;
  inputs.meshes.push_back(std::move(buffers));
  if (PyObject* materials = dict.get("materials")) {
    std::size_t n = 0;
    if (!read_list(module, materials, dict.path("materials"), std::size_t(max_materials), n, "material dicts"))
      return false;
    layer.materials.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      PyObject* m = PySequence_GetItem(materials, Py_ssize_t(i));
      if (!m) return false;
      const bool ok = parse_material(module, m, item_path(dict.path("materials"), i), inputs, layer.materials[i]);
      Py_DECREF(m);
      if (!ok) return false;
    }
  }
  if (PyObject* highlight = dict.get("highlight"))
    if (!read_bool(module, highlight, dict.path("highlight"), layer.highlight)) return false;
  if (dict.get("tint")) {
    layer.has_tint = true;
    if (!optional_numbers(module, dict, "tint", layer.tint, 3, 3)) return false;
  }
  return optional_float(module, dict, "tint_strength", layer.tint_strength);
}

// a memoryview of `bytes` bytes copied from data, cast to `format`
PyObject* typed_view(const void* data, std::size_t bytes, const char* format) {
  PyObject* raw = PyByteArray_FromStringAndSize(static_cast<const char*>(data), static_cast<Py_ssize_t>(bytes));
  if (!raw) return nullptr;
  PyObject* view = PyMemoryView_FromObject(raw);
  Py_DECREF(raw);
  if (!view) return nullptr;
  PyObject* cast = PyObject_CallMethod(view, "cast", "s", format);
  Py_DECREF(view);
  return cast;
}

PyObject* render(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"layers",  "view_matrix", "projection_matrix", "width",      "height",
                                     "mode",    "shading",     "v_alpha",           "path",       "diagnostics",
                                     "blend_opacity", "threads", "progress", "section", nullptr};
    PyObject *layers = nullptr, *view = nullptr, *projection = nullptr, *width = nullptr, *height = nullptr,
             *mode = nullptr, *shading = nullptr, *v_alpha = nullptr, *path = nullptr, *diagnostics = nullptr,
             *blend_opacity = Py_None, *threads = nullptr, *progress_object = Py_None, *section = Py_None;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOOOO|$OOOOOOOOO:render", const_cast<char**>(keywords), &layers,
                                     &view, &projection, &width, &height, &mode, &shading, &v_alpha, &path,
                                     &diagnostics, &blend_opacity, &threads, &progress_object, &section))
      return nullptr;
    RenderSettings settings;
    int choice = 0;
    if (mode && !read_choice(module, mode, "mode", {"LAYERS", "ALPHA_BLEND"}, choice)) return nullptr;
    settings.mode = static_cast<ViewMode>(choice);
    choice = 2;
    if (shading && !read_choice(module, shading, "shading", {"GEOMETRY", "NORMAL", "PBR"}, choice)) return nullptr;
    settings.shading = static_cast<ShadingMode>(choice);
    choice = 0;
    if (path && !read_choice(module, path, "path", {"PER_LAYER", "ABUFFER"}, choice)) return nullptr;
    settings.path = static_cast<RenderPath>(choice);
    if (!read_matrix(module, view, "view_matrix", settings.view) ||
        !read_matrix(module, projection, "projection_matrix", settings.projection) ||
        !read_int(module, width, "width", settings.width, 0, INT32_MAX) ||
        !read_int(module, height, "height", settings.height, 0, INT32_MAX) ||
        (v_alpha && !read_float(module, v_alpha, "v_alpha", settings.v_alpha, 0.0, 1.0)) ||
        (diagnostics && !read_bool(module, diagnostics, "diagnostics", settings.diagnostics)) ||
        (threads && !read_int(module, threads, "threads", settings.threads, 0, max_threads)))
      return nullptr;
    if (blend_opacity != Py_None) {
      float b = 0.0f;
      if (!read_float(module, blend_opacity, "blend_opacity", b, 0.0, 1.0)) return nullptr;
      settings.blend_opacity = b;
    }
    if (section != Py_None) {
      if (!read_numbers(module, section, "section", settings.section, 4, 4)) return nullptr;
      if (settings.section[0] == 0.0f && settings.section[1] == 0.0f && settings.section[2] == 0.0f) {
        fail(module, "section", "must be a plane (a, b, c, d) with a non-zero normal (a, b, c), got " + describe(section));
        return nullptr;
      }
      settings.has_section = true;
    }
    Progress* progress = nullptr;
    if (!parse_progress(module, progress_object, &progress)) return nullptr;

    std::size_t layer_count = 0;
    if (!read_list(module, layers, "layers", max_render_layers, layer_count, "layer dicts")) return nullptr;
    Inputs inputs;
    inputs.layers.resize(layer_count);
    for (std::size_t i = 0; i < layer_count; ++i) {
      PyObject* layer = PySequence_GetItem(layers, Py_ssize_t(i));
      if (!layer) return nullptr;
      const bool ok = parse_layer(module, layer, i, inputs, inputs.layers[i]);
      Py_DECREF(layer);
      if (!ok) return nullptr;
    }

    RenderResult result;
    const Status status = run_without_gil(progress_object == Py_None ? nullptr : progress_object,
                                          [&] { return strata::render(inputs.layers, settings, result, progress); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    PyObject* out = PyDict_New();
    if (!out) return nullptr;
    bool ok = set_item(out, "width", PyLong_FromLong(result.width)) &&
              set_item(out, "height", PyLong_FromLong(result.height)) &&
              set_item(out, "pixels", typed_view(result.rgba.data(), result.rgba.size() * sizeof(float), "f"));
    if (ok && settings.diagnostics)
      ok = set_item(out, "fragment_count",
                    typed_view(result.fragment_count.data(), result.fragment_count.size() * 4, "I")) &&
           set_item(out, "front_layer", typed_view(result.front_layer.data(), result.front_layer.size() * 4, "i")) &&
           set_item(out, "layer_depth", typed_view(result.layer_depth.data(), result.layer_depth.size() * 4, "f")) &&
           set_item(out, "fragments", PyLong_FromSize_t(result.fragments));
    if (!ok) {
      Py_DECREF(out);
      return nullptr;
    }
    return out;
  });
}

PyObject* write_render(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"filepath", "pixels", "width", "height", nullptr};
    PyObject *filepath = nullptr, *pixels = nullptr, *width_object = nullptr, *height_object = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "OOOO:write_render", const_cast<char**>(keywords), &filepath,
                                     &pixels, &width_object, &height_object))
      return nullptr;
    std::string path;
    int width = 0, height = 0;
    if (!read_path(module, filepath, "filepath", path) ||
        !read_int(module, width_object, "width", width, 0, INT32_MAX) ||
        !read_int(module, height_object, "height", height, 0, INT32_MAX))
      return nullptr;
    const Status size = check_image_size(width, height, "write_render size");
    if (!size.ok()) {
      raise_status(module, size);
      return nullptr;
    }
    Buffer buffer;
    if (!buffer.acquire(module, pixels, "pixels", Element::float32, 4)) return nullptr;
    if (buffer.count() != std::size_t(width) * std::size_t(height)) {
      fail(module, "pixels", "hold " + std::to_string(buffer.count()) + " RGBA pixels but " + std::to_string(width) +
                                 " x " + std::to_string(height) + " needs " +
                                 std::to_string(std::size_t(width) * std::size_t(height)));
      return nullptr;
    }
    const Status status =
        run_without_gil(nullptr, [&] { return write_render_image(path, buffer.floats(), width, height); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    Py_RETURN_NONE;
  });
}

PyObject* read_image_bytes(PyObject* module, PyObject* args, PyObject* kwargs) {
  return guarded(module, [&]() -> PyObject* {
    static const char* keywords[] = {"filepath", nullptr};
    PyObject* filepath = nullptr;
    if (!PyArg_ParseTupleAndKeywords(args, kwargs, "O:read_image_bytes", const_cast<char**>(keywords), &filepath))
      return nullptr;
    std::string path;
    if (!read_path(module, filepath, "filepath", path)) return nullptr;
    ImageFile header;
    Status status = run_without_gil(nullptr, [&] { return read_image_info(path, header); });
    if (!status.ok()) {
      raise_status(module, status);
      return nullptr;
    }
    if (header.is_float || header.bits_per_channel != 8) Py_RETURN_NONE;
    // the bytes go straight into the bytearray returned (no second copy of a 64 MB image)
    const std::size_t bytes = std::size_t(header.width) * std::size_t(header.height) * 4;
    PyObject* pixels = PyByteArray_FromStringAndSize(nullptr, static_cast<Py_ssize_t>(bytes));
    if (!pixels) return nullptr;
    uint8_t* out = reinterpret_cast<uint8_t*>(PyByteArray_AsString(pixels));
    status = run_without_gil(nullptr, [&] { return read_image_rgba8(path, header, out); });
    if (!status.ok()) {
      Py_DECREF(pixels);
      raise_status(module, status);
      return nullptr;
    }
    return Py_BuildValue("(Nii)", pixels, header.width, header.height);
  });
}

PyMethodDef render_methods[] = {
    {"render", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(render)), METH_VARARGS | METH_KEYWORDS,
     render_doc},
    {"write_render", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(write_render)),
     METH_VARARGS | METH_KEYWORDS, write_render_doc},
    {"read_image_bytes", reinterpret_cast<PyCFunction>(reinterpret_cast<void (*)()>(read_image_bytes)),
     METH_VARARGS | METH_KEYWORDS, read_image_bytes_doc},
    {nullptr, nullptr, 0, nullptr},
};

}  // namespace

int add_render_functions(PyObject* module) { return PyModule_AddFunctions(module, render_methods); }

}  // namespace strata::py
