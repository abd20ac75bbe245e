#pragma once
/// @file
/// Real-time set-up of the calling thread, with a report of what the system
/// granted and what it denied.
///
/// `setup_realtime(config)` applies, in this order: CPU affinity, memory
/// locking (mlockall(MCL_CURRENT | MCL_FUTURE), process-wide), optional heap
/// pre-faulting (glibc: trimming and mmap'd allocations off, then N bytes of
/// this thread's arena touched), stack pre-faulting (N bytes below the
/// current frame touched, so that the loop takes no stack page faults), and
/// the scheduling policy and priority (SCHED_FIFO 80 by default). It also
/// reports RT throttling (/proc/sys/kernel/sched_rt_runtime_us) and whether
/// the kernel is PREEMPT_RT.
///
/// Nothing aborts on a denial. A denied request leaves that aspect as it was
/// and the report says why, precisely (errno, the limit in force, the
/// capability that is missing) and what to change. This is the *degraded
/// mode*: the thread runs SCHED_OTHER (timesharing) and/or with pageable
/// memory; the loop still keeps its period on average, but wake-ups can be
/// milliseconds late under load. With `strict = true` every request is still
/// attempted and reported, and `ok()` is false if any was denied: the caller
/// prints `to_string()` and exits non-zero.
///
/// The parsers and message builders are pure functions of their inputs, so
/// tests inject /proc contents, limits and capabilities.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace velest::platform {

enum class SchedPolicy : std::uint8_t { kOther, kFifo, kRoundRobin };

/// "other", "fifo", "rr" (case-sensitive, as in chrt).
[[nodiscard]] std::optional<SchedPolicy> parse_sched_policy(std::string_view s) noexcept;
[[nodiscard]] const char* sched_policy_name(SchedPolicy p) noexcept;  // "SCHED_FIFO" ...

struct RtConfig {
  SchedPolicy policy = SchedPolicy::kFifo;
  int priority = 80;                                           ///< 1..99 for FIFO/RR (ignored for OTHER)
  std::vector<int> cpus;                                       ///< pin the thread to these CPUs; empty: leave as is
  bool lock_memory = true;                                     ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  std::size_t stack_prefault_bytes = std::size_t{256} * 1024;  ///< 0: none
  std::size_t heap_prefault_bytes = 0;                         ///< 0: none (and malloc not tuned)
  /// PM QoS request on /dev/cpu_dma_latency (as cyclictest makes): keeps CPUs
  /// out of idle states whose exit latency exceeds this. Held for the life
  /// of the process. nullopt: no request.
  std::optional<int> cpu_dma_latency_us;
  bool strict = false;  ///< ok() is false when anything was denied
};

enum class RtStatus : std::uint8_t {
  kGranted,       ///< requested and in force
  kPartial,       ///< requested, in force in part (some CPUs, a smaller stack)
  kDenied,        ///< requested and refused: degraded
  kNotRequested,  ///< not asked for
  kInfo,          ///< a fact about the system (throttling, kernel)
  kWarning,       ///< a fact that makes real-time behaviour worse
};
enum class RtItem : std::uint8_t { kScheduler, kAffinity, kMemoryLock, kHeap, kStack, kPowerQos, kThrottling, kKernel };

struct RtCheck {
  RtItem item = RtItem::kScheduler;
  RtStatus status = RtStatus::kNotRequested;
  int error = 0;  ///< errno of the refused call, 0 if none
  std::string message;
};

struct RtReport {
  // What is in force after set-up.
  SchedPolicy policy = SchedPolicy::kOther;
  int priority = 0;
  std::vector<int> cpus;  ///< the thread's affinity after set-up
  bool memory_locked = false;
  std::size_t stack_prefaulted_bytes = 0;
  std::size_t heap_prefaulted_bytes = 0;
  bool strict = false;
  SchedPolicy requested_policy = SchedPolicy::kOther;
  bool lock_requested = false;
  std::vector<RtCheck> checks;

