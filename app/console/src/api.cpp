#include "palp/console/api.hpp"

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "palp/core/config_error.hpp"
#include "palp/mapping/scan/maps/scan_export.hpp"
#include "palp/mapping/scan/maps/scan_map.hpp"
#include "palp/mapping/scan/plan/planner.hpp"
#include "palp/mapping/scan/scan_config.hpp"
#include "palp/storage/database.hpp"
#include "palp/storage/repository.hpp"
#include "palp/storage/run_lock.hpp"
#include "palp/storage/storage_error.hpp"

namespace palp::console {
namespace {

using nlohmann::json;

constexpr const char* kCookieName = "palpate_token";

ApiResponse json_response(int status, const json& j) { return {status, "application/json", j.dump(), {}}; }

ApiResponse error(int status, const std::string& message, const std::string& key = {}) {
  json j = {{"error", message}};
  if (!key.empty()) j["key"] = key;
  return json_response(status, j);
}

// Comparing every byte whatever the first difference, so the time taken does not tell how much
// of a guessed token was right.
bool same_secret(const std::string& a, const std::string& b) {
  unsigned char diff = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < std::max(a.size(), b.size()); ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    diff |= static_cast<unsigned char>(x ^ y);
  }
  return diff == 0;
}

// Whether a Cookie header has this console's token cookie in it, right or wrong.
bool carries_token_cookie(const std::string& cookies) {
  const std::string prefix = std::string(kCookieName) + "=";
  for (std::size_t at = cookies.find(prefix); at != std::string::npos; at = cookies.find(prefix, at + 1)) {
    if (at == 0 || cookies[at - 1] == ' ' || cookies[at - 1] == ';') return true;
  }
  return false;
}

ApiResponse too_many_attempts(const std::string& address, std::chrono::seconds wait) {
  ApiResponse r =
      error(429, fmt::format("too many wrong tokens from {}: try again in {} s", address, wait.count()));
  r.headers.emplace_back("Retry-After", std::to_string(wait.count()));
  return r;
}

std::vector<std::string> split_path(const std::string& path) {
  std::vector<std::string> parts;
  std::string part;
  std::istringstream in(path);
  while (std::getline(in, part, '/')) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

std::map<std::string, std::string> parse_query(const std::string& query) {
  std::map<std::string, std::string> out;
  std::istringstream in(query);
  std::string pair;
  while (std::getline(in, pair, '&')) {
    const auto eq = pair.find('=');
    if (eq == std::string::npos) {
      out[percent_decode(pair)] = "";
    } else {
      out[percent_decode(pair.substr(0, eq))] = percent_decode(pair.substr(eq + 1));
    }
  }
  return out;
}

// A scan id: 1 to 18 digits (anything else is no scan of ours).
std::optional<std::int64_t> parse_id(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  if (!std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; }))
    return std::nullopt;
  return std::stoll(text);
}

std::string content_type_of(std::string_view name) {
  const auto ends = [&](std::string_view ext) {
    return name.size() >= ext.size() && name.substr(name.size() - ext.size()) == ext;
  };
  if (ends(".html")) return "text/html; charset=utf-8";
  if (ends(".js")) return "text/javascript; charset=utf-8";
  if (ends(".css")) return "text/css; charset=utf-8";
  if (ends(".png")) return "image/png";
  if (ends(".svg")) return "image/svg+xml";
  return "application/octet-stream";
}

// A colour range asked for (?min=&max=), in N/mm; none: the map's own.
struct ColourRange {
  std::optional<double> min, max;
  bool operator==(const ColourRange&) const = default;
};

