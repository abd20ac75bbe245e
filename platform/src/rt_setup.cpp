#include "velest/platform/rt_setup.hpp"

#include <fcntl.h>
#include <malloc.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/utsname.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <mutex>
#include <sstream>

namespace velest::platform {
namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr const char* kSanitizer = "a sanitizer";
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr const char* kSanitizer = "a sanitizer";
#else
constexpr const char* kSanitizer = nullptr;
#endif
#else
constexpr const char* kSanitizer = nullptr;
#endif

constexpr int kCapSysNice = 23;  // linux/capability.h
constexpr int kCapIpcLock = 14;
constexpr int kMaxCpu = 4096;

std::string read_text(const char* path) {
  std::ifstream in{path};
  if (!in) {
    return {};
  }
  std::string s{std::istreambuf_iterator<char>{in}, std::istreambuf_iterator<char>{}};
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) {
    s.pop_back();
  }
  return s;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\n')) {
    s.remove_prefix(1);
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\n')) {
    s.remove_suffix(1);
  }
  return s;
}

template <class T>
bool parse_int(std::string_view s, T& out, int base = 10) {
  s = trim(s);
  if (s.empty()) {
    return false;
  }
  const char* end = s.data() + s.size();
  const auto r = std::from_chars(s.data(), end, out, base);
  return r.ec == std::errc{} && r.ptr == end;
}

Limit read_limit(int resource) {
  rlimit rl{};
  Limit l;
  if (getrlimit(resource, &rl) != 0) {
    return l;
  }
  if (rl.rlim_cur != RLIM_INFINITY) {
    l.soft = static_cast<std::uint64_t>(rl.rlim_cur);
  }
  if (rl.rlim_max != RLIM_INFINITY) {
    l.hard = static_cast<std::uint64_t>(rl.rlim_max);
  }
  return l;
}

std::string limit_text(const std::optional<std::uint64_t>& v, bool bytes) {
  if (!v) {
    return "unlimited";
  }
  if (!bytes) {
    return std::to_string(*v);
  }
  char buf[64];
  if (*v >= (UINT64_C(1) << 20) && *v % (UINT64_C(1) << 20) == 0) {
    std::snprintf(buf, sizeof buf, "%llu MiB", static_cast<unsigned long long>(*v >> 20));
  } else if (*v >= 1024 && *v % 1024 == 0) {
    std::snprintf(buf, sizeof buf, "%llu KiB", static_cast<unsigned long long>(*v >> 10));
  } else {
    std::snprintf(buf, sizeof buf, "%llu bytes", static_cast<unsigned long long>(*v));
  }
  return buf;
}

std::string mib(std::uint64_t bytes) {
  char buf[32];
  if (bytes < (UINT64_C(1) << 20)) {
    std::snprintf(buf, sizeof buf, "%llu KiB", static_cast<unsigned long long>(bytes >> 10));
  } else {
    std::snprintf(buf, sizeof buf, "%.1f MiB", static_cast<double>(bytes) / 1048576.0);
  }
  return buf;
}

std::string errno_text(int err) {
  const char* name = err == EPERM    ? "EPERM"
                     : err == EINVAL ? "EINVAL"
                     : err == ENOMEM ? "ENOMEM"
                     : err == EAGAIN ? "EAGAIN"
                     : err == ESRCH  ? "ESRCH"
                                     : nullptr;
  std::string s = name != nullptr ? name : ("errno " + std::to_string(err));
  return s + ", " + std::strerror(err);
}

int to_native(SchedPolicy p) noexcept {
  switch (p) {
    case SchedPolicy::kFifo:
      return SCHED_FIFO;
    case SchedPolicy::kRoundRobin:
      return SCHED_RR;
    case SchedPolicy::kOther:
      break;
  }
  return SCHED_OTHER;
}

