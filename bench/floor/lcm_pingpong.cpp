// peic_lcm_pingpong: the floor under the plant <-> controller round trip over LCM.
//
// Two processes on one LCM URL. `ping` publishes a robot state every --period-us, as the
// plant does, and times on its own clock (CLOCK_MONOTONIC) from publishing state k to
// receiving the command that echoes k; `pong` answers each state with that command, as the
// controller does, with no law in between. Both decode and validate with peic's codec.
// --mode says how each side waits for the other's message:
//   thread  as peic waits today (src/lcm/transport.cpp): peic::lcm::Node's receive thread in
//           lcm_handle(), a LatestValue mailbox; pong's main thread sleeps on the listener's
//           Doorbell (StateListener::wait_newer) and publishes, ping's main thread sleeps to its
//           next period and reads the command's receive time, as peic_plant does
//   handle  the main thread blocks in lcm_handle(); the handler answers (the bare ping-pong)
//   poll    ppoll() on lcm_get_fileno() up to the deadline, lcm_handle() in the caller's thread
//   socket  the caller's own UDP socket on the URL's group and port (ppoll + recv in the
//           caller's thread, LCM's small-message header parsed here); LCM only publishes
// With Debian's LCM (1.3.1), lcm_get_fileno() of a udpm URL is a pipe that LCM's own receive
// thread writes after it read the datagram: thread, handle and poll all wake that thread
// first; socket is the one mode with one wake-up per hop.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sched.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <lcm/lcm-cpp.hpp>

#include <atomic>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/cli.hpp"
#include "common/summary_json.hpp"
#include "peic/lcm/codec.hpp"
#include "peic/lcm/transport.hpp"
#include "peic/rt/histogram.hpp"
#include "peic/rt/periodic_clock.hpp"
#include "peic/rt/realtime.hpp"

namespace {

const char* kUsage =
    "usage: peic_lcm_pingpong --role ping|pong --mode thread|handle|poll|socket [options]\n"
    "The floor under peic's state -> command round trip: `pong` answers every robot state with the\n"
    "command that echoes it, `ping` publishes a state every --period-us and times the answer on its\n"
    "own clock. Start pong first (--ready-file), then ping; pong ends with ping's end-of-run states.\n"
    "Modes (how each side waits): thread = peic's transport (LCM receive thread, mailbox, doorbell);\n"
    "handle = blocking lcm_handle(); poll = ppoll(lcm_get_fileno()) + lcm_handle() in the caller's\n"
    "thread; socket = the caller's own UDP socket (one wake-up per hop; LCM only publishes).";
const char* kFooter =
    "Exit status: 0 done, 1 LCM or the socket could not start, or real time was required and not had,\n"
    "or ping got no answer at all, 2 usage.";

constexpr const char* kStateChannel = "PEIC_STATE";
constexpr const char* kCommandChannel = "PEIC_COMMAND";
constexpr int kSent = 1024;       // ping's ring of send times, by sequence
constexpr int kEndStates = 5;     // end-of-run states ping sends after the last timed one

std::atomic<bool> g_stop{false};
void on_signal(int) { g_stop.store(true); }
void on_alarm(int) {}  // interrupts a blocking read (handle mode's guard), nothing else

struct Options {
  std::string role, mode, url = peic::lcm::kDefaultUrl, json, ready_file, rt_policy = "ignore";
  double period_us = 2500.0, duration_s = 10.0, idle_s = 5.0, substep_us = 0.0;
  int warmup = 40, joints = 2, inputs = 1, priority = 80, cpu = -1;
  bool receive_threads_inherit = false;  // pong, thread mode: real time before subscribing
};

/// The URL's group and port and its recv_buf_size (udpm://GROUP:PORT?...); false if not udpm.
bool parse_udpm(const std::string& url, std::string& group, int& port, int& recv_buf) {
  const std::string scheme = "udpm://";
  if (url.compare(0, scheme.size(), scheme) != 0) return false;
  const std::string rest = url.substr(scheme.size());
  const auto colon = rest.find(':'), query = rest.find('?');
  if (colon == std::string::npos) return false;
  group = rest.substr(0, colon);
  port = std::atoi(rest.substr(colon + 1, query == std::string::npos ? std::string::npos : query - colon - 1).c_str());
  recv_buf = 0;
  if (const auto r = rest.find("recv_buf_size="); r != std::string::npos) recv_buf = std::atoi(rest.c_str() + r + 14);
  return port > 0;
}

/// A UDP socket bound to the URL's port and joined to its group (as LCM's own receive socket).
int open_group_socket(const std::string& url) {
  std::string group;
  int port = 0, recv_buf = 0;
  if (!parse_udpm(url, group, port, recv_buf)) {
    std::fprintf(stderr, "peic_lcm_pingpong: --mode socket needs a udpm://GROUP:PORT URL, got '%s'\n", url.c_str());
    return -1;
  }
  const int fd = ::socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return -1;
  const int one = 1, zero = 0;
  setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (recv_buf > 0) setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &recv_buf, sizeof recv_buf);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<std::uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_ANY);
  ip_mreq mreq{};
  inet_pton(AF_INET, group.c_str(), &mreq.imr_multiaddr);
  mreq.imr_interface.s_addr = htonl(INADDR_ANY);
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0 ||
      setsockopt(fd, IPPROTO_IP, IP_ADD_MEMBERSHIP, &mreq, sizeof mreq) != 0) {
    std::fprintf(stderr, "peic_lcm_pingpong: cannot bind or join %s:%d: %s\n", group.c_str(), port, std::strerror(errno));
    ::close(fd);
    return -1;
  }
