// `palpate serve`: the operator console (app/console) on this computer, until SIGINT, SIGTERM
// or SIGHUP.

#include <cstdlib>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "commands.hpp"
#include "palp/console/console_token.hpp"
#include "palp/console/request_guard.hpp"
#include "palp/console/server.hpp"
#include "stop_signals.hpp"

namespace palp::cli {
namespace {

struct ServeOptions {
  std::string db_path = "palpate.db";
  std::string listen = "127.0.0.1:8080";
  std::string token;
  std::optional<std::string> rig_config;
  std::optional<std::string> configs_dir;
  std::vector<std::string> allowed_hosts;
  std::size_t max_connections = 0;
  bool generate_token = false;
};

int run_serve(const ServeOptions& opt, CommandContext& ctx) {
  if (opt.generate_token) {
    ctx.out << console::generate_token() << "\n";
    return kExitOk;
  }
  console::ServerOptions options;
  options.db_path = opt.db_path;
  try {
    options.listen = console::parse_listen_address(opt.listen);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  options.token = opt.token;
  std::string token_source = "--token";
  if (options.token.empty()) {
    if (const char* env = std::getenv("PALPATE_TOKEN")) {
      options.token = env;
      token_source = "PALPATE_TOKEN";
    }
  }
  if (!options.token.empty()) {
    if (const auto weakness = console::token_weakness(options.token)) {
      throw UsageError(fmt::format("{}: the token {}; palpate serve --token-generate prints a strong one",
                                   token_source, *weakness));
    }
  }
  try {
    console::served_host_names(options.listen.host, opt.allowed_hosts);
  } catch (const std::invalid_argument& e) {
    throw UsageError(e.what());
  }
  options.allowed_hosts = opt.allowed_hosts;
  options.max_connections = opt.max_connections;
  if (!console::is_loopback_host(options.listen.host) && options.token.empty()) {
    throw UsageError(fmt::format(
        "--listen {}: a console reachable from other computers needs a token: --token T or PALPATE_TOKEN",
        opt.listen));
  }
  options.rig_config_path = opt.rig_config;
  options.configs_dir = opt.configs_dir;
  options.software_version = PALP_VERSION;
  StopSignalScope signals;
  console::Server server(std::move(options));
  ctx.out << "palpate console at " << server.url() << std::endl;
  server.wait(StopSignalScope::requested());
  ctx.err << "palpate: stopping the console\n";
  server.stop();
  return kExitOk;
}

}  // namespace

void register_serve_command(CLI::App& app, CommandContext& ctx) {
  auto opt = std::make_shared<ServeOptions>();
  CLI::App* serve = app.add_subcommand(
      "serve", "Serve the operator console (web page and API) to run and watch scans from a browser");
  serve->add_option("--db", opt->db_path, "Scan database: an SQLite file, or a postgresql:// URI")
      ->capture_default_str()
      ->check(database_path_check());
  serve->add_option("--listen", opt->listen, "Address and port (port 0: a free one)")->capture_default_str();
  serve->add_option("--token", opt->token,
                    "Token every request must carry, at least 16 characters, no spaces (required for a "
                    "non-loopback address; default $PALPATE_TOKEN)");
  serve->add_flag("--token-generate", opt->generate_token,
                  "Print a strong random token (256 bits, URL-safe) for --token and exit");
  serve->add_option("--allow-host", opt->allowed_hosts,
                    "Another host name the page may be opened by (repeatable; the listen address, and "
                    "for loopback 127.0.0.1, localhost and [::1], are always allowed)");
  serve
      ->add_option("--max-connections", opt->max_connections,
                   "Open connections at most (default: half the descriptor limit, at most 256)")
      ->check(CLI::Range(std::size_t{1}, std::size_t{65535}));
  serve
      ->add_option("--config", opt->rig_config,
                   "Scan configuration whose devices the rig panel opens at start")
      ->check(CLI::ExistingFile);
  serve
      ->add_option("--configs", opt->configs_dir,
                   "Folder of scan configurations (*.toml) the page offers to pick from (default: none; "
                   "paste or upload)")
      ->check(CLI::ExistingDirectory);
  serve->callback([opt, &ctx]() { ctx.exit_code = run_serve(*opt, ctx); });
}

}  // namespace palp::cli
