#include "bridge/link/robot_worker.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace brids::bridge {

using Clock = std::chrono::steady_clock;
using std::chrono::duration;
using std::chrono::duration_cast;
using std::chrono::milliseconds;

const char* ToString(LinkState s) {
  switch (s) {
    case LinkState::kDown:
      return "down";
    case LinkState::kConnecting:
      return "connecting";
    case LinkState::kUp:
      return "up";
    case LinkState::kDegraded:
      return "degraded";
  }
  return "?";
}

namespace {
milliseconds Ms(double seconds) { return milliseconds(static_cast<long>(seconds * 1000.0 + 0.5)); }

constexpr std::size_t kMaxPendingLog = 200;  // lines kept when nobody takes them
constexpr const char* kCauseText[] = {"replies rejected", "reply timeouts", "late replies flushed",
                                      "links lost"};

// 'c' scaled (both wheels alike, the curvature kept) so neither exceeds 'limit' (0 = none).
WheelCommand Capped(WheelCommand c, double limit) {
  const double m =
      std::max(std::abs(static_cast<double>(c.left)), std::abs(static_cast<double>(c.right)));
  if (limit <= 0 || m <= limit) return c;
  const double f = limit / m;
  return {static_cast<std::int16_t>(std::trunc(c.left * f)),
          static_cast<std::int16_t>(std::trunc(c.right * f))};
}
}  // namespace

double BlindWheelLimit(const config::Bridge& bridge, double mm_per_step) {
  const auto& c = bridge.control();
  const auto& t = bridge.timeouts();
  if (c.max_blind_travel_mm() <= 0) return 0;
  const double resume =
      std::max(t.reply_timeout_s() + t.resync_settle_s(), t.reconnect_backoff_s()) +
      t.cycle_period_s();
  return std::max(1.0, c.max_blind_travel_mm() / mm_per_step / (c.design_outage_s() + resume));
}

RobotWorker::RobotWorker(const config::RobotLink& link, const config::Bridge& bridge,
                         double mm_per_step)
    : link_config_(link),
      bridge_config_(bridge),
      where_("robot " + std::to_string(link.robot_id()) + " (" +
             (link.kind() == config::RobotLink::TCP
                  ? link.host() + ":" + std::to_string(link.port())
                  : link.device()) +
             ")"),
      codec_(MakeCodec(link.protocol())),
      backoff_(bridge.timeouts().reconnect_backoff_s()),
      blind_limit_(BlindWheelLimit(bridge, mm_per_step)),
      window_start_(Clock::now()) {}

RobotWorker::~RobotWorker() { Stop(); }

void RobotWorker::Start() {
  if (thread_.joinable()) return;
  thread_ = std::thread([this] { Run(); });
}

void RobotWorker::Command(WheelCommand command) {
  std::lock_guard lock(mu_);
  wanted_ = command;
  wanted_time_ = Clock::now();
}

void RobotWorker::SetActuators(const board::State& wanted) {
  std::lock_guard lock(mu_);
  board_wanted_ = wanted;
}

void RobotWorker::Stop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

RobotStatus RobotWorker::status() const {
  std::lock_guard lock(mu_);
  return status_;
}

std::vector<std::string> RobotWorker::TakeLog() {
  std::lock_guard lock(mu_);
  std::vector<std::string> out;
  out.swap(log_);
  return out;
}

void RobotWorker::Note(Cause cause, const std::string& reason) {
  if (cause_total_[cause]++ == 0) {
    if (log_.size() >= kMaxPendingLog) log_.erase(log_.begin());
    log_.push_back(where_ + ": first of the " + kCauseText[cause] + ": " + reason);
  }
  ++cause_window_[cause];
}

void RobotWorker::Summarise(Clock::time_point now) {
  const duration<double> period(bridge_config_.timeouts().link_log_period_s());
  if (now - window_start_ < period) return;
  std::string text;
  for (int c = 0; c < kCauses; ++c) {
    if (cause_window_[c] == 0) continue;
    text += (text.empty() ? "" : ", ") + std::to_string(cause_window_[c]) + " " + kCauseText[c];
  }
  if (!text.empty()) {
    char secs[32];
    std::snprintf(secs, sizeof secs, "%.0f", duration<double>(now - window_start_).count());
    if (log_.size() >= kMaxPendingLog) log_.erase(log_.begin());
    log_.push_back(where_ + ": " + text + " in the last " + secs + " s; link " +
                   ToString(status_.state) + ", " + std::to_string(status_.cycles_ok) +
                   " cycles ok in all (last problem: " + status_.last_error + ")");
  }
  cause_window_.fill(0);
  window_start_ = now;
}

void RobotWorker::SleepUntil(Clock::time_point t) {
  std::unique_lock lock(mu_);
  wake_.wait_until(lock, t, [this] { return stop_; });
}