#ifdef IP_MULTICAST_ALL
  setsockopt(fd, IPPROTO_IP, IP_MULTICAST_ALL, &zero, sizeof zero);  // only the group joined
#endif
  (void)zero;
  return fd;
}

/// One datagram of LCM's small-message format ("LC02", sequence, channel, NUL, payload):
/// the channel and the payload, or false (another format, e.g. a fragment).
bool parse_lcm_datagram(const std::uint8_t* b, int n, const char*& channel, const std::uint8_t*& data, int& size) {
  if (n < 9) return false;
  std::uint32_t magic;
  std::memcpy(&magic, b, 4);
  if (ntohl(magic) != 0x4c433032u) return false;
  const auto* end = static_cast<const std::uint8_t*>(std::memchr(b + 8, 0, static_cast<std::size_t>(n - 8)));
  if (!end) return false;
  channel = reinterpret_cast<const char*>(b + 8);
  data = end + 1;
  size = static_cast<int>(b + n - data);
  return true;
}

/// Waits for fd to be readable until until_ns (CLOCK_MONOTONIC); true if it is.
bool wait_readable(int fd, std::int64_t until_ns) {
  const std::int64_t left = until_ns - peic::rt::monotonic_ns();
  if (left <= 0) return false;
  pollfd p{fd, POLLIN, 0};
  const timespec ts = peic::rt::to_timespec(left);
  return ::ppoll(&p, 1, &ts, nullptr) > 0 && (p.revents & POLLIN);
}

/// The scheduling policy of each of this process's threads (what ran FIFO and what did not).
peic::cli::Json thread_policies() {
  peic::cli::Json out = peic::cli::Json::array();
  DIR* d = ::opendir("/proc/self/task");
  if (!d) return out;
  while (dirent* e = ::readdir(d)) {
    if (e->d_name[0] == '.') continue;
    const int tid = std::atoi(e->d_name);
    std::string comm, line, cpus;
    std::ifstream(std::string("/proc/self/task/") + e->d_name + "/comm") >> comm;
    std::ifstream status(std::string("/proc/self/task/") + e->d_name + "/status");
    while (std::getline(status, line))
      if (line.rfind("Cpus_allowed_list:", 0) == 0) cpus = line.substr(line.find_first_not_of(" \t", 18));
    sched_param sp{};
    const int pol = sched_getscheduler(tid);
    sched_getparam(tid, &sp);
    out.push_back({{"tid", tid},
                   {"comm", comm},
                   {"policy", pol == SCHED_FIFO ? "fifo" : pol == SCHED_RR ? "rr" : "other"},
                   {"priority", sp.sched_priority},
                   {"cpus", cpus}});
  }
  ::closedir(d);
  return out;
}

