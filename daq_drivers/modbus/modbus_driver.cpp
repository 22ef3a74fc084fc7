// SPDX-License-Identifier: Apache-2.0
// modbus: polls a Modbus-TCP acquisition module with libmodbus at rate_hz.
// The register map is contiguous: the robot's scan channels after t (yaw,
// shoulder, elbow, act_ab, act_de, then the strains), or the module's own
// `channels`, then `extra`, start at
// `first_register`, each one register (int16 / uint16) or two (float32,
// high word first), read as holding or input registers; value = raw *
// scale + offset. When the module drops the connection the driver keeps
// polling on schedule and reconnects; polls that failed are left out of the
// sequence numbers, so every sink counts them as the board's gaps.
#include <modbus/modbus.h>
#include <strainflow/channels.hpp>
#include <strainflow/plugin.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <ctime>

namespace {

constexpr sf_param_desc kParams[] = {
    sf::param_string("host", "127.0.0.1", "the module's address"),
    sf::param_int("port", "", "502", 1, 65535, "Modbus-TCP port"),
    sf::param_int("unit_id", "", "1", 0, 255, "Modbus unit (slave) id"),
    sf::param_double("rate_hz", "Hz", "100", 0.1, 10000, "polls per second (one scan each)"),
    sf::param_enum("register_type", "holding|input", "holding", "function 3 (holding) or 4 (input registers)"),
    sf::param_int("first_register", "", "0", 0, 65535, "address of the first mapped channel"),
    sf::param_enum("format", "int16|uint16|float32", "int16",
                   "register format (float32: two registers, high word first)"),
    sf::param_double("scale", "", "1e-6", -1e12, 1e12, "value = raw * scale + offset (1e-6: microstrain registers)"),
    sf::param_double("offset", "", "0", -1e12, 1e12, "added after scaling"),
    sf::param_list("channels", "",
                   "the module's channel names in register order (default: the robot's scan channels after t; "
                   "name them with condition's channel_map)"),
    sf::param_list("extra", "", "channels mapped after those (comma-separated)"),
    sf::param_double("response_timeout_ms", "ms", "200", 1, 60000, "how long a poll waits for the module"),
};

class Modbus : public sf::Node {
 public:
  Modbus(const sf::Params& p, const sf_robot& robot) {
    host_ = p.str("host");
    port_ = static_cast<int>(p.integer("port"));
    unit_ = static_cast<int>(p.integer("unit_id"));
    rate_ = p.num("rate_hz");
    input_regs_ = p.str("register_type") == "input";
    first_ = static_cast<int>(p.integer("first_register"));
    fmt_ = p.str("format");
    scale_ = p.num("scale");
    offset_ = p.num("offset");
    timeout_ms_ = p.num("response_timeout_ms");
    outputs_ = sf::channels::board_channels(robot, p.list("channels"), p.list("extra"), "t");
    width_ = fmt_ == "float32" ? 2 : 1;
    nregs_ = static_cast<int>(outputs_.size() - 1) * width_;  // all but t
    if (nregs_ > 125 * 8)
      throw std::invalid_argument("the map needs " + std::to_string(nregs_) + " registers; at most 1000");
    if (first_ + nregs_ > 65536) throw sf::ParamError("first_register", "the map runs past register 65535");
  }

  void start() override {
    regs_.assign(static_cast<size_t>(nregs_), 0);
    t0_ = sf::mono_ns();
    polls_ = 0;
    failed_ = reconnects_ = 0;
    ever_connected_ = false;
    connect();
  }

  void stop() override {
    disconnect();
    std::fprintf(stderr, "modbus %s:%d unit %d: %llu polls, %llu failed, %llu reconnects\n", host_.c_str(), port_,
                 unit_, static_cast<unsigned long long>(polls_), static_cast<unsigned long long>(failed_),
                 static_cast<unsigned long long>(reconnects_));
  }
  ~Modbus() override { disconnect(); }

  int read(sf_block& b, uint32_t max, int64_t timeout_ns) override {
    const int64_t now = sf::mono_ns();
    const int64_t due = t0_ + static_cast<int64_t>(static_cast<double>(polls_) / rate_ * 1e9);
    if (due > now) {  // not time for the next poll yet
      const int64_t until = std::min(due, now + timeout_ns);
      sf::sleep_until_ns(until);
      return SF_OK;
    }
    const uint64_t seq = polls_++;
    if (max == 0) return SF_OK;
    if (!ctx_ && !connect()) {
      ++failed_;
      return SF_OK;  // this poll's scan is missing: a gap the sinks count
    }
    if (!poll_registers()) {
      ++failed_;
      disconnect();  // reconnect at the next poll
      return SF_OK;
    }
    const uint32_t i = b.n++;
    sf::column(b, out_col(0))[i] = static_cast<double>(seq) / rate_;  // t: the poll's scheduled time
    for (size_t c = 1; c < outputs_.size(); ++c) sf::column(b, out_col(c))[i] = value(c - 1) * scale_ + offset_;
    b.seq[i] = seq;
    b.t_ns[i] = sf::mono_ns();
    return SF_OK;
  }

 private:
  bool connect() {
    ctx_ = modbus_new_tcp(host_.c_str(), port_);
    if (!ctx_) return false;
    modbus_set_slave(ctx_, unit_);
    const uint32_t ms = static_cast<uint32_t>(timeout_ms_);
    modbus_set_response_timeout(ctx_, ms / 1000, (ms % 1000) * 1000);
    if (modbus_connect(ctx_) != 0) {
      modbus_free(ctx_);
      ctx_ = nullptr;
      return false;
    }
    if (ever_connected_) ++reconnects_;
    ever_connected_ = true;
    return true;
  }
  void disconnect() {
    if (ctx_) {
      modbus_close(ctx_);
      modbus_free(ctx_);
      ctx_ = nullptr;
    }
  }
  bool poll_registers() {
    for (int done = 0; done < nregs_;) {  // at most 125 registers per request
      const int n = std::min(125, nregs_ - done);
      const int r = input_regs_ ? modbus_read_input_registers(ctx_, first_ + done, n, regs_.data() + done)
                                : modbus_read_registers(ctx_, first_ + done, n, regs_.data() + done);
      if (r != n) return false;
      done += n;
    }
    return true;
  }
  double value(size_t k) const {
    if (fmt_ == "int16") return static_cast<int16_t>(regs_[k]);
    if (fmt_ == "uint16") return regs_[k];
    const uint32_t w = (static_cast<uint32_t>(regs_[2 * k]) << 16) | regs_[2 * k + 1];
    float f;
    std::memcpy(&f, &w, 4);
    return f;
  }

  std::string host_, fmt_;
  int port_ = 502, unit_ = 1, first_ = 0, width_ = 1, nregs_ = 0;
  double rate_ = 100, scale_ = 1, offset_ = 0, timeout_ms_ = 200;
  bool input_regs_ = false, ever_connected_ = false;
  modbus_t* ctx_ = nullptr;
  std::vector<uint16_t> regs_;
  int64_t t0_ = 0;
  uint64_t polls_ = 0, failed_ = 0, reconnects_ = 0;
};

}  // namespace

STRAINFLOW_PLUGIN(Modbus, SF_KIND_DRIVER, "modbus", "1.0", "driver",
                  "polls a Modbus-TCP acquisition module (libmodbus); reconnects when it drops", kParams)