std::vector<int> thread_affinity() {
  std::vector<int> cpus;
  cpu_set_t set;
  CPU_ZERO(&set);
  if (pthread_getaffinity_np(pthread_self(), sizeof set, &set) != 0) {
    return cpus;
  }
  for (std::size_t c = 0; c < CPU_SETSIZE; ++c) {
    if (CPU_ISSET(c, &set)) {
      cpus.push_back(static_cast<int>(c));
    }
  }
  return cpus;
}

bool contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

// Touches `bytes` of stack below the caller's frame, one write per page.
[[gnu::noinline]] void touch_stack(std::size_t bytes, std::size_t page) {
  auto* p = static_cast<volatile unsigned char*>(__builtin_alloca(bytes));
  for (std::size_t i = 0; i < bytes; i += page) {
    p[i] = 0;
  }
  p[bytes - 1] = 0;
}

// Bytes of stack left below the current frame, or 0 if unknown.
std::size_t stack_headroom() {
  pthread_attr_t attr;
  if (pthread_getattr_np(pthread_self(), &attr) != 0) {
    return 0;
  }
  void* addr = nullptr;
  std::size_t size = 0;
  const int rc = pthread_attr_getstack(&attr, &addr, &size);
  pthread_attr_destroy(&attr);
  if (rc != 0 || addr == nullptr) {
    return 0;
  }
  const unsigned char marker = 0;
  const auto here = reinterpret_cast<std::uintptr_t>(&marker);
  const auto low = reinterpret_cast<std::uintptr_t>(addr);
  return here > low && here - low < size + 4096 ? here - low : 0;
}

RtCheck make(RtItem item, RtStatus status, std::string message, int error = 0) {
  RtCheck c;
  c.item = item;
  c.status = status;
  c.error = error;
  c.message = std::move(message);
  return c;
}

const char* item_name(RtItem item) {
  switch (item) {
    case RtItem::kScheduler:
      return "scheduler";
    case RtItem::kAffinity:
      return "CPU affinity";
    case RtItem::kMemoryLock:
      return "memory lock";
    case RtItem::kHeap:
      return "heap";
    case RtItem::kStack:
      return "stack";
    case RtItem::kPowerQos:
      return "CPU idle latency";
    case RtItem::kThrottling:
      return "RT throttling";
    case RtItem::kKernel:
      return "kernel";
  }
  return "?";
}

const char* status_name(RtStatus s) {
  switch (s) {
    case RtStatus::kGranted:
      return "granted";
    case RtStatus::kPartial:
      return "PARTIAL";
    case RtStatus::kDenied:
      return "DENIED";
    case RtStatus::kNotRequested:
      return "off";
    case RtStatus::kInfo:
      return "info";
    case RtStatus::kWarning:
      return "WARNING";
  }
  return "?";
}

}  // namespace

std::optional<SchedPolicy> parse_sched_policy(std::string_view s) noexcept {
  if (s == "fifo") {
    return SchedPolicy::kFifo;
  }
  if (s == "rr") {
    return SchedPolicy::kRoundRobin;
  }
  if (s == "other") {
    return SchedPolicy::kOther;
  }
  return std::nullopt;
}

const char* sched_policy_name(SchedPolicy p) noexcept {
  switch (p) {
    case SchedPolicy::kFifo:
      return "SCHED_FIFO";
    case SchedPolicy::kRoundRobin:
      return "SCHED_RR";
    case SchedPolicy::kOther:
      break;
  }
  return "SCHED_OTHER";
}

std::optional<std::vector<int>> parse_cpu_list(std::string_view s) {
  std::vector<int> cpus;
  s = trim(s);
  if (s.empty()) {
    return cpus;
  }
  while (true) {
    const std::size_t comma = s.find(',');
    const std::string_view item = trim(s.substr(0, comma));
    const std::size_t dash = item.find('-');
    int lo = 0;
    int hi = 0;
    if (dash == std::string_view::npos) {
      if (!parse_int(item, lo)) {
        return std::nullopt;
      }
      hi = lo;
    } else if (!parse_int(item.substr(0, dash), lo) || !parse_int(item.substr(dash + 1), hi)) {
      return std::nullopt;
    }
    if (lo < 0 || hi < lo || hi >= kMaxCpu) {
      return std::nullopt;
    }
    for (int c = lo; c <= hi; ++c) {
      cpus.push_back(c);
    }
    if (comma == std::string_view::npos) {
      break;
    }
    s.remove_prefix(comma + 1);
  }
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  return cpus;
}

