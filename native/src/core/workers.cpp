// The core's one worker pool (strata/workers.hpp): one set of threads for the whole process,
// joined by each call's own thread, every item guarded, refused threads tolerated.
#include "strata/workers.hpp"

#include "strata/image_io.hpp"

#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <cxxabi.h>
#include <deque>
#include <cstdio>
#include <mutex>
#include <system_error>
#include <thread>

#if defined(__unix__) || defined(__APPLE__)
#include <sys/resource.h>
#include <unistd.h>
#endif

namespace strata {

std::string format_bytes(std::size_t bytes) {
  if (bytes == std::numeric_limits<std::size_t>::max()) return "more than the address space";
  const char* units[] = {"bytes", "kB", "MB", "GB", "TB"};
  double value = double(bytes);
  int unit = 0;
  while (value >= 1000.0 && unit < 4) {
    value /= 1000.0;
    ++unit;
  }
  char text[32];
  if (unit == 0)
    std::snprintf(text, sizeof text, "%zu bytes", bytes);
  else
    std::snprintf(text, sizeof text, value < 10.0 ? "%.1f %s" : "%.0f %s", value, units[unit]);
  return text;
}

int worker_threads(int requested) {
  if (requested > 0) return requested;
  return std::max(1, int(std::thread::hardware_concurrency()));
}

std::size_t memory_budget() {
  std::size_t budget = std::numeric_limits<std::size_t>::max();
#if defined(__unix__) || defined(__APPLE__)
  const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
  if (pages > 0 && page > 0) budget = std::size_t(pages) * std::size_t(page) / 2;
  rlimit limit{};
  if (getrlimit(RLIMIT_AS, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY)
    budget = std::min<std::size_t>(budget, std::size_t(limit.rlim_cur) / 2);
#endif
  return budget;
}

Status status_from_exception(const char* what) noexcept {
  try {
    try {
      throw;
    } catch (const OutOfMemory& e) {
      return Status::memory(std::string("out of memory while ") + what + ": " + format_bytes(e.bytes()) + " needed");
    } catch (const std::bad_alloc&) {
      return Status::memory(std::string("out of memory while ") + what + " (an allocation failed)");
    } catch (const std::system_error& e) {
      return Status::io(std::string("the system refused a resource while ") + what + ": " + e.what());
    } catch (const std::exception& e) {
      return Status::invalid(std::string("internal error while ") + what + ": " + e.what());
    } catch (...) {
      return Status::invalid(std::string("internal error while ") + what);
    }
  } catch (...) {  // building the message itself ran out of memory
    return Status::memory("out of memory");
  }
}

namespace {

// A job offered to the pool: up to `slots` workers beside the caller's worker 0 may join it.
struct Job {
  const std::function<void(int)>* worker = nullptr;
  int slots = 0;      // worker numbers 1..slots may still be handed out
  int next = 1;       // the next worker number
  int running = 0;    // pool threads inside worker() now
  bool closed = false;  // the caller has finished its own share: no one joins any more
  std::condition_variable finished;
};

// Threads started once, on the first call that wants more than one, and kept: a thread that
// exists before memory runs short has its thread-local state and its malloc arena already (see
// prepare_thread), whereas a thread started under pressure can die in glibc where no exception
// reaches us. Never destroyed: its threads wait on a condition variable until the process ends.
class Pool {
 public:
  static Pool& instance() {
    static Pool* pool = new Pool();
    return *pool;
  }
  int size() const { return int(threads_); }

  void offer(Job& job) {
    std::lock_guard<std::mutex> lock(mutex_);
    queue_.push_back(&job);
    wake_.notify_all();
  }
  // the caller has done its share: take the job back and wait for the threads that joined it
  void close(Job& job) {
    std::unique_lock<std::mutex> lock(mutex_);
    job.closed = true;
    queue_.erase(std::remove(queue_.begin(), queue_.end(), &job), queue_.end());
    wait(job.finished, lock, [&] { return job.running == 0; });
  }

 private:
  // condition_variable::wait(lock) is a GCC 12 symbol (GLIBCXX_3.4.30), over the module's
  // libstdc++ floor of GCC 11 (docs/packaging.md); wait_for is inline and needs none. A notify
  // still wakes the waiter at once: the timeout only bounds a wait whose notify came first.
  template <class Predicate>
  static void wait(std::condition_variable& condition, std::unique_lock<std::mutex>& lock, Predicate done) {
    while (!condition.wait_for(lock, std::chrono::milliseconds(200), done)) {
    }
  }
  Pool() {
    const unsigned wanted = std::max(1u, std::thread::hardware_concurrency()) - 1;
    for (unsigned t = 0; t < wanted; ++t) {
      try {
        std::thread(&Pool::serve, this).detach();
        ++threads_;
      } catch (...) {
        break;  // the system refused a thread: the pool is smaller, the callers do the rest
      }
    }
  }
  void serve() {
    prepare_thread();
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      wait(wake_, lock, [&] { return !queue_.empty(); });
      Job& job = *queue_.front();
      const int number = job.next++;
      if (job.next > job.slots) queue_.pop_front();  // every slot is handed out
      ++job.running;
      lock.unlock();
      (*job.worker)(number);
      lock.lock();
      if (--job.running == 0 && job.closed) job.finished.notify_all();
    }
  }

  std::mutex mutex_;
  std::condition_variable wake_;
  std::deque<Job*> queue_;
  unsigned threads_ = 0;
};

}  // namespace

void prepare_thread() noexcept {
  // the C++ runtime's per-thread exception state: it is allocated on a thread's first throw
  // (libstdc++ is loaded with the module, so its thread-locals are allocated lazily), and a
  // bad_alloc thrown when that allocation fails ends the process inside glibc
  // (declared const, so its result is kept in a volatile or the call is dropped)
  void* volatile exception_globals = abi::__cxa_get_globals();
  (void)exception_globals;
  prepare_image_io_thread();
}

void start_workers() noexcept {
  try {
    prepare_thread();
    Pool::instance();
  } catch (...) {
    // no pool: every call runs on its caller's thread
  }
}

int run_workers(int threads, const std::function<void(int)>& worker) noexcept {
  prepare_thread();
  Job job;
  job.worker = &worker;
  if (threads > 1) {
    try {
      Pool& pool = Pool::instance();
      job.slots = std::min(threads - 1, pool.size());
      if (job.slots > 0) pool.offer(job);
    } catch (...) {
      job.slots = 0;  // no pool (the system refused its bookkeeping): the caller does it all
    }
  }
  worker(0);
  if (job.slots > 0) Pool::instance().close(job);
  return job.slots + 1;
}

Status parallel_for(const char* what, std::size_t count, int threads,
                    const std::function<Status(std::size_t, int)>& task, Progress* progress, double from,
                    double to) {
  if (count == 0) return Progress::cancelled(progress) ? Status::cancelled() : Status();
  const int workers = int(std::min<std::size_t>(std::size_t(worker_threads(threads)), count));
  std::atomic<std::size_t> next{0}, done{0};
  std::atomic<bool> stop{false};
  std::mutex mutex;
  std::size_t failed_item = std::numeric_limits<std::size_t>::max();
  Status failure;
  run_workers(workers, [&](int worker) {
    for (;;) {
      if (stop.load(std::memory_order_relaxed)) return;
      const std::size_t item = next.fetch_add(1);
      if (item >= count) return;
      Status s = guarded(what, [&] { return task(item, worker); });
      if (!s.ok()) {
        std::lock_guard<std::mutex> lock(mutex);
        if (item < failed_item) {
          failed_item = item;
          failure = std::move(s);
        }
        stop = true;
        return;
      }
      const std::size_t finished = done.fetch_add(1) + 1;
      if (!Progress::step(progress, from + (to - from) * double(finished) / double(count))) {
        stop = true;
        return;
      }
    }
  });
  if (failure.ok() && Progress::cancelled(progress)) return Status::cancelled();
  return failure;
}

}  // namespace strata