// The maps rendered for GET map.png, by scan, sample count and colour range: a page refreshing
// the live map of a scan that has not moved, or the compare view, costs nothing.
class MapCache {
 public:
  std::optional<scan::MapImage> find(std::int64_t scan_id, std::size_t samples, const ColourRange& range) {
    std::lock_guard lock(mutex_);
    for (const auto& e : entries_) {
      if (e.scan_id == scan_id && e.samples == samples && e.range == range) return e.image;
    }
    return std::nullopt;
  }
  // The map's own value range from any image of it with these samples.
  std::optional<std::pair<double, double>> field_range(std::int64_t scan_id, std::size_t samples) {
    std::lock_guard lock(mutex_);
    for (const auto& e : entries_) {
      if (e.scan_id == scan_id && e.samples == samples)
        return std::pair{e.image.field_min_n_per_mm, e.image.field_max_n_per_mm};
    }
    return std::nullopt;
  }
  void put(std::int64_t scan_id, std::size_t samples, const ColourRange& range, scan::MapImage image) {
    std::lock_guard lock(mutex_);
    // Images of older samples of this scan are stale.
    std::erase_if(entries_, [&](const Entry& e) { return e.scan_id == scan_id && e.samples != samples; });
    if (entries_.size() >= kEntries) entries_.erase(entries_.begin());
    entries_.push_back({scan_id, samples, range, std::move(image)});
  }

 private:
  static constexpr std::size_t kEntries = 16;
  struct Entry {
    std::int64_t scan_id;
    std::size_t samples;
    ColourRange range;
    scan::MapImage image;
  };
  std::mutex mutex_;
  std::vector<Entry> entries_;
};

// A finite number in a query parameter, or a 400 naming it.
std::optional<double> query_number(const std::map<std::string, std::string>& query, const std::string& name) {
  const auto it = query.find(name);
  if (it == query.end()) return std::nullopt;
  const std::string& text = it->second;
  char* end = nullptr;
  const double v = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
  if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v))
    throw ControlError(400, fmt::format("{}: '{}' is not a finite number", name, text), name);
  return v;
}

// ?min=A&max=B: both or neither, A < B.
ColourRange colour_range_of(const std::map<std::string, std::string>& query) {
  ColourRange r{query_number(query, "min"), query_number(query, "max")};
  if (r.min.has_value() != r.max.has_value()) {
    const char* missing = r.min ? "max" : "min";
    throw ControlError(400, fmt::format("{}: a colour range needs both min and max", missing), missing);
  }
  if (r.min && !(*r.max > *r.min))
    throw ControlError(400, fmt::format("max: {} must exceed min {}", *r.max, *r.min), "max");
  return r;
}

MapCache& map_cache() {
  static MapCache cache;
  return cache;
}

// The posteriors of adaptive scans for GET std.png and posterior, by scan and sample count
// (each is a replay of the scan's samples into its Gaussian process).
class PosteriorCache {
 public:
  std::shared_ptr<const scan::PosteriorImage> get(const storage::ScanRecord& scan,
                                                  const std::vector<storage::SampleRecord>& samples) {
    {
      std::lock_guard lock(mutex_);
      for (const auto& e : entries_) {
        if (e.scan_id == scan.id && e.samples == samples.size()) return e.image;
      }
    }
    auto image =
        std::make_shared<const scan::PosteriorImage>(scan::render_scan_posterior_image(scan, samples));
    std::lock_guard lock(mutex_);
    std::erase_if(entries_, [&](const Entry& e) { return e.scan_id == scan.id; });
    if (entries_.size() >= kEntries) entries_.erase(entries_.begin());
    entries_.push_back({scan.id, samples.size(), image});
    return image;
  }

 private:
  static constexpr std::size_t kEntries = 4;
  struct Entry {
    std::int64_t scan_id;
    std::size_t samples;
    std::shared_ptr<const scan::PosteriorImage> image;
  };
  std::mutex mutex_;
  std::vector<Entry> entries_;
};

PosteriorCache& posterior_cache() {
  static PosteriorCache cache;
  return cache;
}

// The posterior on the scan's grid, row-major (values[iy * nx + ix]), and the probes in order.
json posterior_json(const adaptive::AdaptivePosterior& p) {
  const auto& g = p.std_n_per_mm.geometry;
  json probes = json::array();
  for (std::size_t i = 0; i < p.probes.size(); ++i) {
    probes.push_back({{"order", i},
                      {"ix", p.probes[i].ix},
                      {"iy", p.probes[i].iy},
                      {"stiffness_n_per_mm", scan::number_or_null(p.probes[i].stiffness_n_per_mm)}});
  }
  return {{"nx", g.nx},
          {"ny", g.ny},
          {"origin_mm", {g.x0_mm, g.y0_mm}},
          {"step_mm", g.step_mm},
          {"std_n_per_mm", p.std_n_per_mm.values},
          {"mean_n_per_mm", p.mean_n_per_mm.values},
          {"probes", probes}};
}

