// Shared pieces of the CPython binding (limited API 3.11).
//
// Error convention: helpers return -1 (or false/null) with a Python exception set; entry
// points return NULL. Every buffer, dtype, length and index is checked here before the core
// sees it, and every core Status becomes strata.Error, so nothing native escapes into Blender.
#pragma once

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <cstdint>
#include <exception>
#include <functional>
#include <new>
#include <string>
#include <vector>

#include "arguments.hpp"
#include "strata/image.hpp"
#include "strata/mesh.hpp"
#include "strata/progress.hpp"
#include "strata/status.hpp"
#include "strata/workers.hpp"

namespace strata::py {

struct ModuleState {
  PyObject* error = nullptr;        // strata.Error (a ValueError)
  PyObject* cancelled = nullptr;    // strata.Cancelled (an Error)
  PyObject* progress_type = nullptr;  // strata.Progress
};
ModuleState* state(PyObject* module);

// the Python object behind strata.Progress
struct ProgressObject {
  PyObject_HEAD
  strata::Progress progress;
};

// sets strata.Error (or strata.Cancelled / MemoryError-flavoured strata.Error) from a Status
void raise_status(PyObject* module, const strata::Status& status);
// sets strata.Error with a message
void raise_error(PyObject* module, const std::string& message);

enum class Element { float32, int32, uint8 };

// a borrowed, C-contiguous, typed view of a buffer-protocol object (array.array, bytearray,
// memoryview, numpy). Raw byte buffers ('B') are read as native float32/int32. Unaligned data
// is copied once so the core can read it directly.
class Buffer {
public:
  Buffer() = default;
  Buffer(const Buffer&) = delete;
  Buffer& operator=(const Buffer&) = delete;
  Buffer(Buffer&& other) noexcept;
  Buffer& operator=(Buffer&& other) noexcept;
  ~Buffer();

  // components: items per element (3 for xyz); the item count must be a multiple of it and a
  // 2-D buffer must have shape (n, components). Returns false with ValueError naming `name`.
  bool acquire(PyObject* module, PyObject* object, const char* name, Element element, int components,
               bool writable = false);
  bool empty() const { return count_ == 0; }
  std::size_t count() const { return count_; }  // elements (items / components)
  std::size_t items() const { return count_ * static_cast<std::size_t>(components_); }
  const float* floats() const { return static_cast<const float*>(data_); }
  const int32_t* ints() const { return static_cast<const int32_t*>(data_); }
  const uint8_t* bytes() const { return static_cast<const uint8_t*>(data_); }
  void* data() const { return data_; }
  bool held() const { return held_; }

private:
  void release();
  Py_buffer view_{};
  bool held_ = false;
  void* data_ = nullptr;
  std::vector<unsigned char> aligned_copy_;
  std::size_t count_ = 0;
  int components_ = 1;
};

// a mesh parsed from a mapping with the keys of strata::MeshView (see native/include/strata/mesh.hpp):
// positions, tri_vertices (required), tri_loops, loop_uvs, loop_normals, loop_tangents,
// tri_materials, material_count (optional). Unknown keys are refused by name.
struct MeshBuffers {
  Buffer positions, tri_vertices, tri_loops, loop_uvs, loop_normals, loop_tangents, tri_materials;
  strata::MeshView view;
};
// `what` is the argument's path ("layers[2] ('Core').mesh"); empty when the mesh arrays are the
// call's own arguments (mesh_check), whose messages then name them alone ("positions: ...")
bool parse_mesh(PyObject* module, PyObject* mapping, const std::string& what, MeshBuffers& out);

// an image as Python holds it: (pixels, width, height[, srgb]) with pixels float32 RGBA, bottom
// row first (Image.pixels). The size is checked against the image limits before the buffer;
// the 4th item (srgb) only when `with_srgb`. out.rgba points into `pixels`.
bool read_image_tuple(PyObject* module, PyObject* value, const std::string& path, bool with_srgb, Buffer& pixels,
                      strata::ImageView& out);

// optional `progress` argument: None or a strata.Progress. Returns false with TypeError.
bool parse_progress(PyObject* module, PyObject* object, strata::Progress** out);

// runs `work` with the GIL released; `progress_object` (may be null) is kept alive meanwhile
strata::Status run_without_gil(PyObject* progress_object, const std::function<strata::Status()>& work);

// dict helpers that return false with an exception set
bool set_item(PyObject* dict, const char* key, PyObject* value);  // steals value
PyObject* float_tuple(const float* values, int count);
// a list of str from UTF-8 strings (an invalid byte becomes U+FFFD, never an error)
PyObject* string_list(const std::vector<std::string>& items);
// a copy of `bytes` bytes as an array.array of `typecode` ("f" float32, "i" int32, "B" uint8):
// Blender's foreach_set (3.4 refuses memoryviews), numpy.frombuffer and struct all accept it
PyObject* typed_array(const void* data, std::size_t bytes, const char* typecode);
template <class T>
PyObject* vector_array(const std::vector<T>& values, const char* typecode) {
  return typed_array(values.data(), values.size() * sizeof(T), typecode);
}

// runs an entry point's body; a C++ exception (bad_alloc from a vector, say) becomes
// strata.Error instead of terminating Blender
template <class F>
PyObject* guarded(PyObject* module, F&& body) {
  strata::prepare_thread();
  try {
    return body();
  } catch (const std::bad_alloc&) {  // the core's calls return their own; this is the binding's
    raise_status(module, strata::status_from_exception("reading the arguments or building the result"));
  } catch (const std::exception& e) {
    raise_error(module, std::string("internal error: ") + e.what());
  } catch (...) {
    raise_error(module, "internal error: unknown exception");
  }
  return nullptr;
}

// each area of the binding adds its functions to the module
int add_mesh_functions(PyObject* module);
int add_rti_functions(PyObject* module);
int add_volume_functions(PyObject* module);
int add_render_functions(PyObject* module);
int add_sample_functions(PyObject* module);
int add_validate_functions(PyObject* module);
int add_viewport_functions(PyObject* module);
int add_export_functions(PyObject* module);
int add_measure_functions(PyObject* module);
int add_section_functions(PyObject* module);

}  // namespace strata::py
