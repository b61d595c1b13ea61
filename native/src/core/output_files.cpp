// Writing a set of files all or nothing: temporaries in the target folder, renamed at the end.
#include "strata/output_files.hpp"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

namespace strata {

std::string join_path(const std::string& dir, const std::string& name) {
  return dir.empty() || dir.back() == '/' ? dir + name : dir + "/" + name;
}

Status write_error(const std::string& path, int error) {
  std::string why = std::strerror(error);
  if (error == ENOSPC) why += " (the disk is full)";
  if (error == EACCES || error == EROFS || error == EPERM) why += " (the folder is not writable)";
  return Status::io("cannot write '" + path + "': " + why);
}

Status write_file(const std::string& path, const void* data, std::size_t size) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return write_error(path, errno);
  int error = 0;
  if (size && std::fwrite(data, 1, size, f) != size) error = errno ? errno : EIO;
  if (std::fflush(f) != 0 && !error) error = errno;
  if (std::fclose(f) != 0 && !error) error = errno;
  return error ? write_error(path, error) : Status{};
}

Status prepare_output_directory(const std::string& dir, bool& created) {
  created = false;
  struct stat st {};
  if (::stat(dir.c_str(), &st) == 0) {
    if (!S_ISDIR(st.st_mode)) return Status::io("export folder '" + dir + "' exists but is not a folder");
  } else {
    // create missing parents too (mkdir -p), remembering only the last one for clean-up
    std::string partial;
    std::size_t pos = 0;
    while (pos != std::string::npos) {
      pos = dir.find('/', pos + 1);
      partial = dir.substr(0, pos);
      if (partial.empty() || ::stat(partial.c_str(), &st) == 0) continue;
      if (::mkdir(partial.c_str(), 0777) != 0 && errno != EEXIST)
        return Status::io("cannot create the export folder '" + dir + "': " + std::strerror(errno));
      created = true;
    }
  }
  // a probe file tells "not writable" (a read-only mount, no permission) before any work is done
  const std::string probe = join_path(dir, ".strata-write-test-" + std::to_string(::getpid()));
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  if (!f) {
    const int error = errno;
    if (created) ::rmdir(dir.c_str());
    return Status::io("the export folder '" + dir + "' is not writable: " + std::strerror(error));
  }
  std::fclose(f);
  std::remove(probe.c_str());
  return {};
}

OutputFiles::~OutputFiles() {
  discard();
  if (created_ && !committed_) ::rmdir(directory_.c_str());  // only if empty
}

Status OutputFiles::prepare() { return prepare_output_directory(directory_, created_); }

std::string OutputFiles::add(const std::string& final_name, bool keep) {
  const std::string temp = join_path(directory_, "." + final_name + ".strata-tmp-" + std::to_string(::getpid()));
  entries_.push_back({temp, final_name, keep});
  return temp;
}

Status OutputFiles::commit() {
  std::vector<std::string> done;
  for (const Entry& e : entries_) {
    if (!e.keep) continue;
    const std::string final_path = join_path(directory_, e.final_name);
    if (std::rename(e.temp.c_str(), final_path.c_str()) != 0) {
      const Status s = write_error(final_path, errno);
      for (const std::string& d : done) std::remove(d.c_str());
      return s;
    }
    done.push_back(final_path);
  }
  committed_ = true;
  discard();
  return {};
}

void OutputFiles::discard() {
  for (const Entry& e : entries_)
    if (!committed_ || !e.keep) std::remove(e.temp.c_str());
  entries_.clear();
}

}  // namespace strata