std::string format_cpu_list(const std::vector<int>& cpus_in) {
  std::vector<int> cpus = cpus_in;
  std::sort(cpus.begin(), cpus.end());
  cpus.erase(std::unique(cpus.begin(), cpus.end()), cpus.end());
  std::string out;
  for (std::size_t i = 0; i < cpus.size();) {
    std::size_t j = i;
    while (j + 1 < cpus.size() && cpus[j + 1] == cpus[j] + 1) {
      ++j;
    }
    if (!out.empty()) {
      out += ',';
    }
    out += std::to_string(cpus[i]);
    if (j > i) {
      out += '-' + std::to_string(cpus[j]);
    }
    i = j + 1;
  }
  return out.empty() ? "none" : out;
}

std::optional<std::uint64_t> parse_cap_eff(std::string_view status) {
  const std::size_t at = status.find("CapEff:");
  if (at == std::string_view::npos) {
    return std::nullopt;
  }
  std::string_view rest = status.substr(at + 7);
  rest = rest.substr(0, rest.find('\n'));
  std::uint64_t mask = 0;
  if (!parse_int(rest, mask, 16)) {
    return std::nullopt;
  }
  return mask;
}

RtThrottling parse_rt_throttling(std::string_view runtime_text, std::string_view period_text) {
  RtThrottling t;
  if (!parse_int(runtime_text, t.runtime_us) || !parse_int(period_text, t.period_us) || t.period_us <= 0 ||
      t.runtime_us < -1) {
    return RtThrottling{};
  }
  t.known = true;
  t.unlimited = t.runtime_us == -1;
  return t;
}

RtCheck describe_throttling(const RtThrottling& t) {
  if (!t.known) {
    return make(RtItem::kThrottling, RtStatus::kInfo,
                "unknown (/proc/sys/kernel/sched_rt_runtime_us or sched_rt_period_us unreadable or malformed)");
  }
  if (t.unlimited) {
    return make(RtItem::kThrottling, RtStatus::kInfo,
                "off (sched_rt_runtime_us = -1): a SCHED_FIFO thread that never sleeps can starve its CPU for good");
  }
  char buf[400];
  if (t.runtime_us == 0) {
    std::snprintf(buf, sizeof buf,
                  "sched_rt_runtime_us is 0: real-time threads get no CPU time at all and setting SCHED_FIFO "
                  "fails; set it to 950000 (sysctl kernel.sched_rt_runtime_us=950000)");
    return make(RtItem::kThrottling, RtStatus::kWarning, buf);
  }
  const double share = 100.0 * static_cast<double>(t.runtime_us) / static_cast<double>(t.period_us);
  std::snprintf(buf, sizeof buf,
                "real-time threads may run %lld us of every %lld us (%.1f%%); a loop that does not sleep is stopped "
                "for the rest of each period instead of hanging the machine",
                static_cast<long long>(t.runtime_us), static_cast<long long>(t.period_us), share);
  // Below 50% a 200 Hz loop with a few ms of work per cycle could be throttled.
  return make(RtItem::kThrottling, share < 50.0 ? RtStatus::kWarning : RtStatus::kInfo, buf);
}

RtCheck describe_kernel(std::string_view version, std::string_view sys_kernel_realtime) {
  const std::string v{trim(version)};
  if (trim(sys_kernel_realtime) == "1" || v.find("PREEMPT_RT") != std::string::npos) {
    return make(RtItem::kKernel, RtStatus::kInfo, "PREEMPT_RT kernel (" + v + "): bounded wake-up latency");
  }
  return make(RtItem::kKernel, RtStatus::kWarning,
              "not a PREEMPT_RT kernel (uname -v: " + (v.empty() ? std::string{"unknown"} : v) +
                  "): wake-up latency has no hard bound; SCHED_FIFO still takes priority over all normal threads");
}

