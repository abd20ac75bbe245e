// RT set-up: the parsers and messages with injected /proc values and limits,
// a real denial (capabilities dropped, limits lowered) and the granted path,
// each checked against what the kernel then reports for the thread.
#include "velest/platform/rt_setup.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <linux/capability.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cerrno>
#include <string>
#include <thread>
#include <vector>

namespace vp = velest::platform;
using ::testing::HasSubstr;

namespace {
bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

// Runs f in a fresh thread (scheduling and affinity are per thread, so the
// test's own thread is left alone).
template <class F>
void in_thread(F f) {
  std::thread t{f};
  t.join();
}

// Drops CAP_SYS_NICE and CAP_IPC_LOCK from the calling thread's effective set
// (capabilities are per thread on Linux; there is no glibc wrapper).
bool drop_rt_capabilities() {
  __user_cap_header_struct hdr{};
  hdr.version = _LINUX_CAPABILITY_VERSION_3;
  hdr.pid = 0;
  __user_cap_data_struct data[2]{};
  if (syscall(SYS_capget, &hdr, data) != 0) {
    return false;
  }
  data[0].effective &= ~((1U << CAP_SYS_NICE) | (1U << CAP_IPC_LOCK));
  return syscall(SYS_capset, &hdr, data) == 0;
}

class ScopedSoftLimit {
 public:
  ScopedSoftLimit(int resource, rlim_t soft) : resource_{resource} {
    ok_ = getrlimit(resource, &saved_) == 0;
    rlimit lowered = saved_;
    lowered.rlim_cur = soft;
    ok_ = ok_ && setrlimit(resource, &lowered) == 0;
  }
  ~ScopedSoftLimit() { setrlimit(resource_, &saved_); }
  ScopedSoftLimit(const ScopedSoftLimit&) = delete;
  ScopedSoftLimit& operator=(const ScopedSoftLimit&) = delete;
  [[nodiscard]] bool ok() const { return ok_; }

 private:
  int resource_;
  rlimit saved_{};
  bool ok_ = false;
};

vp::SystemFacts facts_without_rights() {
  vp::SystemFacts f;
  f.rtprio.soft = 0;
  f.rtprio.hard = 0;
  f.memlock_bytes.soft = 8U << 20;
  f.memlock_bytes.hard = 8U << 20;
  f.mapped_bytes = 23U << 20;
  f.allowed_cpus = {0, 1};
  f.online_cpus = {0, 1, 2, 3};
  return f;
}
}  // namespace