scan::MapImage map_image(const storage::ScanRecord& scan, const std::vector<storage::SampleRecord>& samples,
                         const ColourRange& range) {
  if (auto cached = map_cache().find(scan.id, samples.size(), range)) return std::move(*cached);
  scan::MapImageOptions options;
  options.value_min_n_per_mm = range.min;
  options.value_max_n_per_mm = range.max;
  scan::MapImage image = scan::render_scan_map_image(scan, samples, options);
  map_cache().put(scan.id, samples.size(), range, image);
  return image;
}

// GET /api/compare?a=ID&b=ID: each scan's map value range, the range covering both, and the
// two map images drawn at that common range.
ApiResponse compare_maps(std::optional<storage::Database>& db,
                         const std::map<std::string, std::string>& query) {
  json out;
  double lo = std::numeric_limits<double>::infinity();
  double hi = -lo;
  std::map<std::string, std::int64_t> ids;
  for (const std::string which : {"a", "b"}) {
    const auto it = query.find(which);
    if (it == query.end())
      return error(400, fmt::format("{}: the id of a scan to compare is missing", which), which);
    const auto id = parse_id(it->second);
    if (!id) return error(400, fmt::format("{}: '{}' is not a scan id", which, it->second), which);
    if (!db) return error(404, fmt::format("{}: no scan {}", which, *id), which);
    storage::Repository repo(*db);
    const std::optional<storage::ScanRecord> scan = repo.get_scan(*id);
    if (!scan) return error(404, fmt::format("{}: no scan {}", which, *id), which);
    const auto samples = scan::map_samples(repo, *scan);
    std::pair<double, double> range;
    try {
      if (auto known = map_cache().field_range(*id, samples.size())) {
        range = *known;
      } else {
        const scan::MapImage image = map_image(*scan, samples, {});
        range = {image.field_min_n_per_mm, image.field_max_n_per_mm};
      }
    } catch (const scan::NothingToMapError& e) {
      return error(404, fmt::format("{}: {}", which, e.what()), which);
    } catch (const std::invalid_argument& e) {
      return error(404, fmt::format("{}: {}", which, e.what()), which);  // no samples yet
    }
    out[which] = json{{"id", *id},
                      {"samples", static_cast<std::int64_t>(samples.size())},
                      {"value_min_n_per_mm", range.first},
                      {"value_max_n_per_mm", range.second}};
    ids[which] = *id;
    lo = std::min(lo, range.first);
    hi = std::max(hi, range.second);
  }
  if (!(hi > lo)) {  // two flat maps of one value: a small band around it, as a flat map is drawn
    const double pad = std::max(1e-9, 0.01 * std::abs(lo));
    lo -= pad;
    hi += pad;
  }
  out["common"] = {{"value_min_n_per_mm", lo}, {"value_max_n_per_mm", hi}};
  for (const auto& [which, id] : ids)
    out[which]["map"] = fmt::format("/api/scans/{}/map.png?min={}&max={}", id, lo, hi);
  return json_response(200, out);
}

}  // namespace

std::string percent_decode(const std::string& text) {
  std::string out;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '%' && i + 2 < text.size() && std::isxdigit(static_cast<unsigned char>(text[i + 1])) &&
        std::isxdigit(static_cast<unsigned char>(text[i + 2]))) {
      out += static_cast<char>(std::stoi(text.substr(i + 1, 2), nullptr, 16));
      i += 2;
    } else if (c == '+') {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out;
}

Api::Api(std::string db_path, std::string token, ScanController& controller, ControlLease& lease,
         ConfigFolder configs, AuthThrottle::Now now)
    : db_path_(std::move(db_path)),
      token_(std::move(token)),
      controller_(controller),
      lease_(lease),
      configs_(std::move(configs)),
      throttle_(std::move(now)) {}

