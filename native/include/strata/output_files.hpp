// Strata core: writing a set of files all or nothing (the print export, the section exports).
//
// Every file is written under a temporary name in its target folder; commit() renames them all
// at the end. When anything fails before that (a bad input, a full disk, a read-only folder, Esc)
// the temporaries are removed, a folder the call created is removed again, and the folder is left
// as it was. Errors name the path and, for the usual causes, say why in words.
#pragma once

#include <string>
#include <vector>

#include "strata/status.hpp"

namespace strata {

// "dir/name" (no doubled slash)
std::string join_path(const std::string& dir, const std::string& name);

// the Status for a failed write of `path` with errno `error` ("the disk is full", "the folder is
// not writable")
Status write_error(const std::string& path, int error);

// the whole of `size` bytes into `path`, every error checked (a full disk shows up in fwrite or
// fclose, not in fopen)
Status write_file(const std::string& path, const void* data, std::size_t size);

// makes `dir` (and missing parents, like mkdir -p) and checks that it is writable with a probe
// file; `created` says whether the last folder of the path was made here
Status prepare_output_directory(const std::string& dir, bool& created);

// the temporaries of one call and their final names; removes what it made unless committed, and
// the folder too when prepare() created it and nothing was committed
class OutputFiles {
public:
  explicit OutputFiles(std::string directory) : directory_(std::move(directory)) {}
  ~OutputFiles();
  OutputFiles(const OutputFiles&) = delete;
  OutputFiles& operator=(const OutputFiles&) = delete;

  // prepare_output_directory for this set's folder
  Status prepare();
  // the temporary path of a file that becomes `final_name` on commit (keep = false: a scratch
  // file, removed in any case)
  std::string add(const std::string& final_name, bool keep = true);
  // renames every kept temporary; on a failure, the files renamed so far are removed again
  Status commit();
  // removes the temporaries now (the destructor does it too)
  void discard();

private:
  struct Entry {
    std::string temp, final_name;
    bool keep;
  };
  std::string directory_;
  std::vector<Entry> entries_;
  bool committed_ = false;
  bool created_ = false;
};

}  // namespace strata
