// Strata core: the one way native code runs work on several threads, and turns running out of
// memory into an error instead of an abort.
//
// Every entry point runs inside Blender's process: an exception that leaves a worker thread calls
// std::terminate and takes the user's unsaved scene with it. So no exception ever leaves a worker
// started here: each item runs inside guarded(), which turns std::bad_alloc into
// Status::memory("out of memory while <what>: <size> needed") (the size where the allocation
// said it, see OutOfMemory) and any other exception into an internal error naming <what>. When
// the system refuses to start a thread (a process limit, an address-space limit that leaves no
// room for its stack), the work runs on the threads that did start, at least the caller's.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <limits>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include "strata/progress.hpp"
#include "strata/status.hpp"

namespace strata {

// std::bad_alloc that knows how many bytes were asked for (large buffers throw it)
class OutOfMemory : public std::bad_alloc {
 public:
  explicit OutOfMemory(std::size_t bytes) : bytes_(bytes) {}
  std::size_t bytes() const { return bytes_; }
  const char* what() const noexcept override { return "out of memory"; }

 private:
  std::size_t bytes_;
};

// "1.5 GB", "820 MB", "12 kB": sizes in messages (decimal units, as file managers show them)
std::string format_bytes(std::size_t bytes);

// how many threads a call uses: `requested` when > 0, else one per core
int worker_threads(int requested);

// the memory a single call may plan to hold at once: half the physical memory, and half the
// address-space limit (RLIMIT_AS) when the process has one; used by callers whose storage grows
// with the data (the A-buffer's fragment lists) to refuse early with a clear message
std::size_t memory_budget();

// the Status for the exception being handled (call it only inside a catch block)
Status status_from_exception(const char* what) noexcept;

// runs body() and returns its Status; an exception becomes a failed Status naming `what`
template <class Body>
Status guarded(const char* what, Body&& body) noexcept {
  try {
    return body();
  } catch (...) {
    return status_from_exception(what);
  }
}

// runs worker(0) on the calling thread and offers worker(1 .. threads-1) to the core's pool
// (one thread per core besides the callers, started on first use and kept), then waits for the
// pool threads that joined. A worker number may never run (the pool is busy with another call,
// or smaller: the system refused threads), so `worker` must take its items from a shared
// counter; the caller's own worker(0) always runs, so nested calls cannot deadlock. `worker`
// must not throw: wrap what it runs in guarded(). Returns the number of worker slots offered + 1.
int run_workers(int threads, const std::function<void(int worker)>& worker) noexcept;

// starts the pool's threads now (the module does it when Python imports it, while memory is
// there) rather than on the first parallel call
void start_workers() noexcept;

// allocates the calling thread's lazily made runtime state (the C++ exception globals,
// OpenImageIO's error string) while memory is still there: called by every pool thread when it
// starts and by every entry point of the binding, so that out of memory later is an exception
// we catch and not an abort in the dynamic loader
void prepare_thread() noexcept;

// task(item, worker) for every item in [0, count) on up to `threads` threads (see worker_threads).
// After a failure or a cancel the workers stop at their next item; the failure of the lowest item
// wins, so the message does not depend on timing. Progress goes from `from` to `to` as items finish.
Status parallel_for(const char* what, std::size_t count, int threads,
                    const std::function<Status(std::size_t item, int worker)>& task,
                    Progress* progress = nullptr, double from = 0.0, double to = 1.0);

// v.resize(n), throwing OutOfMemory with the size when the allocation fails
template <class Vector>
void resize_or_throw(Vector& v, std::size_t n) {
  try {
    v.resize(n);
  } catch (const std::bad_alloc&) {
    throw OutOfMemory(n * sizeof(typename Vector::value_type));
  } catch (const std::length_error&) {
    throw OutOfMemory(std::numeric_limits<std::size_t>::max());
  }
}

// bytes a call has planned to hold against a budget (memory_budget() by default), shared by its
// workers: reserve() says false instead of letting the allocation fail later
class MemoryBudget {
 public:
  explicit MemoryBudget(std::size_t budget = memory_budget()) : budget_(budget) {}
  bool reserve(std::size_t bytes) {
    const std::size_t before = used_.fetch_add(bytes);
    if (before + bytes <= budget_ && before + bytes >= before) return true;
    used_.fetch_sub(bytes);
    return false;
  }
  void release(std::size_t bytes) { used_.fetch_sub(bytes); }
  std::size_t budget() const { return budget_; }

 private:
  std::size_t budget_;
  std::atomic<std::size_t> used_{0};
};

}  // namespace strata