std::string explain_sched_denial(int err, SchedPolicy policy, int priority, const SystemFacts& f) {
  const std::string what = std::string{sched_policy_name(policy)} + " priority " + std::to_string(priority);
  if (err == EINVAL) {
    const int lo = sched_get_priority_min(to_native(policy));
    const int hi = sched_get_priority_max(to_native(policy));
    return what + " refused (" + errno_text(err) + "): the priority must be in " + std::to_string(lo) + ".." +
           std::to_string(hi);
  }
  if (err == EPERM) {
    const bool limit_allows = !f.rtprio.soft || *f.rtprio.soft >= static_cast<std::uint64_t>(priority);
    if (f.cap_sys_nice || limit_allows) {
      return what + " refused (" + errno_text(err) + ") although " +
             (f.cap_sys_nice ? std::string{"the thread has CAP_SYS_NICE"}
                             : "RLIMIT_RTPRIO (" + limit_text(f.rtprio.soft, false) + ") allows it") +
             ": the process is probably in a cgroup without a real-time budget (CONFIG_RT_GROUP_SCHED with "
             "cpu.rt_runtime_us = 0, as in many containers), or sched_rt_runtime_us is 0";
    }
    return what + " refused (" + errno_text(err) + "): RLIMIT_RTPRIO is " + limit_text(f.rtprio.soft, false) +
           " (hard " + limit_text(f.rtprio.hard, false) +
           ") and the thread lacks CAP_SYS_NICE. Fix one of: run as root; setcap cap_sys_nice+ep on the binary; "
           "raise the limit to " +
           std::to_string(priority) + " (systemd LimitRTPRIO=" + std::to_string(priority) +
           ", /etc/security/limits.conf '<user> - rtprio " + std::to_string(priority) + "', or ulimit -r " +
           std::to_string(priority) + ")";
  }
  return what + " refused (" + errno_text(err) + ")";
}

std::string explain_mlock_denial(int err, const SystemFacts& f) {
  std::string s = "mlockall(MCL_CURRENT | MCL_FUTURE) refused (" + errno_text(err) + "): ";
  if (err == ENOMEM || err == EPERM) {
    s += "RLIMIT_MEMLOCK is " + limit_text(f.memlock_bytes.soft, true) + " (hard " +
         limit_text(f.memlock_bytes.hard, true) + "), the process maps " + mib(f.mapped_bytes) + ", and the thread " +
         (f.cap_ipc_lock ? "has" : "lacks") +
         " CAP_IPC_LOCK. Fix one of: systemd LimitMEMLOCK=infinity; /etc/security/limits.conf '<user> - memlock "
         "unlimited'; ulimit -l unlimited; CAP_IPC_LOCK";
  } else if (err == EAGAIN) {
    s += "some of the memory could not be locked";
  } else {
    s += "unexpected error";
  }
  return s;
}

std::string explain_affinity_denial(const std::vector<int>& missing, const SystemFacts& f) {
  return "CPU " + format_cpu_list(missing) + (missing.size() == 1 ? " is" : " are") + " not available: CPUs online " +
         format_cpu_list(f.online_cpus) + ", allowed for this thread " + format_cpu_list(f.allowed_cpus) +
         " (cpuset/cgroup or taskset)";
}