/// The messages of both roles, preallocated; encode into a reusable buffer.
struct Messages {
  explicit Messages(const Options& o) {
    state.sender_id = 1;
    state.num_joints = static_cast<int8_t>(o.joints);
    state.position.assign(o.joints, 0.1);
    state.velocity.assign(o.joints, 0.0);
    state.applied_input.assign(o.joints, 0.0);
    command.sender_id = 2;
    command.num_inputs = static_cast<int8_t>(o.inputs);
    command.input.assign(o.inputs, 0.0);
    buf.resize(static_cast<std::size_t>(std::max(state.getEncodedSize(), command.getEncodedSize())) + 64);
  }
  int encode_state(std::int64_t k, bool end, double period_us) {
    state.sequence = k;
    state.utime = static_cast<std::int64_t>(k * period_us);
    state.status = end ? peic::lcmt_robot_state::STATUS_END_OF_RUN : 0;
    return state.encode(buf.data(), 0, static_cast<int>(buf.size()));
  }
  int encode_answer(const peic::lcmt_robot_state& s) {
    command.utime = s.utime;
    command.sequence = s.sequence;
    command.mode = peic::lcmt_robot_command::MODE_RUN;
    command.controller_utime = peic::rt::monotonic_ns() / 1000;
    return command.encode(buf.data(), 0, static_cast<int>(buf.size()));
  }
  peic::lcmt_robot_state state{}, in_state{};
  peic::lcmt_robot_command command{}, in_command{};
  std::vector<std::uint8_t> buf;
  std::int64_t answered = 0;  // pong
};

// ---------------------------------------------------------------------------- pong

/// pong's --json: what it answered and how its threads were scheduled.
void write_pong_json(const Options& o, std::int64_t answered, const peic::cli::Json& threads) {
  if (o.json.empty()) return;
  peic::cli::Json j;
  j["program"] = "peic_lcm_pingpong";
  j["role"] = "pong";
  j["mode"] = o.mode;
  j["answered"] = answered;
  j["threads"] = threads;
  peic::cli::write_json_file(o.json, j);
}

/// Answers one state message; true when it was the ping's end of run.
bool answer(lcm_t* lc, Messages& m, const Options& o, const void* data, int size) {
  if (peic::lcm::decode_state(data, size, m.in_state, o.joints) != peic::lcm::DecodeStatus::kOk) return false;
  if (m.in_state.status & peic::lcmt_robot_state::STATUS_END_OF_RUN) return true;
  const int len = m.encode_answer(m.in_state);
  if (len > 0) lcm_publish(lc, kCommandChannel, m.buf.data(), static_cast<unsigned>(len));
  ++m.answered;
  return false;
}

struct PongHandler {
  lcm_t* lc;
  Messages* m;
  const Options* o;
  bool ended = false;
  std::int64_t last_ns = 0;
  static void on_state(const lcm_recv_buf_t* rbuf, const char*, void* user) {
    auto* h = static_cast<PongHandler*>(user);
    h->last_ns = peic::rt::monotonic_ns();
    h->ended |= answer(h->lc, *h->m, *h->o, rbuf->data, static_cast<int>(rbuf->data_size));
  }
};