bool Api::authorized(const ApiRequest& request) const {
  if (token_.empty()) return true;
  const std::string bearer = "Bearer ";
  if (request.authorization.rfind(bearer, 0) == 0 &&
      same_secret(request.authorization.substr(bearer.size()), token_))
    return true;
  std::istringstream cookies(request.cookie);
  std::string cookie;
  while (std::getline(cookies, cookie, ';')) {
    const auto start = cookie.find_first_not_of(' ');
    if (start == std::string::npos) continue;
    cookie = cookie.substr(start);
    const std::string prefix = std::string(kCookieName) + "=";
    if (cookie.rfind(prefix, 0) == 0 && same_secret(cookie.substr(prefix.size()), token_)) return true;
  }
  return false;
}

std::optional<ApiResponse> Api::admit(const ApiRequest& request) {
  if (token_.empty()) return std::nullopt;
  if (const auto wait = throttle_.retry_after(request.remote_address)) {
    return too_many_attempts(request.remote_address, *wait);
  }
  if (authorized(request)) {
    throttle_.succeeded(request.remote_address);
    return std::nullopt;
  }
  // A request with no token at all (a page opened before logging in) is no guess.
  if (!request.authorization.empty() || carries_token_cookie(request.cookie))
    throttle_.failed(request.remote_address);
  ApiResponse r = error(401,
                        "this console needs its token: open /login?token=TOKEN or send "
                        "Authorization: Bearer TOKEN");
  r.headers.emplace_back("WWW-Authenticate", "Bearer");
  return r;
}

ApiResponse Api::handle(const ApiRequest& request) {
  const auto question = request.target.find('?');
  const std::string path = request.target.substr(0, question);
  const auto query =
      parse_query(question == std::string::npos ? std::string() : request.target.substr(question + 1));
  try {
    if (path == "/login") {
      const auto token = query.find("token");
      if (!token_.empty()) {
        if (const auto wait = throttle_.retry_after(request.remote_address))
          return too_many_attempts(request.remote_address, *wait);
      }
      if (token_.empty() || (token != query.end() && same_secret(token->second, token_))) {
        throttle_.succeeded(request.remote_address);
        ApiResponse r{303, "text/plain", "logged in\n", {{"Location", "/"}}};
        if (!token_.empty()) {
          r.headers.emplace_back("Set-Cookie", fmt::format("{}={}; Path=/; HttpOnly; SameSite=Strict",
                                                           kCookieName, token->second));
        }
        return r;
      }
      if (token != query.end()) throttle_.failed(request.remote_address);
      return error(401, "wrong or missing token");
    }
    if (auto refused = admit(request)) return std::move(*refused);
    if (!request.client.empty()) lease_.touch(request.client);
    if (request.method == "GET") return get(path, query, request);
    if (request.method == "POST") return post(path, request);
    return error(405, fmt::format("method {} is not allowed", request.method));
  } catch (const ControlError& e) {
    return error(e.http_status(), e.what(), e.key());
  } catch (const core::ConfigError& e) {
    return error(400, e.what(), e.key());
  } catch (const json::exception& e) {
    return error(400, fmt::format("bad JSON: {}", e.what()));
  } catch (const std::invalid_argument& e) {
    return error(400, e.what());
  } catch (const storage::StorageError& e) {
    return error(500, e.what());
  } catch (const std::exception& e) {
    // A fault of the console itself: the request fails visibly, the server keeps serving.
    return error(500, fmt::format("internal error: {}", e.what()));
  }
}