SystemFacts read_system_facts() {
  SystemFacts f;
  f.rtprio = read_limit(RLIMIT_RTPRIO);
  f.memlock_bytes = read_limit(RLIMIT_MEMLOCK);
  std::string status = read_text("/proc/thread-self/status");
  if (status.empty()) {
    status = read_text("/proc/self/status");
  }
  if (const auto caps = parse_cap_eff(status)) {
    f.cap_sys_nice = ((*caps >> kCapSysNice) & 1U) != 0;
    f.cap_ipc_lock = ((*caps >> kCapIpcLock) & 1U) != 0;
  }
  const std::string statm = read_text("/proc/self/statm");
  std::uint64_t pages = 0;
  if (parse_int(std::string_view{statm}.substr(0, statm.find(' ')), pages)) {
    f.mapped_bytes = pages * static_cast<std::uint64_t>(sysconf(_SC_PAGESIZE));
  }
  f.allowed_cpus = thread_affinity();
  if (auto online = parse_cpu_list(read_text("/sys/devices/system/cpu/online"))) {
    f.online_cpus = std::move(*online);
  }
  f.rt_runtime_us_text = read_text("/proc/sys/kernel/sched_rt_runtime_us");
  f.rt_period_us_text = read_text("/proc/sys/kernel/sched_rt_period_us");
  utsname u{};
  if (uname(&u) == 0) {
    f.kernel_version = u.version;
  }
  f.sys_kernel_realtime = read_text("/sys/kernel/realtime");
  return f;
}

ThreadScheduling current_thread_scheduling() noexcept {
  ThreadScheduling s;
  int policy = SCHED_OTHER;
  sched_param p{};
  if (pthread_getschedparam(pthread_self(), &policy, &p) == 0) {
    s.policy = policy == SCHED_FIFO ? SchedPolicy::kFifo
               : policy == SCHED_RR ? SchedPolicy::kRoundRobin
                                    : SchedPolicy::kOther;
    s.priority = p.sched_priority;
  }
  return s;
}

bool RtReport::degraded() const noexcept {
  return std::any_of(checks.begin(), checks.end(),
                     [](const RtCheck& c) { return c.status == RtStatus::kDenied || c.status == RtStatus::kPartial; });
}

const RtCheck* RtReport::find(RtItem item) const noexcept {
  const auto it = std::find_if(checks.begin(), checks.end(), [item](const RtCheck& c) { return c.item == item; });
  return it == checks.end() ? nullptr : &*it;
}

std::string RtReport::to_string() const {
  const auto denied = std::count_if(checks.begin(), checks.end(), [](const RtCheck& c) {
    return c.status == RtStatus::kDenied || c.status == RtStatus::kPartial;
  });
  std::ostringstream out;
  out << "real-time set-up: ";
  if (denied == 0) {
    out << "all requests granted";
  } else {
    out << (strict ? "FAILED (strict mode), " : "DEGRADED, ") << denied << " request" << (denied == 1 ? "" : "s")
        << " denied";
  }
  out << '\n';
  for (const RtCheck& c : checks) {
    out << "  [" << status_name(c.status) << "] " << item_name(c.item) << ": " << c.message << '\n';
  }
  if (denied != 0) {
    out << "  degraded mode: running " << sched_policy_name(policy);
    if (policy != SchedPolicy::kOther) {
      out << " priority " << priority;
    }
    out << (memory_locked ? ", memory locked" : ", memory pageable");
    if (requested_policy != SchedPolicy::kOther && policy == SchedPolicy::kOther) {
      out << "; the loop keeps its period on average, but wake-ups can be milliseconds late under load";
    }
    if (lock_requested && !memory_locked) {
      out << "; a page fault in the loop can cost milliseconds";
    }
    out << (strict ? "; strict mode: not starting" : "") << '\n';
  }
  return out.str();
}