int run_pong(const Options& o, const std::function<void()>& ready) {
  Messages m(o);
  const std::int64_t idle_ns = static_cast<std::int64_t>(o.idle_s * 1e9);
  if (o.mode == "thread") {
    // peic_controller's order: subscribe (LCM starts its own receive thread), real time (this
    // thread), then peic's receive thread; --receive-threads-inherit: real time first, so both
    // receive threads run on this thread's CPU at its priority
    const peic::rt::RealtimeOptions rto{peic::rt::parse_realtime_policy(o.rt_policy), o.priority, 256 * 1024, o.cpu};
    if (o.receive_threads_inherit && !peic::rt::configure_realtime(rto).ok) return 1;
    peic::lcm::Node node(o.url);
    peic::lcm::StateListener states(node, kStateChannel, o.joints);
    if (!o.receive_threads_inherit && !peic::rt::configure_realtime(rto).ok) return 1;
    node.start();
    ready();
    peic::lcm::StateSample s;
    std::uint64_t version = 0;
    std::int64_t last_ns = peic::rt::monotonic_ns();
    while (!g_stop.load()) {
      if (!states.wait_newer(s, &version, peic::rt::monotonic_ns() + 200'000'000)) {
        if (peic::rt::monotonic_ns() - last_ns > idle_ns) break;
        continue;
      }
      last_ns = peic::rt::monotonic_ns();
      if (s.status & peic::lcmt_robot_state::STATUS_END_OF_RUN) break;
      m.command.utime = s.utime;
      m.command.sequence = s.sequence;
      m.command.mode = peic::lcmt_robot_command::MODE_RUN;
      m.command.controller_utime = last_ns / 1000;
      const int len = m.command.encode(m.buf.data(), 0, static_cast<int>(m.buf.size()));
      if (len > 0) node.publish_raw(kCommandChannel, m.buf.data(), len);
      ++m.answered;
    }
    const peic::cli::Json threads = thread_policies();
    node.stop();
    write_pong_json(o, m.answered, threads);
    return 0;
  }
  // handle, poll, socket: everything in this thread; real time first, so LCM's own receive
  // thread (created at subscribe) inherits it
  const peic::rt::RealtimeOptions rto{peic::rt::parse_realtime_policy(o.rt_policy), o.priority, 256 * 1024, o.cpu};
  if (!peic::rt::configure_realtime(rto).ok) return 1;
  lcm_t* lc = lcm_create(o.url.c_str());
  if (!lc) return 1;
  PongHandler h{lc, &m, &o};
  h.last_ns = peic::rt::monotonic_ns();
  int sock = -1;
  if (o.mode == "socket") {
    sock = open_group_socket(o.url);
    if (sock < 0) return 1;
  } else {
    lcm_subscribe(lc, kStateChannel, &PongHandler::on_state, &h);
  }
  const int fd = o.mode == "poll" ? lcm_get_fileno(lc) : sock;
  ready();
  std::vector<std::uint8_t> dgram(65536);
  while (!g_stop.load() && !h.ended) {
    if (o.mode == "handle") {
      lcm_handle(lc);  // a signal ends it (EINTR)
      continue;
    }
    if (!wait_readable(fd, peic::rt::monotonic_ns() + 200'000'000)) {
      if (peic::rt::monotonic_ns() - h.last_ns > idle_ns) break;
      continue;
    }
    if (o.mode == "poll") {
      lcm_handle(lc);
      continue;
    }
    const ssize_t n = ::recv(sock, dgram.data(), dgram.size(), MSG_DONTWAIT);
    const char* channel;
    const std::uint8_t* data;
    int size;
    if (n > 0 && parse_lcm_datagram(dgram.data(), static_cast<int>(n), channel, data, size) &&
        std::strcmp(channel, kStateChannel) == 0) {
      h.last_ns = peic::rt::monotonic_ns();
      h.ended = answer(lc, m, o, data, size);
    }
  }
  const peic::cli::Json threads = thread_policies();
  if (sock >= 0) ::close(sock);
  lcm_destroy(lc);
  write_pong_json(o, m.answered, threads);
  return 0;
}

// ---------------------------------------------------------------------------- ping

struct PingState {
  PingState(const Options* opt, Messages* msgs) : o(opt), m(msgs) {}
  const Options* o;
  Messages* m;
  std::vector<std::int64_t> sent_ns = std::vector<std::int64_t>(kSent, 0);
  std::int64_t last_answered = -1, timed_from = 0;
  peic::rt::LatencyHistogram round_trip;
  std::int64_t answered = 0;
  /// A command received at receive_ns: its round trip, the first answer of each state only.
  void on_command(const void* data, int size, std::int64_t receive_ns) {
    if (peic::lcm::decode_command(data, size, m->in_command, o->inputs) != peic::lcm::DecodeStatus::kOk) return;
    record(m->in_command.sequence, receive_ns);
  }
  void record(std::int64_t seq, std::int64_t receive_ns) {
    if (seq <= last_answered || seq < 0) return;
    const std::int64_t t0 = sent_ns[seq % kSent];
    if (t0 <= 0 || receive_ns < t0) return;
    last_answered = seq;
    if (seq < timed_from) return;
    ++answered;
    round_trip.record((receive_ns - t0) * 1e-3);
  }
  static void on_lcm(const lcm_recv_buf_t* rbuf, const char*, void* user) {
    static_cast<PingState*>(user)->on_command(rbuf->data, static_cast<int>(rbuf->data_size), peic::rt::monotonic_ns());
  }
};