ApiResponse Api::get(const std::string& path, const std::map<std::string, std::string>& query,
                     const ApiRequest&) {
  const auto parts = split_path(path);
  if (parts.empty() || parts[0] != "api") {
    const std::string name = path == "/" ? "/index.html" : path;
    const auto& assets = embedded_assets();
    const auto asset = assets.find(name);
    if (asset == assets.end()) return error(404, "no such page");
    return {200, content_type_of(name), std::string(asset->second), {{"Cache-Control", "no-cache"}}};
  }
  if (parts.size() == 2 && parts[1] == "rig") return json_response(200, controller_.rig_status());
  if (parts.size() == 2 && parts[1] == "configs") {
    return json_response(200,
                         {{"folder", configs_.configured() ? json(configs_.dir().string()) : json(nullptr)},
                          {"configs", configs_.list()}});
  }
  if (parts.size() == 3 && parts[1] == "configs") {
    const std::string name = percent_decode(parts[2]);
    auto text = configs_.read(name);
    if (!text) return error(404, fmt::format("no configuration '{}' in the console's folder", name));
    return json_response(200, {{"name", name}, {"text", std::move(*text)}});
  }
  const bool compare = parts.size() == 2 && parts[1] == "compare";
  if (parts.size() < 2 || (parts[1] != "scans" && !compare)) return error(404, "no such API path");

  // The database is read as the reading commands read it: an absent file has no scans.
  std::optional<storage::Database> db;
  try {
    db.emplace(storage::Database::open(db_path_, {storage::OpenOptions::Mode::kRead}));
  } catch (const storage::StorageError& e) {
    if (e.kind() != storage::StorageError::Kind::kNotFound) throw;
  }
  if (compare) return compare_maps(db, query);
  if (parts.size() == 2) {
    json list = json::array();
    if (db) {
      storage::Repository repo(*db);
      for (auto& l : repo.list_scans()) {
        l.scan.status = storage::live_status(db_path_, l.scan);
        json j = scan::scan_json(l.scan);
        j["samples"] = l.sample_count;
        j["readings"] = l.reading_count;
        list.push_back(std::move(j));
      }
    }
    return json_response(200, {{"scans", list},
                               {"running_here", controller_.running_scan() ? json(*controller_.running_scan())
                                                                           : json(nullptr)}});
  }
  const auto id = parse_id(parts[2]);
  if (!id || !db) return error(404, fmt::format("no scan '{}'", parts[2]));
  storage::Repository repo(*db);
  auto scan = repo.get_scan(*id);
  if (!scan) return error(404, fmt::format("no scan {}", *id));
  scan->status = storage::live_status(db_path_, *scan);

  if (parts.size() == 3) {
    json events = json::array();
    for (const auto& e : repo.list_events(scan->id)) {
      events.push_back(
          {{"at", e.time}, {"level", storage::to_string(e.level)}, {"kind", e.kind}, {"message", e.message}});
    }
    json maps = json::array();
    for (const auto& m : repo.list_maps(scan->id)) {
      json peaks = json::array();
      for (const auto& p : repo.list_peaks(m.id)) {
        peaks.push_back({{"rank", p.rank},
                         {"x_mm", p.x_mm},
                         {"y_mm", p.y_mm},
                         {"stiffness_n_per_mm", p.stiffness_n_per_mm},
                         {"prominence_n_per_mm", p.prominence_n_per_mm},
                         {"diameter_mm", p.diameter_mm}});
      }
      maps.push_back({{"id", m.id},
                      {"kind", m.kind},
                      {"resolution_mm", m.resolution_mm},
                      {"created_at", m.created_at},
                      {"peaks", peaks}});
    }
    return json_response(200, {{"scan", scan::scan_json(*scan)},
                               {"samples", repo.count_samples(scan->id)},
                               {"readings", repo.count_readings(scan->id)},
                               {"lines", repo.list_lines(scan->id).size()},
                               {"events", events},
                               {"maps", maps},
                               {"config_text", scan->config_text}});
  }
  if (parts.size() == 4 && parts[3] == "samples") {
    const auto format = query.find("format");
    const std::string f = format == query.end() ? "json" : format->second;
    if (f != "csv" && f != "json")
      return error(400, fmt::format("format: '{}' is not csv or json", f), "format");
    // A continuous scan's data are its readings, as `palpate export` writes them.
    const bool continuous = scan->strategy == scan::to_string(scan::Strategy::kContinuous);
    std::ostringstream out;
    if (continuous) {
      const auto readings = repo.list_readings(scan->id);
      if (f == "csv") {
        scan::write_readings_csv(out, readings);
      } else {
        scan::write_readings_json(out, *scan, readings);
      }
    } else {
      const auto samples = repo.list_samples(scan->id);
      if (f == "csv") {
        scan::write_samples_csv(out, samples);
      } else {
        scan::write_samples_json(out, *scan, samples);
      }
    }
    return {200,
            f == "csv" ? "text/csv; charset=utf-8" : "application/json",
            out.str(),
            {{"Content-Disposition", fmt::format("attachment; filename=\"scan_{}.{}\"", scan->id, f)}}};
  }
  if (parts.size() == 4 && (parts[3] == "std.png" || parts[3] == "posterior")) {
    const auto samples = repo.list_samples(scan->id);
    try {
      const auto posterior = posterior_cache().get(*scan, samples);
      if (parts[3] == "posterior") return json_response(200, posterior_json(posterior->posterior));
      return {200,
              "image/png",
              std::string(posterior->png.begin(), posterior->png.end()),
              {{"Cache-Control", "no-cache"}}};
    } catch (const scan::NothingToMapError& e) {
      return error(404, e.what());
    } catch (const std::invalid_argument& e) {
      return error(404, e.what());  // a raster scan, or no samples yet
    }
  }
  if (parts.size() == 4 && parts[3] == "map.png") {
    const ColourRange range = colour_range_of(query);
    const auto samples = scan::map_samples(repo, *scan);
    try {
      scan::MapImage image = map_image(*scan, samples, range);
      return {200,
              "image/png",
              std::string(image.png.begin(), image.png.end()),
              {{"Cache-Control", "no-cache"},
               {"X-Palpate-Value-Range",
                fmt::format("{} {}", image.field_min_n_per_mm, image.field_max_n_per_mm)}}};
    } catch (const scan::NothingToMapError& e) {
      return error(404, e.what());
    } catch (const std::invalid_argument& e) {
      return error(404, e.what());  // no samples yet
    }
  }
  return error(404, "no such API path");
}