  /// Something requested was denied (or only partly granted).
  [[nodiscard]] bool degraded() const noexcept;
  /// False only in strict mode with a denial.
  [[nodiscard]] bool ok() const noexcept { return !(strict && degraded()); }
  [[nodiscard]] const RtCheck* find(RtItem item) const noexcept;
  /// One line per check, then the degraded-mode line if it applies.
  [[nodiscard]] std::string to_string() const;
};

/// Applies `config` to the calling thread (memory locking and the PM QoS
/// request are process-wide).
[[nodiscard]] RtReport setup_realtime(const RtConfig& config);

// ---- facts about the system, and pure functions over them (tested with injected inputs)

/// A resource limit; nullopt member = RLIM_INFINITY.
struct Limit {
  std::optional<std::uint64_t> soft;
  std::optional<std::uint64_t> hard;
};

struct SystemFacts {
  Limit rtprio;               ///< RLIMIT_RTPRIO
  Limit memlock_bytes;        ///< RLIMIT_MEMLOCK
  bool cap_sys_nice = false;  ///< in the calling thread's effective set
  bool cap_ipc_lock = false;
  std::uint64_t mapped_bytes = 0;   ///< the process's virtual size (/proc/self/statm)
  std::vector<int> allowed_cpus;    ///< the calling thread's affinity
  std::vector<int> online_cpus;     ///< /sys/devices/system/cpu/online
  std::string rt_runtime_us_text;   ///< /proc/sys/kernel/sched_rt_runtime_us ("" if unreadable)
  std::string rt_period_us_text;    ///< /proc/sys/kernel/sched_rt_period_us
  std::string kernel_version;       ///< uname -v
  std::string sys_kernel_realtime;  ///< /sys/kernel/realtime ("1" on PREEMPT_RT; "" if absent)
};

/// Reads the facts for the calling thread.
[[nodiscard]] SystemFacts read_system_facts();

/// "0-3,5,7-8" (the kernel's cpu list format; whitespace around items
/// allowed). nullopt on malformed input, reversed ranges or CPUs >= 4096.
[[nodiscard]] std::optional<std::vector<int>> parse_cpu_list(std::string_view s);
/// The inverse: {0,1,2,5} -> "0-2,5".
[[nodiscard]] std::string format_cpu_list(const std::vector<int>& cpus);

/// The effective capability mask from /proc/<pid>/status text ("CapEff:").
[[nodiscard]] std::optional<std::uint64_t> parse_cap_eff(std::string_view proc_status);

struct RtThrottling {
  bool known = false;      ///< both values parsed
  bool unlimited = false;  ///< runtime = -1: throttling off
  std::int64_t runtime_us = 0;
  std::int64_t period_us = 0;
};
[[nodiscard]] RtThrottling parse_rt_throttling(std::string_view runtime_us_text, std::string_view period_us_text);
[[nodiscard]] RtCheck describe_throttling(const RtThrottling& t);
[[nodiscard]] RtCheck describe_kernel(std::string_view kernel_version, std::string_view sys_kernel_realtime);

/// Why sched_setscheduler(policy, priority) failed with `err`, and the fix.
[[nodiscard]] std::string explain_sched_denial(int err, SchedPolicy policy, int priority, const SystemFacts& f);
/// Why mlockall failed with `err`, and the fix.
[[nodiscard]] std::string explain_mlock_denial(int err, const SystemFacts& f);
/// Which requested CPUs are not available, and which are.
[[nodiscard]] std::string explain_affinity_denial(const std::vector<int>& missing, const SystemFacts& f);

/// The calling thread's policy and priority as the kernel reports them.
struct ThreadScheduling {
  SchedPolicy policy = SchedPolicy::kOther;
  int priority = 0;
};
[[nodiscard]] ThreadScheduling current_thread_scheduling() noexcept;

}  // namespace velest::platform
