// BM_ConsoleOutOfDescriptorsCpu: `palpate serve` in a child process with 64 descriptors and a
// connection cap above them, run out of descriptors by 150 idle connections: the CPU it uses
// per second of wall time while its listener backs off (reported as cpu_per_wall; a listener
// that retried at once would spin a core, about 1). The test (SecDescriptors) checks only what
// it can observe: the waiting connection is served once descriptors are free.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <iterator>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "child_process.hpp"
#include "scratch_dir.hpp"

namespace {

// The CPU time `pid` has used so far (user and system, all its threads), in seconds.
double cpu_seconds(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/stat");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  // The fields after the command name, which is in parentheses and may hold spaces.
  std::istringstream fields(text.substr(text.rfind(')') + 2));
  std::string f;
  double ticks = 0;
  for (int i = 3; i <= 15 && fields >> f; ++i) {
    if (i == 14 || i == 15) ticks += std::stod(f);  // utime, stime
  }
  return ticks / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

int connect_to(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(port);
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (fd >= 0 && ::connect(fd, reinterpret_cast<const sockaddr*>(&a), sizeof a) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

void BM_ConsoleOutOfDescriptorsCpu(benchmark::State& state) {
  const palp::testing::ScratchDir dir;
  palp::testing::ChildProcess serve(
      palp::testing::palpate_args(
          {"serve", "--db", dir.file("console.db"), "--listen", "127.0.0.1:0", "--max-connections", "1000"}),
      {.descriptor_limit = 64});
  const auto line = serve.read_line(std::chrono::seconds(60));
  std::smatch m;
  if (!line || !std::regex_search(*line, m, std::regex(R"(http://127\.0\.0\.1:(\d+)/)"))) {
    state.SkipWithError("palpate serve printed no URL");
    return;
  }
  const auto port = static_cast<std::uint16_t>(std::stoi(m[1].str()));
  std::vector<int> flood;
  for (int i = 0; i < 150; ++i) {
    const int fd = connect_to(port);
    if (fd >= 0) flood.push_back(fd);
  }
  double cpu = 0.0;
  double wall = 0.0;
  for (auto _ : state) {
    const double cpu0 = cpu_seconds(serve.pid());
    const auto wall0 = std::chrono::steady_clock::now();
    std::this_thread::sleep_for(std::chrono::seconds(1));  // the stretch measured
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
    cpu += cpu_seconds(serve.pid()) - cpu0;
  }
  for (const int fd : flood) ::close(fd);
  state.counters["cpu_per_wall"] = wall > 0.0 ? cpu / wall : 0.0;
}

}  // namespace

BENCHMARK(BM_ConsoleOutOfDescriptorsCpu)->Iterations(3)->Unit(benchmark::kMillisecond)->UseRealTime();