int run_ping(const Options& o, const std::function<void()>& ready) {
  Messages m(o);
  PingState ps(&o, &m);
  ps.timed_from = o.warmup;
  const std::int64_t period_ns = static_cast<std::int64_t>(o.period_us * 1e3);
  const std::int64_t count = o.warmup + static_cast<std::int64_t>(o.duration_s * 1e6 / o.period_us);
  std::int64_t sent = 0;
  // thread: peic_plant's transport (Node + CommandListener, its order: subscribe, start)
  std::unique_ptr<peic::lcm::Node> node;
  std::unique_ptr<peic::lcm::CommandListener> commands;
  lcm_t* lc = nullptr;
  int sock = -1, fd = -1;
  const peic::rt::RealtimeOptions rto{peic::rt::parse_realtime_policy(o.rt_policy), o.priority, 256 * 1024, o.cpu};
  if (!peic::rt::configure_realtime(rto).ok) return 1;
  if (o.mode == "thread") {
    node = std::make_unique<peic::lcm::Node>(o.url);
    commands = std::make_unique<peic::lcm::CommandListener>(*node, kCommandChannel, o.inputs);
    node->start();
  } else {
    lc = lcm_create(o.url.c_str());
    if (!lc) return 1;
    if (o.mode == "socket") {
      sock = open_group_socket(o.url);
      if (sock < 0) return 1;
      fd = sock;
    } else {
      lcm_subscribe(lc, kCommandChannel, &PingState::on_lcm, &ps);
      fd = lcm_get_fileno(lc);
    }
  }
  if (o.mode == "handle") {
    struct sigaction sa{};
    sa.sa_handler = on_alarm;  // no SA_RESTART: the read in lcm_handle returns EINTR
    sigaction(SIGALRM, &sa, nullptr);
  }
  ready();
  auto publish = [&](const void* data, int len) {
    if (node) node->publish_raw(kStateChannel, data, len);
    else lcm_publish(lc, kStateChannel, data, static_cast<unsigned>(len));
  };
  peic::lcm::CommandSample cmd;
  std::uint64_t cmd_version = 0;
  std::vector<std::uint8_t> dgram(65536);
  const std::int64_t t_start = peic::rt::monotonic_ns() + period_ns;
  const std::int64_t substep_ns = static_cast<std::int64_t>(o.substep_us * 1e3);
  // the end of the wait that starts now, at most `until`: the next substep (as peic_plant
  // --realtime wakes for each physics step) or, without substeps, `until` itself
  const auto slice_end = [&](std::int64_t until) {
    if (substep_ns <= 0) return until;
    const std::int64_t now = peic::rt::monotonic_ns();
    return std::min(until, t_start + ((now - t_start) / substep_ns + 1) * substep_ns);
  };
  for (std::int64_t k = 0; k < count + kEndStates && !g_stop.load(); ++k) {
    const std::int64_t tick = t_start + k * period_ns, next = tick + period_ns;
    while (peic::rt::monotonic_ns() < tick && !g_stop.load()) peic::rt::sleep_until_ns(slice_end(tick));
    if (commands && commands->read_newer(cmd, &cmd_version)) ps.record(cmd.sequence, cmd.receive_ns);
    const bool end = k >= count;
    const int len = m.encode_state(k, end, o.period_us);
    ps.sent_ns[k % kSent] = peic::rt::monotonic_ns();
    publish(m.buf.data(), len);
    ++sent;
    if (end || node) continue;  // thread: the receive thread stamps the answer
    // wait in this thread for the answer to k, at most until the next period
    while (ps.last_answered < k && peic::rt::monotonic_ns() < next && !g_stop.load()) {
      if (o.mode == "handle") {
        const std::int64_t left_us = (slice_end(next) - peic::rt::monotonic_ns()) / 1000;
        if (left_us <= 0) continue;
        itimerval it{};
        it.it_value.tv_usec = static_cast<suseconds_t>(left_us);
        setitimer(ITIMER_REAL, &it, nullptr);  // the guard: a lost answer ends the wait
        lcm_handle(lc);
        itimerval off{};
        setitimer(ITIMER_REAL, &off, nullptr);
        continue;
      }
      if (!wait_readable(fd, slice_end(next))) continue;
      if (o.mode == "poll") {
        lcm_handle(lc);
        continue;
      }
      const ssize_t n = ::recv(sock, dgram.data(), dgram.size(), MSG_DONTWAIT);
      const std::int64_t now = peic::rt::monotonic_ns();
      const char* channel;
      const std::uint8_t* data;
      int size;
      if (n > 0 && parse_lcm_datagram(dgram.data(), static_cast<int>(n), channel, data, size) &&
          std::strcmp(channel, kCommandChannel) == 0)
        ps.on_command(data, size, now);
    }
  }
  if (commands) {
    peic::rt::sleep_until_ns(peic::rt::monotonic_ns() + period_ns);
    if (commands->read_newer(cmd, &cmd_version)) ps.record(cmd.sequence, cmd.receive_ns);
  }
  peic::cli::Json threads = thread_policies();
  if (node) node->stop();
  if (sock >= 0) ::close(sock);
  if (lc) lcm_destroy(lc);

  const std::int64_t timed = std::max<std::int64_t>(0, std::min(sent, count) - o.warmup);
  peic::cli::Json j;
  j["program"] = "peic_lcm_pingpong";
  j["mode"] = o.mode;
  j["url"] = o.url;
  j["period_us"] = o.period_us;
  j["timed"] = timed;
  j["answered"] = ps.answered;
  j["lost"] = timed - ps.answered;
  j["round_trip_us"] = peic::cli::percentiles(ps.round_trip);
  j["threads"] = threads;
  const auto& rt = ps.round_trip;
  std::printf("peic_lcm_pingpong %s: %lld states, %lld answered; round trip [us] p50 %.0f p99 %.0f p99.9 %.0f max %.0f\n",
              o.mode.c_str(), static_cast<long long>(timed), static_cast<long long>(ps.answered), rt.percentile(0.5),
              rt.percentile(0.99), rt.percentile(0.999), rt.max());
  if (!o.json.empty()) peic::cli::write_json_file(o.json, j);
  return ps.answered > 0 ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  peic::cli::App app("peic_lcm_pingpong", kUsage, kFooter);
  Options o;
  app.add_option("--role", o.role, "ping (times the round trip) | pong (answers)")
      ->required()
      ->option_text("ROLE")
      ->check(peic::cli::one_of({"ping", "pong"}));
  app.add_option("--mode", o.mode, "thread | handle | poll | socket (see above)")
      ->required()
      ->option_text("MODE")
      ->check(peic::cli::one_of({"thread", "handle", "poll", "socket"}));
  app.add_option("--lcm-url", o.url, std::string("(default ") + peic::lcm::kDefaultUrl + ")")->option_text("URL");
  app.add_option("--period-us", o.period_us, "ping: time between states (default 2500, the Furuta's 400 Hz)")
      ->option_text("US")
      ->check(peic::cli::in_range(50, 1e7));
  app.add_option("--substep-us", o.substep_us,
                 "ping: wake every US between the states, as peic_plant --realtime wakes for each physics\n"
                 "step (bench/loop passes the plant's timestep; default 0: sleep the whole period)")
      ->option_text("US")
      ->check(peic::cli::in_range(0, 1e7));
  app.add_option("--duration", o.duration_s, "ping: seconds of timed states after the warm-up (default 10)")
      ->option_text("S")
      ->check(peic::cli::in_range(0.01, 86400));
  app.add_option("--warmup", o.warmup, "ping: first states not timed (default 40)")
      ->option_text("N")
      ->check(peic::cli::in_range(0, 1e6));
  app.add_option("--joints", o.joints, "joints in a state (default 2, the Furuta's)")
      ->option_text("N")
      ->check(peic::cli::in_range(1, peic::lcm::kMaxJoints));
  app.add_option("--inputs", o.inputs, "inputs in a command (default 1)")
      ->option_text("N")
      ->check(peic::cli::in_range(1, peic::lcm::kMaxJoints));
  app.add_option("--idle-s", o.idle_s, "pong: stop after S seconds without a state (default 5)")
      ->option_text("S")
      ->check(peic::cli::positive());
  app.add_option("--realtime", o.rt_policy, "ignore (default) | preferred | required: mlockall and SCHED_FIFO")
      ->option_text("POLICY")
      ->check(peic::cli::one_of({"ignore", "preferred", "required"}));
  app.add_option("--priority", o.priority, "SCHED_FIFO priority with --realtime (default 80)")
      ->option_text("P")
      ->check(peic::cli::in_range(1, 99));
  app.add_option("--cpu", o.cpu, "pin the main thread to this CPU (default: not pinned)")
      ->option_text("N")
      ->check(peic::cli::in_range(0, 4095));
  app.add_flag("--receive-threads-inherit", o.receive_threads_inherit,
               "pong, thread mode: real time (--realtime, --cpu) before subscribing, so LCM's receive thread and\n"
               "peic's run on the main thread's CPU at its priority (peic_controller subscribes first)");
  app.add_option("--json", o.json, "write the figures (ping) and each thread's scheduling policy here")
      ->option_text("FILE");
  app.add_option("--ready-file", o.ready_file, "written once subscribed and waiting (peic.launch)")->option_text("FILE");
  app.parse_or_exit(argc, argv);
  struct sigaction sa{};
  sa.sa_handler = on_signal;  // no SA_RESTART: a blocking lcm_handle() returns and sees the stop
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  const auto ready = [&] {
    if (!o.ready_file.empty()) peic::cli::write_ready_file(o.ready_file, "peic_lcm_pingpong");
  };
  try {
    return o.role == "pong" ? run_pong(o, ready) : run_ping(o, ready);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "peic_lcm_pingpong: %s\n", e.what());
    return 1;
  }
}