TEST(RtParsers, CpuList) {
  EXPECT_EQ(vp::parse_cpu_list("0-3,5"), (std::vector<int>{0, 1, 2, 3, 5}));
  EXPECT_EQ(vp::parse_cpu_list(" 1 \n"), (std::vector<int>{1}));
  EXPECT_EQ(vp::parse_cpu_list("3, 1-2 ,1"), (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(vp::parse_cpu_list(""), (std::vector<int>{}));
  EXPECT_FALSE(vp::parse_cpu_list("3-1"));
  EXPECT_FALSE(vp::parse_cpu_list("a"));
  EXPECT_FALSE(vp::parse_cpu_list("1,,2"));
  EXPECT_FALSE(vp::parse_cpu_list("-1"));
  EXPECT_FALSE(vp::parse_cpu_list("4096"));
  EXPECT_EQ(vp::format_cpu_list({5, 0, 1, 2, 7, 8}), "0-2,5,7-8");
  EXPECT_EQ(vp::format_cpu_list({}), "none");
}

TEST(RtParsers, CapEff) {
  const std::string status = "Name:\tvelest\nCapInh:\t0000000000000000\nCapEff:\t000001ffffffffff\nCapBnd:\t0\n";
  EXPECT_EQ(vp::parse_cap_eff(status), UINT64_C(0x000001ffffffffff));
  EXPECT_EQ(vp::parse_cap_eff("CapEff:\t0000000000800000\n"), UINT64_C(1) << 23);
  EXPECT_FALSE(vp::parse_cap_eff("Name:\tx\n"));
  EXPECT_FALSE(vp::parse_cap_eff("CapEff:\tzz\n"));
}

TEST(RtParsers, Throttling) {
  const vp::RtThrottling t = vp::parse_rt_throttling("950000\n", "1000000\n");
  ASSERT_TRUE(t.known);
  EXPECT_FALSE(t.unlimited);
  EXPECT_EQ(t.runtime_us, 950000);
  EXPECT_EQ(t.period_us, 1000000);
  const vp::RtCheck c = vp::describe_throttling(t);
  EXPECT_EQ(c.status, vp::RtStatus::kInfo);
  EXPECT_THAT(c.message, HasSubstr("950000 us of every 1000000 us (95.0%)"));

  EXPECT_TRUE(vp::parse_rt_throttling("-1", "1000000").unlimited);
  EXPECT_THAT(vp::describe_throttling(vp::parse_rt_throttling("-1", "1000000")).message, HasSubstr("off"));
  EXPECT_EQ(vp::describe_throttling(vp::parse_rt_throttling("0", "1000000")).status, vp::RtStatus::kWarning);
  EXPECT_EQ(vp::describe_throttling(vp::parse_rt_throttling("300000", "1000000")).status, vp::RtStatus::kWarning);
  EXPECT_FALSE(vp::parse_rt_throttling("", "1000000").known);
  EXPECT_FALSE(vp::parse_rt_throttling("95x", "1000000").known);
  EXPECT_FALSE(vp::parse_rt_throttling("950000", "0").known);
  EXPECT_THAT(vp::describe_throttling(vp::parse_rt_throttling("", "")).message, HasSubstr("unknown"));
}

TEST(RtParsers, Kernel) {
  EXPECT_EQ(vp::describe_kernel("#1 SMP PREEMPT_DYNAMIC @0", "").status, vp::RtStatus::kWarning);
  EXPECT_THAT(vp::describe_kernel("#1 SMP PREEMPT_DYNAMIC @0", "").message, HasSubstr("not a PREEMPT_RT"));
  EXPECT_EQ(vp::describe_kernel("#1 SMP PREEMPT_RT Debian 6.1.90-1", "").status, vp::RtStatus::kInfo);
  EXPECT_EQ(vp::describe_kernel("#1 SMP", "1\n").status, vp::RtStatus::kInfo);
}

TEST(RtParsers, SchedPolicyNames) {
  EXPECT_EQ(vp::parse_sched_policy("fifo"), vp::SchedPolicy::kFifo);
  EXPECT_EQ(vp::parse_sched_policy("rr"), vp::SchedPolicy::kRoundRobin);
  EXPECT_EQ(vp::parse_sched_policy("other"), vp::SchedPolicy::kOther);
  EXPECT_FALSE(vp::parse_sched_policy("FIFO"));
  EXPECT_STREQ(vp::sched_policy_name(vp::SchedPolicy::kFifo), "SCHED_FIFO");
}

TEST(RtMessages, SchedulerDenied) {
  const vp::SystemFacts f = facts_without_rights();
  const std::string m = vp::explain_sched_denial(EPERM, vp::SchedPolicy::kFifo, 80, f);
  EXPECT_THAT(m, HasSubstr("SCHED_FIFO priority 80 refused (EPERM"));
  EXPECT_THAT(m, HasSubstr("RLIMIT_RTPRIO is 0 (hard 0)"));
  EXPECT_THAT(m, HasSubstr("lacks CAP_SYS_NICE"));
  EXPECT_THAT(m, HasSubstr("LimitRTPRIO=80"));

  vp::SystemFacts allowed = f;
  allowed.rtprio.soft = 99;
  EXPECT_THAT(vp::explain_sched_denial(EPERM, vp::SchedPolicy::kFifo, 80, allowed), HasSubstr("cgroup"));
  EXPECT_THAT(vp::explain_sched_denial(EINVAL, vp::SchedPolicy::kFifo, 120, f), HasSubstr("must be in 1..99"));
}

TEST(RtMessages, MemoryLockDenied) {
  const std::string m = vp::explain_mlock_denial(ENOMEM, facts_without_rights());
  EXPECT_THAT(m, HasSubstr("(ENOMEM"));
  EXPECT_THAT(m, HasSubstr("RLIMIT_MEMLOCK is 8 MiB (hard 8 MiB)"));
  EXPECT_THAT(m, HasSubstr("maps 23.0 MiB"));
  EXPECT_THAT(m, HasSubstr("lacks CAP_IPC_LOCK"));
  EXPECT_THAT(m, HasSubstr("LimitMEMLOCK=infinity"));
  vp::SystemFacts unlimited = facts_without_rights();
  unlimited.memlock_bytes = {};
  EXPECT_THAT(vp::explain_mlock_denial(ENOMEM, unlimited), HasSubstr("RLIMIT_MEMLOCK is unlimited"));
}

TEST(RtMessages, AffinityDenied) {
  const std::string m = vp::explain_affinity_denial({3}, facts_without_rights());
  EXPECT_EQ(m, "CPU 3 is not available: CPUs online 0-3, allowed for this thread 0-1 (cpuset/cgroup or taskset)");
}

// A real denial: the thread gives up CAP_SYS_NICE and CAP_IPC_LOCK, the soft
// RLIMIT_RTPRIO and RLIMIT_MEMLOCK are lowered to 0, and one requested CPU
// does not exist. Nothing aborts; the report names every denial; the thread
// runs SCHED_OTHER, pinned to the CPU that exists.
TEST(RtSetup, DeniedRequestsAreReportedAndDegrade) {
  const ScopedSoftLimit rtprio{RLIMIT_RTPRIO, 0};
  const ScopedSoftLimit memlock{RLIMIT_MEMLOCK, 0};
  ASSERT_TRUE(rtprio.ok());
  ASSERT_TRUE(memlock.ok());
  vp::RtReport report;
  vp::ThreadScheduling after;
  bool dropped = false;
  int first_cpu = -1;
  in_thread([&] {
    dropped = drop_rt_capabilities();
    const vp::SystemFacts facts = vp::read_system_facts();
    first_cpu = facts.allowed_cpus.empty() ? 0 : facts.allowed_cpus.front();
    vp::RtConfig cfg;
    cfg.priority = 80;
    cfg.cpus = {first_cpu, 4095};
    cfg.stack_prefault_bytes = std::size_t{128} * 1024;
    report = vp::setup_realtime(cfg);
    after = vp::current_thread_scheduling();
  });
  ASSERT_TRUE(dropped);
  EXPECT_TRUE(report.degraded());
  EXPECT_TRUE(report.ok());  // not strict
  EXPECT_EQ(after.policy, vp::SchedPolicy::kOther);
  EXPECT_EQ(report.policy, vp::SchedPolicy::kOther);

  const vp::RtCheck* sched = report.find(vp::RtItem::kScheduler);
  ASSERT_NE(sched, nullptr);
  EXPECT_EQ(sched->status, vp::RtStatus::kDenied);
  EXPECT_EQ(sched->error, EPERM);
  EXPECT_THAT(sched->message, HasSubstr("RLIMIT_RTPRIO is 0"));
  EXPECT_THAT(sched->message, HasSubstr("running SCHED_OTHER"));

  const vp::RtCheck* mem = report.find(vp::RtItem::kMemoryLock);
  ASSERT_NE(mem, nullptr);
  EXPECT_EQ(mem->status, vp::RtStatus::kDenied);
  EXPECT_FALSE(report.memory_locked);
  EXPECT_TRUE(has(mem->message, "RLIMIT_MEMLOCK is 0 bytes") || has(mem->message, "sanitizer")) << mem->message;

  const vp::RtCheck* aff = report.find(vp::RtItem::kAffinity);
  ASSERT_NE(aff, nullptr);
  EXPECT_EQ(aff->status, vp::RtStatus::kPartial);
  EXPECT_THAT(aff->message, HasSubstr("CPU 4095 is not available"));
  EXPECT_EQ(report.cpus, (std::vector<int>{first_cpu}));

  const std::string text = report.to_string();
  EXPECT_THAT(text, HasSubstr("real-time set-up: DEGRADED, 3 requests denied"));
  EXPECT_THAT(text, HasSubstr("degraded mode: running SCHED_OTHER, memory pageable"));
  EXPECT_THAT(text, HasSubstr("[DENIED] scheduler"));
}

TEST(RtSetup, StrictModeFailsOnDenial) {
  vp::RtReport report;
  in_thread([&] {
    vp::RtConfig cfg;
    cfg.policy = vp::SchedPolicy::kFifo;
    cfg.priority = 1000;  // out of range: EINVAL whatever the rights
    cfg.lock_memory = false;
    cfg.stack_prefault_bytes = 0;
    cfg.strict = true;
    report = vp::setup_realtime(cfg);
  });
  EXPECT_FALSE(report.ok());
  const vp::RtCheck* sched = report.find(vp::RtItem::kScheduler);
  ASSERT_NE(sched, nullptr);
  EXPECT_EQ(sched->error, EINVAL);
  EXPECT_THAT(sched->message, HasSubstr("must be in 1..99"));
  EXPECT_THAT(report.to_string(), HasSubstr("FAILED (strict mode)"));
  EXPECT_THAT(report.to_string(), HasSubstr("strict mode: not starting"));
}

// Whatever this machine grants, the report agrees with the kernel's view of
// the thread afterwards (root here: SCHED_FIFO granted; unprivileged CI:
// denied and SCHED_OTHER).
TEST(RtSetup, ReportMatchesTheThreadsState) {
  vp::RtReport report;
  vp::ThreadScheduling after;
  in_thread([&] {
    vp::RtConfig cfg;
    cfg.priority = 10;
#ifdef VELEST_UNDER_EMULATOR
    cfg.lock_memory = false;  // qemu-user maps gigabytes of guest space: do not lock it
#endif
    const vp::SystemFacts facts = vp::read_system_facts();
    if (!facts.allowed_cpus.empty()) {
      cfg.cpus = {facts.allowed_cpus.back()};
    }
    cfg.stack_prefault_bytes = std::size_t{256} * 1024;
    cfg.heap_prefault_bytes = 1 << 20;
    report = vp::setup_realtime(cfg);
    after = vp::current_thread_scheduling();
  });
  munlockall();
  const vp::RtCheck* sched = report.find(vp::RtItem::kScheduler);
  ASSERT_NE(sched, nullptr);
  if (sched->status == vp::RtStatus::kGranted) {
    EXPECT_EQ(after.policy, vp::SchedPolicy::kFifo);
    EXPECT_EQ(after.priority, 10);
  } else {
    EXPECT_EQ(sched->status, vp::RtStatus::kDenied);
    EXPECT_EQ(after.policy, vp::SchedPolicy::kOther);
    EXPECT_FALSE(sched->message.empty());
  }
  EXPECT_EQ(report.policy, after.policy);
  EXPECT_EQ(report.find(vp::RtItem::kStack)->status, vp::RtStatus::kGranted);
  EXPECT_EQ(report.stack_prefaulted_bytes, 256U * 1024U);
  EXPECT_EQ(report.heap_prefaulted_bytes, 1U << 20);
  EXPECT_NE(report.find(vp::RtItem::kThrottling), nullptr);
  EXPECT_NE(report.find(vp::RtItem::kKernel), nullptr);
  EXPECT_EQ(report.cpus.size(), 1U);
  EXPECT_THAT(report.to_string(), HasSubstr("real-time set-up: "));
}

// A stack prefault larger than the thread's stack is capped and reported.
TEST(RtSetup, OversizedStackPrefaultIsCapped) {
  vp::RtReport report;
  in_thread([&] {
    vp::RtConfig cfg;
    cfg.policy = vp::SchedPolicy::kOther;
    cfg.lock_memory = false;
    cfg.stack_prefault_bytes = std::size_t{1} << 30;  // 1 GiB: more than any default thread stack
    report = vp::setup_realtime(cfg);
  });
  const vp::RtCheck* stack = report.find(vp::RtItem::kStack);
  ASSERT_NE(stack, nullptr);
  EXPECT_EQ(stack->status, vp::RtStatus::kPartial);
  EXPECT_THAT(stack->message, HasSubstr("larger stack"));
  EXPECT_LT(report.stack_prefaulted_bytes, std::size_t{1} << 30);
  EXPECT_EQ(report.find(vp::RtItem::kScheduler)->status, vp::RtStatus::kNotRequested);
}
