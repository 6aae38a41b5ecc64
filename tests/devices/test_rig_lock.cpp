// The rig lock and the exclusive serial port: one process drives a device at a time. A pty
// stands in for the serial device, a listening socket on 127.0.0.1 for a TCP one.

#include <fcntl.h>
#include <pty.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <netinet/in.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "palp/devices/rig_lock.hpp"
#include "palp/devices/serial_transport.hpp"
#include "palp/devices/transport_factory.hpp"
#include "scoped_lock_dir.hpp"
#include "scratch_dir.hpp"

namespace palp::devices {
namespace {

namespace fs = std::filesystem;
using palp::testing::ScopedLockDir;
using palp::testing::ScratchDir;
using ::testing::HasSubstr;

const std::string kOwnPid = std::to_string(::getpid());

// A pseudo-terminal: the test holds the master side, the transport opens the slave path.
class Pty {
 public:
  Pty() {
    int slave = -1;
    if (::openpty(&master_, &slave, nullptr, nullptr, nullptr) != 0) return;
    path_ = ::ttyname(slave);
    ::close(slave);
  }
  ~Pty() {
    if (master_ >= 0) ::close(master_);
  }
  Pty(const Pty&) = delete;
  Pty& operator=(const Pty&) = delete;
  const std::string& path() const { return path_; }
  // Bytes the other end wrote, without waiting.
  std::string pending() const {
    std::string out;
    char buffer[256];
    const int flags = ::fcntl(master_, F_GETFL);
    ::fcntl(master_, F_SETFL, flags | O_NONBLOCK);
    for (ssize_t n = 0; (n = ::read(master_, buffer, sizeof buffer)) > 0;) out.append(buffer, n);
    ::fcntl(master_, F_SETFL, flags);
    return out;
  }

 private:
  int master_ = -1;
  std::string path_;
};

TransportOptions stage_options() {
  TransportOptions o;
  o.device = "stage";
  return o;
}

std::string serial_uri(const std::string& path) { return "serial://" + path + "?baud=115200"; }

TEST(RigLock, OneHolderAtATimeNamedByItsPidAndCommand) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  EXPECT_FALSE(RigLock::holder("tcp-127.0.0.1-5023"));
  auto first = RigLock::acquire("tcp-127.0.0.1-5023", "stage", "tcp://127.0.0.1:5023");
  ASSERT_TRUE(first) << first.error().describe();
  // A second taker is refused, in this process too, and told who holds it.
  auto second = RigLock::acquire("tcp-127.0.0.1-5023", "stage", "tcp://127.0.0.1:5023");
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().kind, DeviceErrorKind::kInUse);
  EXPECT_EQ(second.error().device, "stage");
  EXPECT_THAT(second.error().message, HasSubstr("pid " + kOwnPid));
  EXPECT_THAT(second.error().message, HasSubstr("palp_devices_tests"));
  EXPECT_THAT(second.error().message, HasSubstr("tcp://127.0.0.1:5023"));
  const auto h = RigLock::holder("tcp-127.0.0.1-5023");
  ASSERT_TRUE(h);
  EXPECT_EQ(h->pid, ::getpid());
  // Another device is another lock.
  EXPECT_TRUE(RigLock::acquire("tcp-127.0.0.1-5024", "actuators", "tcp://127.0.0.1:5024"));
  { auto gone = std::move(*first); }
  EXPECT_FALSE(RigLock::holder("tcp-127.0.0.1-5023"));
  EXPECT_TRUE(RigLock::acquire("tcp-127.0.0.1-5023", "stage", "tcp://127.0.0.1:5023"));
}

TEST(RigLock, AKilledHolderHoldsNothing) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  int ready[2];
  ASSERT_EQ(::pipe(ready), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto lock = RigLock::acquire("tcp-10.0.0.9-23", "stage", "tcp://10.0.0.9:23");
    const char byte = lock ? 'y' : 'n';
    if (::write(ready[1], &byte, 1) != 1) ::_exit(1);
    ::pause();
    ::_exit(0);
  }
  ::close(ready[1]);
  char byte = 0;
  ASSERT_EQ(::read(ready[0], &byte, 1), 1);  // the child holds it now
  ::close(ready[0]);
  ASSERT_EQ(byte, 'y');
  auto refused = RigLock::acquire("tcp-10.0.0.9-23", "stage", "tcp://10.0.0.9:23");
  ASSERT_FALSE(refused);
  EXPECT_THAT(refused.error().message, HasSubstr("pid " + std::to_string(child)));
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
  EXPECT_TRUE(RigLock::acquire("tcp-10.0.0.9-23", "stage", "tcp://10.0.0.9:23"));
}

TEST(RigLock, ALockFileThatIsASymlinkIsRefusedAndItsTargetLeftAsItIs) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const std::string victim = dir.file("victim.txt");
  { std::ofstream(victim) << std::string(300, 'v'); }
  fs::create_directories(RigLock::directory());
  fs::create_symlink(victim, RigLock::directory() + "/tcp-127.0.0.1-7.lock");
  auto refused = RigLock::acquire("tcp-127.0.0.1-7", "stage", "tcp://127.0.0.1:7");
  ASSERT_FALSE(refused);
  EXPECT_EQ(refused.error().kind, DeviceErrorKind::kConnectFailed);
  EXPECT_THAT(refused.error().message, HasSubstr("symlink"));
  std::ifstream in(victim);
  EXPECT_EQ(std::string(std::istreambuf_iterator<char>(in), {}), std::string(300, 'v'));
}

TEST(RigLock, OneHostUnderTwoNamesIsOneKey) {
  EXPECT_EQ(RigLock::tcp_key("localhost", 5023), RigLock::tcp_key("127.0.0.1", 5023));
  EXPECT_NE(RigLock::tcp_key("127.0.0.1", 5023), RigLock::tcp_key("127.0.0.1", 5024));
}

