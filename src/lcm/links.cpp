#include "peic/lcm/links.hpp"

#include <lcm/lcm-cpp.hpp>

#include <algorithm>
#include <cstdio>

#include "peic/core/error.hpp"
#include "peic/rt/periodic_clock.hpp"

namespace peic::lcm {

// rt's words for the messages' constants are the same numbers.
static_assert(int{rt::kStatusWatchdogZeroInput} == int{lcmt_robot_state::STATUS_WATCHDOG_ZERO_INPUT});
static_assert(int{rt::kStatusInputSaturated} == int{lcmt_robot_state::STATUS_INPUT_SATURATED});
static_assert(int{rt::kStatusJointLimit} == int{lcmt_robot_state::STATUS_JOINT_LIMIT});
static_assert(int{rt::kStatusSensorFault} == int{lcmt_robot_state::STATUS_SENSOR_FAULT});
static_assert(int{rt::kStatusPlantFault} == int{lcmt_robot_state::STATUS_PLANT_FAULT});
static_assert(int{rt::kStatusEndOfRun} == int{lcmt_robot_state::STATUS_END_OF_RUN});
static_assert(static_cast<int>(rt::CommandMode::kRun) == lcmt_robot_command::MODE_RUN);
static_assert(static_cast<int>(rt::CommandMode::kSafeStop) == lcmt_robot_command::MODE_SAFE_STOP);
static_assert(static_cast<int>(rt::CommandMode::kShutdown) == lcmt_robot_command::MODE_SHUTDOWN);

LcmControlLink::LcmControlLink(Node& node, const LinkChannels& channels, const RobotDescription& robot,
                               std::int32_t sender_id, std::int32_t plant_id)
    : node_(node),
      command_channel_(channels.command),
      robot_(robot),
      N_(robot.dof()),
      n_(robot.num_actuated),
      states_(node, channels.state, robot.dof(), plant_id) {
  if (N_ > kMaxDof) throw Error("LcmControlLink: more joints than peic's kMaxDof");
  joint_q_.setZero(N_);
  joint_qd_.setZero(N_);
  msg_.sender_id = sender_id;
  msg_.num_inputs = static_cast<int8_t>(n_);
  msg_.input.assign(n_, 0.0);
  buf_.resize(static_cast<std::size_t>(msg_.getEncodedSize()) + 64);
}

bool LcmControlLink::receive(rt::RobotState& s, std::int64_t until_ns) noexcept {
  if (!states_.wait_newer(sample_, &version_, until_ns)) return false;
  s.utime = sample_.utime;
  s.sequence = sample_.sequence;
  s.receive_ns = sample_.receive_ns;
  s.status = sample_.status;
  s.finite = sample_.valid;
  for (int i = 0; i < N_; ++i) {
    joint_q_[i] = sample_.position[i];
    joint_qd_[i] = sample_.velocity[i];
  }
  // LCM states carry joint (encoder) coordinates; the controller works in model coordinates.
  robot_.to_model(joint_q_, s.q);
  robot_.to_model(joint_qd_, s.qd);
  s.u.resize(0);
  return true;
}

void LcmControlLink::send(const rt::RobotState& answering, rt::CommandMode mode, const VecNd& u) noexcept {
  msg_.utime = answering.utime;
  msg_.sequence = answering.sequence;
  msg_.mode = static_cast<int8_t>(mode);
  msg_.controller_utime = rt::monotonic_ns() / 1000;
  const bool run = mode == rt::CommandMode::kRun;
  for (int i = 0; i < n_; ++i) msg_.input[i] = run && i < u.size() ? u[i] : 0.0;
  const int len = msg_.encode(buf_.data(), 0, static_cast<int>(buf_.size()));
  if (len > 0) node_.lcm().publish(command_channel_, buf_.data(), static_cast<unsigned>(len));
}

StateRecord::StateRecord(std::size_t states, std::size_t bytes_each) {
  bytes_.reserve(states * bytes_each);
  utimes_.reserve(states);
  ends_.reserve(states);
}

void StateRecord::add(std::int64_t utime, const std::uint8_t* data, int size) noexcept {
  if (size <= 0 || utimes_.size() == utimes_.capacity() || bytes_.size() + size > bytes_.capacity()) {
    ++dropped_;  // full: never a reallocation on the real-time path
    return;
  }
  bytes_.insert(bytes_.end(), data, data + size);
  utimes_.push_back(utime);
  ends_.push_back(bytes_.size());
}

void StateRecord::write(const std::string& path, const std::string& channel) const {
  const std::string tmp = path + ".tmp";
  bool ok = false;
  {
    ::lcm::LogFile out(tmp, "w");
    ok = out.good();
    std::size_t begin = 0;
    for (std::size_t i = 0; ok && i < utimes_.size(); ++i) {
      ::lcm::LogEvent ev;
      ev.eventnum = static_cast<int64_t>(i);
      ev.timestamp = utimes_[i];
      ev.channel = channel;
      ev.datalen = static_cast<int32_t>(ends_[i] - begin);
      ev.data = const_cast<std::uint8_t*>(bytes_.data() + begin);
      ok = out.writeEvent(&ev) == 0;
      begin = ends_[i];
    }
  }
  if (!ok || std::rename(tmp.c_str(), path.c_str()) != 0) throw FileError(path, "could not write the state log");
}

LcmPlantLink::LcmPlantLink(Node& node, const LinkChannels& channels, int num_joints, int num_inputs,
                           std::int32_t sender_id, std::int32_t controller_id, StateRecord* record)
    : node_(node),
      state_channel_(channels.state),
      N_(num_joints),
      n_(num_inputs),
      record_(record),
      commands_(node, channels.command, num_inputs, controller_id) {
  if (N_ > kMaxDof || n_ > N_) throw Error("LcmPlantLink: joints beyond peic's kMaxDof, or more inputs than joints");
  msg_.sender_id = sender_id;
  msg_.num_joints = static_cast<int8_t>(N_);
  msg_.position.assign(N_, 0.0);
  msg_.velocity.assign(N_, 0.0);
  msg_.applied_input.assign(N_, 0.0);
  buf_.resize(static_cast<std::size_t>(msg_.getEncodedSize()) + 64);
}

void LcmPlantLink::publish(const rt::RobotState& s, bool repeat) noexcept {
  if (!repeat) {
    msg_.utime = s.utime;
    msg_.sequence = s.sequence;
    msg_.status = s.status;
    for (int i = 0; i < N_; ++i) {
      msg_.position[i] = i < s.q.size() ? s.q[i] : 0.0;
      msg_.velocity[i] = i < s.qd.size() ? s.qd[i] : 0.0;
      msg_.applied_input[i] = i < n_ && i < s.u.size() ? s.u[i] : 0.0;
    }
    len_ = msg_.encode(buf_.data(), 0, static_cast<int>(buf_.size()));
  }
  if (len_ <= 0) return;
  node_.lcm().publish(state_channel_, buf_.data(), static_cast<unsigned>(len_));
  if (!repeat && record_) record_->add(msg_.utime, buf_.data(), len_);
}

bool LcmPlantLink::receive(rt::RobotCommand& c) noexcept {
  if (!commands_.read_newer(sample_, &version_)) return false;
  c.sequence = sample_.sequence;
  c.receive_ns = sample_.receive_ns;
  c.mode = static_cast<rt::CommandMode>(sample_.mode);
  c.u.resize(n_);
  for (int i = 0; i < n_; ++i) c.u[i] = sample_.input[i];
  return true;
}

}  // namespace peic::lcm
