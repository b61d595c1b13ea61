// Reading the arguments of an entry point: the one way every binding file does it.
//
// Every reader takes the argument's path as a script wrote it ("layers[2] ('Core').mesh.positions",
// "view_matrix[3]") and, on bad input, sets strata.Error "<path>: <what it must be>, got <what it
// was>" and returns false. The rules are the same everywhere:
//   numbers   finite: NaN and infinity are refused (a NaN factor or vertex poisons a whole result)
//   integers  whole numbers within the range the caller gives, from the table in docs/hardening.md
//   booleans  True or False (or 0 / 1)
//   paths     str or os.PathLike (bytes too), as open() takes them
//   choices   one of a list of str, named in the message
//   matrices  16 numbers row by row, 4 rows of 4 (a mathutils.Matrix), or a float32 buffer of 16
//   dicts     unknown keys are refused by name; None counts as absent
#pragma once

#define PY_SSIZE_T_CLEAN
#include <Python.h>

#include <cstddef>
#include <initializer_list>
#include <limits>
#include <string>

namespace strata::py {

// "layers" + 2 + "Core" -> "layers[2] ('Core')"; the name is left out when empty
std::string item_path(const std::string& path, std::size_t index, const std::string& name = {});
// the path of a list's item that is a dict with a 'name': "layers[2] ('Core')" (the name only when
// it is a str), so every message about the item says which one it is
std::string named_item_path(const std::string& path, std::size_t index, PyObject* item);
// "layers[2] ('Core')" + "mesh" -> "layers[2] ('Core').mesh"
std::string key_path(const std::string& path, const char* key);

// what a value is, for messages: "a str", "None", "a float (nan)"
std::string describe(PyObject* value);

// sets strata.Error "<path>: <problem>" and returns false
bool fail(PyObject* module, const std::string& path, const std::string& problem);

constexpr double unbounded = std::numeric_limits<double>::infinity();

bool read_number(PyObject* module, PyObject* value, const std::string& path, double& out, double min = -unbounded,
                 double max = unbounded);
bool read_float(PyObject* module, PyObject* value, const std::string& path, float& out, double min = -unbounded,
                double max = unbounded);
bool read_integer(PyObject* module, PyObject* value, const std::string& path, long long& out, long long min,
                  long long max);
template <class Int>
bool read_int(PyObject* module, PyObject* value, const std::string& path, Int& out, long long min, long long max) {
  long long v = 0;
  if (!read_integer(module, value, path, v, min, max)) return false;
  out = static_cast<Int>(v);
  return true;
}
bool read_bool(PyObject* module, PyObject* value, const std::string& path, bool& out);
bool read_string(PyObject* module, PyObject* value, const std::string& path, std::string& out);
bool read_path(PyObject* module, PyObject* value, const std::string& path, std::string& out);
// out: the index of the value in `choices`
bool read_choice(PyObject* module, PyObject* value, const std::string& path, std::initializer_list<const char*> choices,
                 int& out);
// min_count to max_count finite numbers from a sequence into out[]; count: how many there were
bool read_numbers(PyObject* module, PyObject* value, const std::string& path, float* out, std::size_t min_count,
                  std::size_t max_count, std::size_t* count = nullptr);
bool read_matrix(PyObject* module, PyObject* value, const std::string& path, float out[16]);
// a list or tuple: its length, refused over max_count
bool read_list(PyObject* module, PyObject* value, const std::string& path, std::size_t max_count, std::size_t& count,
               const char* of_what);

// a dict argument. open() refuses a non-dict and unknown keys (listing the known ones); get()
// is the borrowed value of a key, or null when it is absent or None.
class DictArgument {
public:
  bool open(PyObject* module, PyObject* value, const std::string& path, std::initializer_list<const char*> keys);
  PyObject* get(const char* key) const;
  // get(key), or strata.Error "<path>.<key>: is required" and null
  PyObject* require(const char* key) const;
  std::string path(const char* key) const { return key_path(path_, key); }
  const std::string& path() const { return path_; }

private:
  PyObject* module_ = nullptr;
  PyObject* dict_ = nullptr;
  std::string path_;
};

}  // namespace strata::py