TEST(RigLock, EveryPathToOneSerialPortIsOneKey) {
  ScratchDir dir;
  Pty pty;
  ASSERT_FALSE(pty.path().empty());
  fs::create_symlink(pty.path(), dir.file("ttyRIG"));
  const auto key = RigLock::serial_key(pty.path());
  ASSERT_TRUE(key);
  EXPECT_EQ(RigLock::serial_key(dir.file("ttyRIG")), key);
  EXPECT_FALSE(RigLock::serial_key(dir.file("no-such-tty")));
}

// The serial port itself is opened exclusively, whoever else tries: TIOCEXCL and an flock.
TEST(SerialTransportExclusive, AnOpenPortIsLockedAndExclusive) {
  Pty pty;
  ASSERT_FALSE(pty.path().empty());
  auto t = SerialTransport::open({pty.path(), 115200, FlowControl::kNone}, stage_options());
  ASSERT_TRUE(t) << t.error().describe();
  const int probe = ::open(pty.path().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  if (probe >= 0) {  // root may open an exclusive tty; anyone else gets EBUSY
    int exclusive = 0;
    ASSERT_EQ(::ioctl(probe, TIOCGEXCL, &exclusive), 0);
    EXPECT_EQ(exclusive, 1);
    EXPECT_NE(::flock(probe, LOCK_EX | LOCK_NB), 0);
    ::close(probe);
  } else {
    EXPECT_EQ(errno, EBUSY);
  }
  // A second open of the same port is refused as in use.
  auto second = SerialTransport::open({pty.path(), 115200, FlowControl::kNone}, stage_options());
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().kind, DeviceErrorKind::kInUse);
  EXPECT_THAT(second.error().message, HasSubstr("in use"));
  EXPECT_THAT(second.error().message, HasSubstr(pty.path()));
  // Closed, the port is free again, and a reconnect of the first takes it back.
  (*t)->close();
  const int free_now = ::open(pty.path().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(free_now, 0);
  int exclusive = 1;
  ASSERT_EQ(::ioctl(free_now, TIOCGEXCL, &exclusive), 0);
  EXPECT_EQ(exclusive, 0);
  EXPECT_EQ(::flock(free_now, LOCK_EX | LOCK_NB), 0);
  ::close(free_now);
  EXPECT_TRUE((*t)->reconnect());
}

TEST(SerialTransportExclusive, APortLockedByAnotherProgramIsInUse) {
  Pty pty;
  ASSERT_FALSE(pty.path().empty());
  const int other = ::open(pty.path().c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK);
  ASSERT_GE(other, 0);
  ASSERT_EQ(::flock(other, LOCK_EX | LOCK_NB), 0);
  auto t = SerialTransport::open({pty.path(), 115200, FlowControl::kNone}, stage_options());
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().kind, DeviceErrorKind::kInUse);
  EXPECT_THAT(t.error().message, HasSubstr("in use"));
  ::close(other);
}

// Through the default opener a serial device is driven under its rig lock: a second open
// (under another name of the same port) is refused naming the holder, and sends nothing.
TEST(DefaultOpenerRigLock, ASecondOpenOfOnePortIsRefusedNamingTheHolder) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  Pty pty;
  ASSERT_FALSE(pty.path().empty());
  fs::create_symlink(pty.path(), dir.file("ttyRIG"));
  auto first = open_transport(serial_uri(pty.path()), stage_options());
  ASSERT_TRUE(first) << first.error().describe();
  auto second = open_transport(serial_uri(dir.file("ttyRIG")), stage_options());
  ASSERT_FALSE(second);
  EXPECT_EQ(second.error().kind, DeviceErrorKind::kInUse);
  EXPECT_THAT(second.error().describe(), HasSubstr("stage: in use"));
  EXPECT_THAT(second.error().message, HasSubstr("pid " + kOwnPid));
  EXPECT_EQ(pty.pending(), "");
  // The first still talks to the device, and holds the lock across a reconnect.
  ASSERT_TRUE((*first)->write_line("?"));
  EXPECT_EQ(pty.pending(), "?\n");
  ASSERT_TRUE((*first)->reconnect());
  EXPECT_FALSE(open_transport(serial_uri(pty.path()), stage_options()));
  first = second.error();  // closes the first transport
  EXPECT_TRUE(open_transport(serial_uri(dir.file("ttyRIG")), stage_options()));
}

// A TCP device another process drives is not even connected to.
TEST(DefaultOpenerRigLock, ATcpDeviceDrivenElsewhereIsNotConnectedTo) {
  ScratchDir dir;
  const ScopedLockDir locks(dir.file("locks"));
  const int listener = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  ASSERT_GE(listener, 0);
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(::listen(listener, 4), 0);
  socklen_t length = sizeof address;
  ASSERT_EQ(::getsockname(listener, reinterpret_cast<sockaddr*>(&address), &length), 0);
  const std::uint16_t port = ntohs(address.sin_port);
  auto held = RigLock::acquire(RigLock::tcp_key("127.0.0.1", port), "stage", "elsewhere");
  ASSERT_TRUE(held);

  auto t = open_transport("tcp://localhost:" + std::to_string(port), stage_options());
  ASSERT_FALSE(t);
  EXPECT_EQ(t.error().kind, DeviceErrorKind::kInUse);
  EXPECT_THAT(t.error().message, HasSubstr("pid " + kOwnPid));
  EXPECT_LT(::accept(listener, nullptr, nullptr), 0);  // nobody connected
  EXPECT_EQ(errno, EAGAIN);
  ::close(listener);
}

}  // namespace
}  // namespace palp::devices