RtReport setup_realtime(const RtConfig& config) {
  RtReport r;
  r.strict = config.strict;
  r.requested_policy = config.policy;
  r.lock_requested = config.lock_memory;
  const SystemFacts facts = read_system_facts();
  const auto page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));

  // 1. CPU affinity.
  if (config.cpus.empty()) {
    r.checks.push_back(make(RtItem::kAffinity, RtStatus::kNotRequested,
                            "not pinned (runs on CPUs " + format_cpu_list(facts.allowed_cpus) + ")"));
  } else {
    std::vector<int> usable;
    std::vector<int> missing;
    for (const int c : config.cpus) {
      (c >= 0 && c < CPU_SETSIZE && contains(facts.allowed_cpus, c) ? usable : missing).push_back(c);
    }
    int err = 0;
    if (!usable.empty()) {
      cpu_set_t set;
      CPU_ZERO(&set);
      for (const int c : usable) {
        CPU_SET(static_cast<std::size_t>(c), &set);
      }
      err = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    }
    if (err != 0) {
      r.checks.push_back(make(RtItem::kAffinity, RtStatus::kDenied,
                              "pinning to CPUs " + format_cpu_list(usable) + " refused (" + errno_text(err) + ")",
                              err));
    } else if (usable.empty()) {
      r.checks.push_back(
          make(RtItem::kAffinity, RtStatus::kDenied, explain_affinity_denial(missing, facts) + "; not pinned", EINVAL));
    } else if (!missing.empty()) {
      r.checks.push_back(make(RtItem::kAffinity, RtStatus::kPartial,
                              explain_affinity_denial(missing, facts) + "; pinned to " + format_cpu_list(usable),
                              EINVAL));
    } else {
      r.checks.push_back(make(RtItem::kAffinity, RtStatus::kGranted, "pinned to CPUs " + format_cpu_list(usable)));
    }
  }

  // 2. Memory locking (process-wide).
  if (!config.lock_memory) {
    r.checks.push_back(make(RtItem::kMemoryLock, RtStatus::kNotRequested, "memory stays pageable"));
  } else if (kSanitizer != nullptr) {
    r.checks.push_back(
        make(RtItem::kMemoryLock, RtStatus::kDenied,
             std::string{"not attempted: built with "} + kSanitizer + ", whose shadow memory cannot be locked", EPERM));
  } else if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const int err = errno;
    r.checks.push_back(make(RtItem::kMemoryLock, RtStatus::kDenied, explain_mlock_denial(err, facts), err));
  } else {
    r.memory_locked = true;
    r.checks.push_back(make(RtItem::kMemoryLock, RtStatus::kGranted,
                            "all current and future pages locked (mlockall MCL_CURRENT | MCL_FUTURE), " +
                                mib(facts.mapped_bytes) + " mapped"));
  }

  // 3. Heap: keep freed memory in the arena and never mmap single blocks, then
  //    touch heap_prefault_bytes of this thread's arena.
  if (config.heap_prefault_bytes == 0) {
    r.checks.push_back(make(RtItem::kHeap, RtStatus::kNotRequested, "not pre-faulted, malloc not tuned"));
  } else {
    const bool tuned = mallopt(M_TRIM_THRESHOLD, -1) == 1 && mallopt(M_MMAP_MAX, 0) == 1;
    void* block = std::malloc(config.heap_prefault_bytes);
    if (block == nullptr) {
      r.checks.push_back(make(RtItem::kHeap, RtStatus::kDenied,
                              "malloc of " + mib(config.heap_prefault_bytes) + " to pre-fault failed", ENOMEM));
    } else {
      auto* p = static_cast<volatile unsigned char*>(block);
      for (std::size_t i = 0; i < config.heap_prefault_bytes; i += page) {
        p[i] = 0;
      }
      std::free(block);
      r.heap_prefaulted_bytes = config.heap_prefault_bytes;
      r.checks.push_back(make(RtItem::kHeap, tuned ? RtStatus::kGranted : RtStatus::kPartial,
                              mib(config.heap_prefault_bytes) + " of this thread's malloc arena pre-faulted" +
                                  (tuned ? "; trimming and mmap'd blocks off (M_TRIM_THRESHOLD -1, M_MMAP_MAX 0)"
                                         : "; mallopt refused, freed memory may go back to the system")));
    }
  }

  // 4. Stack.
  if (config.stack_prefault_bytes == 0) {
    r.checks.push_back(make(RtItem::kStack, RtStatus::kNotRequested, "not pre-faulted"));
  } else {
    const std::size_t headroom = stack_headroom();
    constexpr std::size_t kMargin = std::size_t{64} * 1024;  // left for the frames of this call and signal handlers
    std::size_t bytes = config.stack_prefault_bytes;
    const bool capped = headroom != 0 && bytes + kMargin > headroom;
    if (capped) {
      bytes = headroom > 2 * kMargin ? headroom - kMargin : 0;
    }
    if (bytes > 0) {
      touch_stack(bytes, page);
    }
    r.stack_prefaulted_bytes = bytes;
    if (capped) {
      r.checks.push_back(make(RtItem::kStack, RtStatus::kPartial,
                              mib(bytes) + " pre-faulted of " + mib(config.stack_prefault_bytes) +
                                  " requested: the thread's stack has only " + mib(headroom) +
                                  " left; create the thread with a larger stack",
                              ENOMEM));
    } else {
      r.checks.push_back(make(RtItem::kStack, RtStatus::kGranted, mib(bytes) + " pre-faulted"));
    }
  }

  // 5. PM QoS: the request holds while the file stays open, so the
  //    descriptor is kept for the life of the process (one per process).
  if (!config.cpu_dma_latency_us) {
    r.checks.push_back(make(RtItem::kPowerQos, RtStatus::kNotRequested, "no /dev/cpu_dma_latency request"));
  } else {
    static std::mutex qos_mutex;
    static int qos_fd = -1;
    const std::lock_guard<std::mutex> lock{qos_mutex};
    const std::int32_t value = *config.cpu_dma_latency_us < 0 ? 0 : *config.cpu_dma_latency_us;
    int err = 0;
    if (qos_fd < 0) {
      qos_fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
      err = qos_fd < 0 ? errno : 0;
    }
    if (err == 0 && ::write(qos_fd, &value, sizeof value) != static_cast<ssize_t>(sizeof value)) {
      err = errno;
    }
    if (err != 0) {
      r.checks.push_back(make(RtItem::kPowerQos, RtStatus::kDenied,
                              "/dev/cpu_dma_latency request of " + std::to_string(value) + " us refused (" +
                                  errno_text(err) +
                                  "): CPUs may sleep in deep idle states (needs root or write "
                                  "access to /dev/cpu_dma_latency)",
                              err));
    } else {
      r.checks.push_back(make(RtItem::kPowerQos, RtStatus::kGranted,
                              "/dev/cpu_dma_latency set to " + std::to_string(value) + " us (held until exit)"));
    }
  }

  // 6. Scheduling policy and priority.
  if (config.policy == SchedPolicy::kOther) {
    r.checks.push_back(make(RtItem::kScheduler, RtStatus::kNotRequested, "SCHED_OTHER (timesharing) as configured"));
  } else {
    sched_param p{};
    p.sched_priority = config.priority;
    const int lo = sched_get_priority_min(to_native(config.policy));
    const int hi = sched_get_priority_max(to_native(config.policy));
    const int err = config.priority < lo || config.priority > hi
                        ? EINVAL
                        : pthread_setschedparam(pthread_self(), to_native(config.policy), &p);
    if (err != 0) {
      r.checks.push_back(
          make(RtItem::kScheduler, RtStatus::kDenied,
               explain_sched_denial(err, config.policy, config.priority, facts) + "; running SCHED_OTHER", err));
    } else {
      r.checks.push_back(
          make(RtItem::kScheduler, RtStatus::kGranted,
               std::string{sched_policy_name(config.policy)} + " priority " + std::to_string(config.priority)));
    }
  }
  const ThreadScheduling now = current_thread_scheduling();
  r.policy = now.policy;
  r.priority = now.priority;
  r.cpus = thread_affinity();

  // 7. Facts that bear on real-time behaviour.
  r.checks.push_back(describe_throttling(parse_rt_throttling(facts.rt_runtime_us_text, facts.rt_period_us_text)));
  r.checks.push_back(describe_kernel(facts.kernel_version, facts.sys_kernel_realtime));
  return r;
}

}  // namespace velest::platform
