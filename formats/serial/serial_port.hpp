// SPDX-License-Identifier: Apache-2.0
// A serial port as the `serial` driver and `strainflow doctor` open and
// check it. Boost.Asio's serial_port opens the device and sets it up
// (raw mode: no echo, no line editing, no CR/LF translation; the baud
// rate, character size, parity, stop bits and flow control through
// termios); reads then go through poll() and read() on its descriptor, so
// a read waits at most until the driver's deadline and a hang-up shows as
// POLLHUP or EIO. Asio rather than sigrok's libserialport: Boost is
// already a dependency, and Debian 12's libserialport 0.1.1 refuses any
// device it finds no sysfs entry for, pseudo-terminals included, which
// the tests need.
#pragma once

#include <fcntl.h>
#include <linux/serial.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <boost/asio/io_context.hpp>
#include <boost/asio/serial_port.hpp>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

namespace sf::serial {

// The rates termios names (B50 .. B4000000); a UART's divider allows
// others, but Linux's termios interface as Asio uses it does not.
inline bool standard_baud(long b) {
  static constexpr long kRates[] = {50,      75,      110,     134,     150,     200,    300,     600,
                                    1200,    1800,    2400,    4800,    9600,    19200,  38400,   57600,
                                    115200,  230400,  460800,  500000,  576000,  921600, 1000000, 1152000,
                                    1500000, 2000000, 2500000, 3000000, 3500000, 4000000};
  for (long r : kRates)
    if (r == b) return true;
  return false;
}

struct PortSettings {
  std::string device;
  unsigned baud = 115200;
  unsigned data_bits = 8;     // 5 .. 8
  char parity = 'N';          // N, E, O
  unsigned stop_bits = 1;     // 1, 2
  std::string flow = "none";  // none, hardware (RTS/CTS), software (XON/XOFF)
};

// "8N1", "7E1", ...: data bits, parity, stop bits. Empty: fine.
inline std::string parse_framing(const std::string& f, PortSettings& s) {
  if (f.size() != 3 || f[0] < '5' || f[0] > '8' || (f[1] != 'N' && f[1] != 'E' && f[1] != 'O') ||
      (f[2] != '1' && f[2] != '2'))
    return "'" + f + "' is no framing: data bits 5-8, parity N, E or O, stop bits 1 or 2 (as 8N1)";
  s.data_bits = static_cast<unsigned>(f[0] - '0');
  s.parity = f[1];
  s.stop_bits = static_cast<unsigned>(f[2] - '0');
  return "";
}

// The processes that hold the device open, other than this one (their
// /proc/PID/fd links resolve to it): who to stop before a run.
inline std::vector<int> holders_of(const std::string& device) {
  namespace fs = std::filesystem;
  std::vector<int> out;
  std::error_code ec;
  const fs::path target = fs::canonical(device, ec);
  if (ec) return out;
  const int self = ::getpid();
  for (fs::directory_iterator it("/proc", ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.empty() || name.find_first_not_of("0123456789") != std::string::npos) continue;
    const int pid = std::stoi(name);
    if (pid == self) continue;
    std::error_code e2;
    for (fs::directory_iterator fd(it->path() / "fd", e2), fend; !e2 && fd != fend; fd.increment(e2)) {
      std::error_code e3;
      if (fs::read_symlink(fd->path(), e3) == target) {
        out.push_back(pid);
        break;
      }
    }
  }
  return out;
}

// One open port. open() returns "" or why not (the device, the errno's
// text, and what to do); the descriptor is non-blocking.
class Port {
 public:
  Port() : port_(std::make_unique<boost::asio::serial_port>(io_)) {}
  ~Port() { close(); }
  Port(const Port&) = delete;
  Port& operator=(const Port&) = delete;

  std::string open(const PortSettings& s) {
    close();
    using sp = boost::asio::serial_port_base;
    boost::system::error_code ec;
    port_->open(s.device, ec);
    if (ec) return s.device + ": " + ec.message() + hint(ec.value(), s.device);
    // Exclusive: TIOCEXCL refuses other opens of the tty (root excepted),
    // and an advisory lock (as pyserial's exclusive=True takes) tells two
    // well-behaved programs apart, root or not.
    const int fd = port_->native_handle();
    ::ioctl(fd, TIOCEXCL);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      close();
      return s.device + ": held by another process (" + holders_text(s.device) + "): stop it first";
    }
    port_->set_option(sp::baud_rate(s.baud), ec);
    if (!ec) port_->set_option(sp::character_size(s.data_bits), ec);
    if (!ec)
      port_->set_option(sp::parity(s.parity == 'E'   ? sp::parity::even
                                   : s.parity == 'O' ? sp::parity::odd
                                                     : sp::parity::none),
                        ec);
    if (!ec) port_->set_option(sp::stop_bits(s.stop_bits == 2 ? sp::stop_bits::two : sp::stop_bits::one), ec);
    if (!ec)
      port_->set_option(sp::flow_control(s.flow == "hardware"   ? sp::flow_control::hardware
                                         : s.flow == "software" ? sp::flow_control::software
                                                                : sp::flow_control::none),
                        ec);
    if (ec) {
      close();
      return s.device + ": cannot set " + std::to_string(s.baud) + " baud, " + std::to_string(s.data_bits) + s.parity +
             std::to_string(s.stop_bits) + ", flow " + s.flow + ": " + ec.message();
    }
    // Low latency where the driver has it (a real UART, FTDI): the kernel
    // hands bytes on at once instead of on its timer. A pty has no such
    // setting; nothing is lost without it but latency.
    serial_struct ss{};
    if (::ioctl(fd, TIOCGSERIAL, &ss) == 0) {
      ss.flags |= ASYNC_LOW_LATENCY;
      ::ioctl(fd, TIOCSSERIAL, &ss);
    }
    return "";
  }
  void close() {
    if (!port_->is_open()) return;
    boost::system::error_code ec;
    port_->close(ec);
  }
  int fd() const { return port_->is_open() ? port_->native_handle() : -1; }

  static std::string holders_text(const std::string& device) {
    const std::vector<int> pids = holders_of(device);
    if (pids.empty()) return "no process of this machine's /proc";
    std::string o = pids.size() == 1 ? "pid" : "pids";
    for (size_t i = 0; i < pids.size(); ++i) o += (i ? ", " : " ") + std::to_string(pids[i]);
    return o;
  }

 private:
  static std::string hint(int err, const std::string& device) {
    if (err == EACCES)
      return " (join the group that owns it, usually dialout: usermod -aG dialout USER; or run strainflow "
             "doctor)";
    if (err == ENOENT) return " (unplugged? ls /dev/serial/by-id/ lists the boards this machine sees)";
    if (err == EBUSY) return " (" + holders_text(device) + " holds it)";
    return "";
  }
  boost::asio::io_context io_;
  std::unique_ptr<boost::asio::serial_port> port_;
};

}  // namespace sf::serial
