#include "velest/drivers/can_receiver.hpp"

#include <pthread.h>
#include <sched.h>

#include <cerrno>
#include <chrono>
#include <ctime>

namespace velest::drivers {
namespace {

std::int64_t now_realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

void store(std::atomic<std::uint64_t>& a, std::uint64_t v) noexcept { a.store(v, std::memory_order_relaxed); }
std::uint64_t load(const std::atomic<std::uint64_t>& a) noexcept { return a.load(std::memory_order_relaxed); }

}  // namespace

const char* to_string(BusState s) noexcept {
  switch (s) {
    case BusState::kUnknown:
      return "unknown";
    case BusState::kActive:
      return "error-active";
    case BusState::kWarning:
      return "error-warning";
    case BusState::kPassive:
      return "error-passive";
    case BusState::kBusOff:
      return "bus-off";
    case BusState::kDown:
      return "interface down";
  }
  return "?";
}

bool RxPipeline::set_state(BusState s, std::int64_t timestamp_ns, TimestampSource src) noexcept {
  if (s == state_) {
    return true;
  }
  state_ = s;
  RxSample e{};
  e.timestamp_ns = timestamp_ns;
  e.source = src;
  e.kind = RxKind::kBusState;
  e.bus_state = s;
  return ring_->try_push(e);
}

bool RxPipeline::handle(const RxFrame& f) noexcept {
  ++frames_;
  if (f.frame.error()) {
    ++error_frames_;
    const ErrorFrameInfo e = classify_error_frame(f.frame);
    BusState next = state_;
    if (e.bus_off) {
      ++bus_off_;
      next = BusState::kBusOff;
    } else if (e.restarted || e.back_to_active) {
      restarts_ += e.restarted ? 1U : 0U;
      next = BusState::kActive;
    } else if (e.error_passive) {
      ++passive_;
      next = BusState::kPassive;
    } else if (e.error_warning) {
      ++warning_;
      next = BusState::kWarning;
    }
    return set_state(next, f.timestamp_ns, f.source);
  }
  const DecodeResult r = decoder_.decode(f.frame);
  if (!r.ok()) {
    return true;  // counted by the decoder, per frame
  }
  bool ok = true;
  if (state_ == BusState::kUnknown || state_ == BusState::kDown) {
    ok = set_state(BusState::kActive, f.timestamp_ns, f.source);
  }
  RxSample s{};
  s.timestamp_ns = f.timestamp_ns;
  s.source = f.source;
  s.kind = RxKind::kMessage;
  s.bus_state = state_;
  s.counter = r.counter;
  s.message = r.message;
  return ring_->try_push(s) && ok;
}

void RxPipeline::publish(const SocketCanStats* sock) noexcept {
  store(pub_.frames, frames_);
  store(pub_.decoded, decoder_.total_ok());
  store(pub_.decode_errors, decoder_.total_errors());
  store(pub_.unknown_id, decoder_.unknown_id());
  store(pub_.error_frames, error_frames_);
  store(pub_.bus_off, bus_off_);
  store(pub_.passive, passive_);
  store(pub_.warning, warning_);
  store(pub_.restarts, restarts_);
  store(pub_.outages, outages_);
  store(pub_.reopens, reopens_);
  if (sock != nullptr) {
    store(pub_.kernel_drops, sock->rx_kernel_drops);
    store(pub_.hw, sock->rx_hw_stamps);
    store(pub_.sw, sock->rx_sw_stamps);
  }
  pub_.state.store(state_, std::memory_order_relaxed);
}

RxCounters RxPipeline::counters() const noexcept {
  RxCounters c;
  c.frames = load(pub_.frames);
  c.decoded = load(pub_.decoded);
  c.decode_errors = load(pub_.decode_errors);
  c.unknown_id = load(pub_.unknown_id);
  c.error_frames = load(pub_.error_frames);
  c.bus_off = load(pub_.bus_off);
  c.error_passive = load(pub_.passive);
  c.error_warning = load(pub_.warning);
  c.restarts = load(pub_.restarts);
  c.outages = load(pub_.outages);
  c.reopens = load(pub_.reopens);
  c.kernel_drops = load(pub_.kernel_drops);
  c.hw_stamps = load(pub_.hw);
  c.sw_stamps = load(pub_.sw);
  c.ring_overflows = ring_->overflows();
  c.state = pub_.state.load(std::memory_order_relaxed);
  return c;
}

CanReceiver::CanReceiver(SpscRingRef<RxSample>& ring, const CanLayout& layout) noexcept
    : layout_{&layout}, pipe_{ring, layout} {}

CanReceiver::~CanReceiver() { stop(); }

CanOpenError CanReceiver::start(const Options& opt) {
  stop();
  opt_ = opt;
  id_count_ = 0;
  if (opt.ids.empty()) {
    for (std::size_t i = 0; i < layout_->message_count && id_count_ < ids_.size(); ++i) {
      if (!sent_by_velest(layout_->messages[i].kind)) {
        ids_[id_count_++] = layout_->messages[i].id;
      }
    }
  } else {
    for (const std::uint32_t id : opt.ids) {
      if (id_count_ < ids_.size()) {
        ids_[id_count_++] = id;
      }
    }
  }
  SocketCan::Config cfg;
  cfg.iface = opt.iface;
  cfg.rx_ids = std::span<const std::uint32_t>(ids_.data(), id_count_);
  cfg.rcvbuf_bytes = opt.rcvbuf_bytes;
  const CanOpenError e = sock_.open(cfg);
  if (e != CanOpenError::kNone) {
    return e;
  }
  opt_.iface = sock_.iface();  // the caller's string need not outlive start()
  timestamping_.store(sock_.timestamping(), std::memory_order_relaxed);
  stop_.store(false, std::memory_order_relaxed);
  thread_ = std::thread([this] { run(); });
  rt_priority_ = 0;
  for (const int prio : {opt.rt_priority, opt.rt_priority_fallback}) {  // best effort (needs CAP_SYS_NICE)
    sched_param sp{};
    sp.sched_priority = prio;
    if (prio > 0 && pthread_setschedparam(thread_.native_handle(), SCHED_FIFO, &sp) == 0) {
      rt_priority_ = prio;
      break;
    }
  }
  return CanOpenError::kNone;
}

void CanReceiver::stop() {
  stop_.store(true, std::memory_order_relaxed);
  if (thread_.joinable()) {
    thread_.join();
  }
}

RxCounters CanReceiver::counters() const noexcept { return pipe_.counters(); }

void CanReceiver::run() noexcept {
  constexpr int kPollMs = 50;
  std::array<RxFrame, SocketCan::kBatch> batch{};
  bool down = false;
  while (!stop_.load(std::memory_order_relaxed)) {
    if (!down) {
      const int n = sock_.receive(batch, kPollMs);
      for (int i = 0; i < n; ++i) {
        pipe_.handle(batch[static_cast<std::size_t>(i)]);
      }
      if (n < 0) {
        // -ENETDOWN (interface down), -ENODEV (interface removed) or another socket error:
        // close, count the outage, and try to reopen until it is back
        down = true;
        sock_.close();
        pipe_.count_outage();
        pipe_.set_state(BusState::kDown, now_realtime_ns(), TimestampSource::kNone);
      }
      pipe_.publish(&sock_.stats());
      continue;
    }
    for (int waited = 0; waited < opt_.reopen_interval_ms && !stop_.load(std::memory_order_relaxed);
         waited += kPollMs) {
      std::this_thread::sleep_for(std::chrono::milliseconds(kPollMs));
    }
    if (sock_.interface_up() && sock_.reopen() == CanOpenError::kNone) {
      down = false;
      pipe_.count_reopen();
      timestamping_.store(sock_.timestamping(), std::memory_order_relaxed);
      pipe_.decoder().reset_counters();  // frames were lost during the outage: resynchronise
      pipe_.publish(&sock_.stats());
    }
  }
}

bool ReplaySource::open(const char* path, std::FILE* report) noexcept {
  if (!reader_.open(path)) {
    return false;
  }
  reader_.report_to(report, path);
  have_pending_ = false;
  eof_ = false;
  started_ = false;
  return true;
}

void ReplaySource::only_interface(std::string_view iface) noexcept {
  iface_ = {};
  for (std::size_t i = 0; i < iface.size() && i + 1 < iface_.size(); ++i) {
    iface_[i] = iface[i];
  }
}

bool ReplaySource::fetch() noexcept {
  const std::string_view want{iface_.data()};
  while (reader_.next(pending_)) {
    if (want.empty() || pending_.interface() == want) {
      have_pending_ = true;
      return true;
    }
  }
  eof_ = true;
  return false;
}

std::size_t ReplaySource::pump_until(std::int64_t sim_time_ns) noexcept {
  sim_ns_ = sim_time_ns;
  std::size_t pushed = 0;
  SpscRingRef<RxSample>& ring = pipe_.ring();
  for (;;) {
    if (!have_pending_ && (eof_ || !fetch())) {
      break;
    }
    if (!started_) {
      first_ns_ = pending_.timestamp_ns;
      started_ = true;
    }
    if (pending_.timestamp_ns - first_ns_ > sim_time_ns) {
      break;
    }
    if (ring.size() + 2 > ring.capacity()) {
      break;  // a frame may push a state change and a sample: wait for room, never drop
    }
    const RxFrame f{pending_.timestamp_ns, TimestampSource::kLog, pending_.frame};
    pipe_.handle(f);
    have_pending_ = false;
    ++pushed;
  }
  pipe_.publish(nullptr);
  return pushed;
}

}  // namespace velest::drivers