void RobotWorker::Connect() {
  {
    std::lock_guard lock(mu_);
    status_.state = LinkState::kConnecting;
  }
  const auto& t = bridge_config_.timeouts();
  try {
    if (link_config_.kind() == config::RobotLink::TCP) {
      link_ = OpenTcp(link_config_.host(), link_config_.port(), Ms(t.connect_timeout_s()));
    } else {
      link_ = OpenSerial(link_config_.device(), link_config_.baud());
    }
    // Known state first: motors stopped.
    link_->Write(codec_->EncodeStop(), Ms(t.reply_timeout_s()));
    // Its reply (if the protocol has one) is not a cycle's: read it away until 20 ms of quiet.
    Bytes junk;
    const auto quiet_deadline = Clock::now() + Ms(t.reply_timeout_s());
    while (Clock::now() < quiet_deadline && link_->Read(junk, milliseconds(20)) > 0) {
    }
    if (!link_config_.actuator_device().empty() && !board_link_) {
      try {
        board_link_ = OpenSerial(link_config_.actuator_device(), link_config_.actuator_baud());
        board_sent_valid_ = false;
      } catch (const LinkError& e) {
        std::lock_guard lock(mu_);
        status_.last_error = std::string("actuator board: ") + e.what();
      }
    }
    backoff_ = duration<double>(t.reconnect_backoff_s());
    consecutive_timeouts_ = 0;
    confirmed_ = false;  // stop bytes only, until a complete reply confirms the link
    clean_needed_ = 0;
    std::lock_guard lock(mu_);
    status_.state = LinkState::kConnecting;
    ++status_.connects;
  } catch (const LinkError& e) {
    link_.reset();
    next_attempt_ = Clock::now() + duration_cast<Clock::duration>(backoff_);
    backoff_ = std::min(backoff_ * 2, duration<double>(t.reconnect_backoff_max_s()));
    std::lock_guard lock(mu_);
    status_.state = LinkState::kDown;
    status_.last_error = e.what();
  }
}

void RobotWorker::Disconnect(const std::string& why) {
  link_.reset();
  codec_->Abandon();
  next_attempt_ = Clock::now() + duration_cast<Clock::duration>(backoff_);
  backoff_ =
      std::min(backoff_ * 2, duration<double>(bridge_config_.timeouts().reconnect_backoff_max_s()));
  std::lock_guard lock(mu_);
  status_.state = LinkState::kDown;
  status_.last_error = why;
  Note(kReconnect, why + "; reconnecting");
}

void RobotWorker::Cycle() {
  const auto& t = bridge_config_.timeouts();
  WheelCommand command;
  {
    std::lock_guard lock(mu_);
    const bool fresh =
        wanted_time_ != Clock::time_point{} && Clock::now() - wanted_time_ <= Ms(t.watchdog_s());
    // Until a complete reply confirms the link (after a (re)connect, or kTimeoutsUntilStop
    // timeouts in a row), every cycle carries a stop: whatever comes through first after a
    // silent outage stops the robot.
    command = fresh && confirmed_ ? Capped(wanted_, blind_limit_) : WheelCommand{};
  }
  const std::size_t stale = link_->Drain();
  const Bytes out = codec_->EncodeCycle(command);
  const auto t0 = Clock::now();
  link_->Write(out, Ms(t.reply_timeout_s()));
  const auto deadline = t0 + Ms(t.reply_timeout_s());
  SensorSnapshot snap;
  FeedResult result = FeedResult::kPending;
  Bytes in;
  auto read_until = [&](Clock::time_point until, const auto& more) {
    while (more()) {
      const auto left = duration_cast<milliseconds>(until - Clock::now());
      if (left.count() <= 0) break;
      in.clear();
      if (link_->Read(in, left) > 0) {
        const FeedResult r = codec_->Feed(in, snap);
        if (result == FeedResult::kPending) result = r;
      }
    }
  };
  read_until(deadline, [&] { return result == FeedResult::kPending; });
  const auto t1 = Clock::now();
  const bool timed_out = result == FeedResult::kPending;
  if (timed_out) codec_->Abandon();
  // The rest of a timed-out or rejected reply may still come: drain it (a timed-out one up to
  // resync_settle_s more) so that it is never taken for the next cycle's reply.
  const std::uint64_t late_before = codec_->late_replies();
  if (codec_->Draining()) {
    read_until(timed_out ? Clock::now() + Ms(t.resync_settle_s()) : deadline,
               [&] { return codec_->Draining(); });
  }
  std::lock_guard lock(mu_);
  status_.sent = command;
  status_.unsolicited_bytes += stale;
  status_.rejections = codec_->rejections().count();
  status_.late_replies = codec_->late_replies();
  if (codec_->late_replies() != late_before) {
    Note(kLate, "a reply came after the " + std::to_string(Ms(t.reply_timeout_s()).count()) +
                    " ms reply timeout; discarded before the next command");
  }
  if (result == FeedResult::kComplete) {
    consecutive_timeouts_ = 0;
    confirmed_ = true;
    ++status_.cycles_ok;
    status_.reply_latency_ms = duration<double, std::milli>(t1 - t0).count();
    status_.sensors = snap;
    status_.sensors_time = t1;
    if (clean_needed_ > 0) --clean_needed_;
    status_.state = clean_needed_ == 0 ? LinkState::kUp : LinkState::kDegraded;
  } else if (result == FeedResult::kFailed) {
    consecutive_timeouts_ = 0;  // garbled, but the robot answered: not a dead link
    ++status_.failed_replies;
    clean_needed_ = kCleanCyclesForUp;
    status_.state = LinkState::kDegraded;
    status_.last_error = codec_->rejections().last();
    Note(kRejected, status_.last_error);
  } else {
    ++status_.timeouts;
    ++consecutive_timeouts_;
    // One timeout can be a hiccup; from the second in a row on, the link counts as silent.
    if (consecutive_timeouts_ >= kTimeoutsUntilStop) confirmed_ = false;
    clean_needed_ = kCleanCyclesForUp;
    status_.state = LinkState::kDegraded;
    status_.last_error =
        "reply timeout (" + std::to_string(Ms(t.reply_timeout_s()).count()) + " ms)";
    Note(kTimeout,
         "no complete reply within " + std::to_string(Ms(t.reply_timeout_s()).count()) + " ms");
  }
  Summarise(Clock::now());
}