ApiResponse Api::post(const std::string& path, const ApiRequest& request) {
  const auto parts = split_path(path);
  if (parts.size() < 2 || parts[0] != "api") return error(404, "no such API path");
  if (parts.size() == 2 && parts[1] == "plan") {
    const scan::ScanConfig config = scan::parse_scan_config(request.body, "POST /api/plan");
    return json_response(200, scan::plan_json(config, scan::plan_scan(config)));
  }
  // The emergency stop is anyone's; everything else is the controlling client's.
  if (parts.size() == 3 && parts[1] == "rig" && parts[2] == "estop") {
    controller_.emergency_stop();
    return json_response(200, {{"stopped", true}});
  }
  if (!lease_.claim(request.client))
    return error(409, "another client controls the rig: this one can watch only");
  if (parts.size() == 2 && parts[1] == "control") return json_response(200, {{"controller", true}});
  if (parts.size() == 2 && parts[1] == "scans") {
    const std::int64_t id = controller_.start(request.body);
    return json_response(201, {{"id", id}});
  }
  if (parts.size() == 4 && parts[1] == "scans") {
    const auto id = parse_id(parts[2]);
    if (!id) return error(404, fmt::format("no scan '{}'", parts[2]));
    if (parts[3] == "pause") {
      controller_.pause(*id);
      return json_response(200, {{"id", *id}, {"state", "pausing"}});
    }
    if (parts[3] == "resume") {
      return json_response(200, {{"id", controller_.resume(*id)}, {"state", "running"}});
    }
    if (parts[3] == "stop") {
      controller_.stop(*id);
      return json_response(200, {{"id", *id}, {"state", "stopping"}});
    }
    return error(404, "no such API path");
  }
  if (parts.size() == 3 && parts[1] == "rig") {
    if (parts[2] == "jog") {
      const json j = json::parse(request.body);
      if (!j.is_object()) return error(400, "jog: the body must be a JSON object");
      const JogResult jog = controller_.jog_mm(j.value("x_mm", 0.0), j.value("y_mm", 0.0),
                                               j.value("z_mm", 0.0), j.value("feed_mm_per_min", 600.0));
      json answer = controller_.rig_status();
      answer["jog"] = jog.jog;
      if (!jog.force_limited) return json_response(200, answer);
      // The stage stands where the limit stopped it: the answer says so, and where.
      answer["error"] = jog.message;
      answer["key"] = "probe.jog_force_limit_g";
      return json_response(409, answer);
    }
    if (parts[2] == "home") {
      controller_.home();
      return json_response(200, controller_.rig_status());
    }
    if (parts[2] == "unlock") {
      controller_.unlock();
      return json_response(200, controller_.rig_status());
    }
  }
  return error(404, "no such API path");
}

}  // namespace palp::console