void RobotWorker::ServiceBoard(Clock::time_point now) {
  if (!board_link_) return;
  board::State wanted;
  {
    std::lock_guard lock(mu_);
    wanted = board_wanted_;
  }
  try {
    const bool refresh =
        now - board_last_sent_ >= Ms(bridge_config_.timeouts().actuator_refresh_s());
    if (!board_sent_valid_ || !(wanted == board_sent_) || refresh) {
      std::string text;
      for (const auto& c : board::CommandsFor(wanted)) text += board::EncodeCommand(c);
      board_link_->Write(std::span(reinterpret_cast<const std::uint8_t*>(text.data()), text.size()),
                         milliseconds(50));
      board_sent_ = wanted;
      board_sent_valid_ = true;
      board_last_sent_ = now;
    }
    Bytes in;
    if (board_link_->Read(in, milliseconds(0)) > 0) {
      std::vector<std::string> bodies;
      board_parser_.Feed(in, bodies);
      std::lock_guard lock(mu_);
      status_.board_rejections = board_parser_.rejections().count();
      for (const auto& body : bodies) {
        auto r = board::ParseReply(body);
        if (auto* s = std::get_if<board::State>(&r)) {
          status_.board_state = *s;
        } else {
          status_.last_error = std::get<std::string>(r);
        }
      }
    }
  } catch (const LinkError& e) {
    board_link_.reset();
    std::lock_guard lock(mu_);
    status_.board_state.reset();
    status_.last_error = std::string("actuator board: ") + e.what();
  }
}

void RobotWorker::Run() {
  const auto period = Ms(bridge_config_.timeouts().cycle_period_s());
  auto next = Clock::now();
  while (true) {
    {
      std::lock_guard lock(mu_);
      if (stop_) break;
    }
    const auto now = Clock::now();
    if (!link_) {
      {
        std::lock_guard lock(mu_);
        Summarise(now);
      }
      if (now < next_attempt_) {
        SleepUntil(next_attempt_);
        continue;
      }
      Connect();
      next = Clock::now();
      continue;
    }
    try {
      Cycle();
      if (consecutive_timeouts_ >= bridge_config_.timeouts().timeouts_until_down()) {
        Disconnect(std::to_string(consecutive_timeouts_) + " consecutive reply timeouts");
        continue;
      }
    } catch (const LinkError& e) {
      Disconnect(e.what());
      continue;
    }
    ServiceBoard(Clock::now());
    next += period;
    if (next < Clock::now()) next = Clock::now();
    SleepUntil(next);
  }
  // Shutdown: stop the motors and switch the board off, best effort.
  if (link_) {
    try {
      link_->Write(codec_->EncodeStop(), milliseconds(100));
    } catch (const LinkError&) {
    }
  }
  if (board_link_) {
    try {
      const std::string s = board::EncodeCommand({board::Command::Kind::kStop});
      board_link_->Write(std::span(reinterpret_cast<const std::uint8_t*>(s.data()), s.size()),
                         milliseconds(100));
    } catch (const LinkError&) {
    }
  }
  link_.reset();
  board_link_.reset();
  std::lock_guard lock(mu_);
  status_.state = LinkState::kDown;
}

}  // namespace brids::bridge
