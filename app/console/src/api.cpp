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
#include <set>
#include <sstream>
#include <variant>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "palp/console/stored_progress.hpp"
#include "palp/core/config_error.hpp"
#include "palp/mapping/scan/maps/sample_curve.hpp"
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

// The map image of these samples at this colour range: the one kept, or rendered and kept.
std::shared_ptr<const scan::MapImage> map_image(RenderCaches& renders, const storage::ScanRecord& scan,
                                                const std::vector<storage::SampleRecord>& samples,
                                                const ColourRange& range,
                                                scan::MapQuantity quantity = scan::MapQuantity::kStiffness) {
  auto& cache = quantity == scan::MapQuantity::kModulus ? renders.modulus_maps : renders.maps;
  return cache.get_or_render(scan.id, samples.size(), range, [&] {
    scan::MapImageOptions options;
    options.quantity = quantity;
    options.value_min_n_per_mm = range.min;
    options.value_max_n_per_mm = range.max;
    return scan::render_scan_map_image(scan, samples, options);
  });
}

// A grid index in a query parameter (0 to a million), or a 400 naming it.
std::optional<int> query_index(const std::map<std::string, std::string>& query, const std::string& name) {
  const auto it = query.find(name);
  if (it == query.end()) return std::nullopt;
  const std::string& text = it->second;
  if (text.empty() || text.size() > 7 ||
      !std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c) != 0; }))
    throw ControlError(400, fmt::format("{}: '{}' is not a grid index", name, text), name);
  return std::stoi(text);
}

// ?ix=I&iy=J (that grid point) or ?x_mm=X&y_mm=Y (the sample nearest it): each pair whole.
scan::CurveWhere curve_where_of(const std::map<std::string, std::string>& query) {
  const std::optional<int> ix = query_index(query, "ix"), iy = query_index(query, "iy");
  const std::optional<double> x = query_number(query, "x_mm"), y = query_number(query, "y_mm");
  const auto refuse = [](const char* key) {
    return ControlError(400, fmt::format("{}: a curve is asked for by ix and iy, or by x_mm and y_mm", key),
                        key);
  };
  if ((ix || iy) && (x || y)) throw refuse("ix");
  if (ix || iy) {
    if (!ix || !iy) throw refuse(ix ? "iy" : "ix");
    return storage::GridIndex{*ix, *iy};
  }
  if (!x || !y) throw refuse(x ? "y_mm" : "x_mm");
  return scan::PointMm{*x, *y};
}

// GET /api/compare?a=ID&b=ID: each scan's map value range, the range covering both, and the
// two map images drawn at that common range.
ApiResponse compare_maps(std::optional<storage::Database>& db,
                         const std::map<std::string, std::string>& query, RenderCaches& renders) {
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
    const auto samples = scan::map_input(repo, *scan).samples;
    std::pair<double, double> range;
    try {
      // The map's own value range, from any image of it with these samples.
      std::shared_ptr<const scan::MapImage> image = renders.maps.find_any(*id, samples.size());
      if (!image) image = map_image(renders, *scan, samples, {});
      range = {image->field_min_n_per_mm, image->field_max_n_per_mm};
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

// The scans' database, read as the reading commands read it: an absent file has no scans.
std::optional<storage::Database> open_scans(const std::string& db_path) {
  std::optional<storage::Database> db;
  try {
    db.emplace(storage::Database::open(db_path, {storage::OpenOptions::Mode::kRead}));
  } catch (const storage::StorageError& e) {
    if (e.kind() != storage::StorageError::Kind::kNotFound) throw;
  }
  return db;
}

// GET /api/scans/{id}...: `serve(repo, scan)` with the scan the id names, its status live, or
// the 404 of a malformed or unknown id.
template <typename Serve>
ApiResponse with_scan(const std::string& db_path, const std::string& id_text, Serve&& serve) {
  std::optional<storage::Database> db = open_scans(db_path);
  const auto id = parse_id(id_text);
  if (!id || !db) return error(404, fmt::format("no scan '{}'", id_text));
  storage::Repository repo(*db);
  auto scan = repo.get_scan(*id);
  if (!scan) return error(404, fmt::format("no scan {}", *id));
  scan->status = storage::live_status(db_path, *scan);
  return std::forward<Serve>(serve)(repo, *scan);
}

// GET / and the page's files.
ApiResponse asset(const std::string& path) {
  const std::string name = path == "/" ? "/index.html" : path;
  const auto& assets = embedded_assets();
  const auto found = assets.find(name);
  if (found == assets.end()) return error(404, "no such page");
  return {200, content_type_of(name), std::string(found->second), {{"Cache-Control", "no-cache"}}};
}

// GET /api/scans[?rig=NAME]: the scans (of that rig only, with one), each with its status live
// and, while it runs, its progress as its stored rows tell it; the rigs that have scans in the
// database, whatever the filter; and the scan this console runs.
ApiResponse scan_list(const std::string& db_path, ScanController& controller,
                      const std::map<std::string, std::string>& query) {
  const auto rig = query.find("rig");
  const std::optional<std::int64_t> here = controller.running_scan();
  std::optional<storage::Database> db = open_scans(db_path);
  json list = json::array();
  std::set<std::string> rigs;
  if (db) {
    storage::Repository repo(*db);
    // One query for the list and the rigs: filtering it here costs less than a second query.
    for (auto& l : repo.list_scans()) {
      if (!l.scan.rig.empty()) rigs.insert(l.scan.rig);
      if (rig != query.end() && l.scan.rig != rig->second) continue;
      l.scan.status = storage::live_status(db_path, l.scan);
      const bool running = l.scan.status == storage::ScanStatus::kRunning;
      json j = scan::scan_json(l.scan);
      j["samples"] = l.sample_count;
      j["readings"] = l.reading_count;
      j["running_elsewhere"] = running && here != l.scan.id;
      j["progress"] =
          running ? stored_progress(repo, l.scan, l.sample_count, l.reading_count) : json(nullptr);
      list.push_back(std::move(j));
    }
  }
  return json_response(200, {{"scans", list},
                             {"rigs", rigs},
                             {"rig", rig != query.end() ? json(rig->second) : json(nullptr)},
                             {"running_here", here ? json(*here) : json(nullptr)}});
}

// GET /api/scans/{id}: the record, its counts, events, maps and peaks, and its configuration.
ApiResponse scan_details(storage::Repository& repo, const storage::ScanRecord& scan) {
  json events = json::array();
  for (const auto& e : repo.list_events(scan.id)) {
    events.push_back(
        {{"at", e.time}, {"level", storage::to_string(e.level)}, {"kind", e.kind}, {"message", e.message}});
  }
  json maps = json::array();
  for (const auto& m : repo.list_maps(scan.id)) {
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
  // What the page needs to draw the map and its switch: where the map lies in its image (a
  // click to a point of the scan) and the range of the measured moduli (none: no modulus map).
  json area = nullptr;
  json modulus = nullptr;
  try {
    const scan::MapImageArea a = scan::map_image_area(scan);
    area = {{"image_px", {a.image_width_px, a.image_height_px}},
            {"map_px", {a.left_px, a.top_px, a.width_px, a.height_px}},
            {"x_mm", {a.x_min_mm, a.x_max_mm}},
            {"y_mm", {a.y_min_mm, a.y_max_mm}}};
    if (const auto range = scan::measured_modulus_range(scan::map_input(repo, scan).samples)) {
      modulus = {{"min_kpa", range->min_kpa}, {"median_kpa", range->median_kpa}, {"max_kpa", range->max_kpa}};
    }
  } catch (const core::ConfigError&) {
    // A stored configuration this version no longer reads: the scan is listed, not mapped.
  }
  const std::int64_t samples = repo.count_samples(scan.id);
  const std::int64_t readings = repo.count_readings(scan.id);
  return json_response(200, {{"scan", scan::scan_json(scan)},
                             {"progress", scan.status == storage::ScanStatus::kRunning
                                              ? stored_progress(repo, scan, samples, readings)
                                              : json(nullptr)},
                             {"map_area", area},
                             {"modulus", modulus},
                             {"samples", samples},
                             {"readings", readings},
                             {"lines", repo.list_lines(scan.id).size()},
                             {"events", events},
                             {"maps", maps},
                             {"config_text", scan.config_text}});
}

// GET /api/scans/{id}/samples?format=csv|json
ApiResponse scan_samples(storage::Repository& repo, const storage::ScanRecord& scan,
                         const std::map<std::string, std::string>& query) {
  const auto format = query.find("format");
  const std::string f = format == query.end() ? "json" : format->second;
  if (f != "csv" && f != "json")
    return error(400, fmt::format("format: '{}' is not csv or json", f), "format");
  // A continuous scan's data are its readings, as `palpate export` writes them.
  const bool continuous = scan.strategy == scan::to_string(scan::Strategy::kContinuous);
  std::ostringstream out;
  if (continuous) {
    const auto readings = repo.list_readings(scan.id);
    if (f == "csv") {
      scan::write_readings_csv(out, readings);
    } else {
      scan::write_readings_json(out, scan, readings);
    }
  } else {
    const auto samples = repo.list_samples(scan.id);
    if (f == "csv") {
      scan::write_samples_csv(out, samples);
    } else {
      scan::write_samples_json(out, scan, samples);
    }
  }
  return {200,
          f == "csv" ? "text/csv; charset=utf-8" : "application/json",
          out.str(),
          {{"Content-Disposition", fmt::format("attachment; filename=\"scan_{}.{}\"", scan.id, f)}}};
}

// GET /api/scans/{id}/std.png (`as_png`) and /posterior: an adaptive scan's posterior.
ApiResponse scan_posterior(RenderCaches& renders, storage::Repository& repo, const storage::ScanRecord& scan,
                           bool as_png) {
  const auto samples = repo.list_samples(scan.id);
  try {
    const auto posterior = renders.posteriors.get_or_render(
        scan.id, samples.size(), {}, [&] { return scan::render_scan_posterior_image(scan, samples); });
    if (!as_png) return json_response(200, posterior_json(posterior->posterior));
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

// GET /api/scans/{id}/map.png?min=&max= and modulus.png (`quantity`)
ApiResponse scan_map(RenderCaches& renders, storage::Repository& repo, const storage::ScanRecord& scan,
                     const std::map<std::string, std::string>& query, scan::MapQuantity quantity) {
  const ColourRange range = colour_range_of(query);
  const auto samples = scan::map_input(repo, scan).samples;
  try {
    const auto image = map_image(renders, scan, samples, range, quantity);
    return {200,
            "image/png",
            std::string(image->png.begin(), image->png.end()),
            {{"Cache-Control", "no-cache"},
             {"X-Palpate-Value-Range",
              fmt::format("{} {}", image->field_min_n_per_mm, image->field_max_n_per_mm)}}};
  } catch (const scan::NothingToMapError& e) {
    return error(404, e.what());
  } catch (const std::invalid_argument& e) {
    return error(404, e.what());  // no samples yet
  }
}

// GET /api/scans/{id}/curve?ix=&iy= or ?x_mm=&y_mm=: one sample's force-indentation curve.
ApiResponse scan_curve(storage::Repository& repo, const storage::ScanRecord& scan,
                       const std::map<std::string, std::string>& query) {
  const scan::CurveWhere where = curve_where_of(query);
  const std::optional<scan::SampleCurve> curve = scan::find_sample_curve(repo, scan, where);
  if (!curve) {
    if (const auto* at = std::get_if<storage::GridIndex>(&where))
      return error(404, fmt::format("scan {} has no sample at ix {}, iy {}", scan.id, at->ix, at->iy));
    return error(404, fmt::format("scan {} has no samples yet", scan.id));
  }
  return json_response(200, scan::sample_curve_json(scan, *curve));
}

// POST /api/rig/jog {x_mm, y_mm, z_mm, feed_mm_per_min}
ApiResponse jog(ScanController& controller, const std::string& body) {
  const json j = json::parse(body);
  if (!j.is_object()) return error(400, "jog: the body must be a JSON object");
  const JogResult jog = controller.jog_mm(j.value("x_mm", 0.0), j.value("y_mm", 0.0), j.value("z_mm", 0.0),
                                          j.value("feed_mm_per_min", 600.0));
  json answer = controller.rig_status();
  answer["jog"] = jog.jog;
  if (!jog.force_limited) return json_response(200, answer);
  // The stage stands where the limit stopped it: the answer says so, and where.
  answer["error"] = jog.message;
  answer["key"] = "probe.jog_force_limit_g";
  return json_response(409, answer);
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

struct Api::Call {
  const ApiRequest& request;
  const std::string& path;  // without the query
  const std::map<std::string, std::string>& query;
  const PathParams& params;
};

Api::Api(std::string db_path, std::string token, ScanController& controller, ControlLease& lease,
         RenderCaches& renders, ConfigFolder configs, AuthThrottle::Now now)
    : db_path_(std::move(db_path)),
      token_(std::move(token)),
      controller_(controller),
      lease_(lease),
      configs_(std::move(configs)),
      throttle_(std::move(now)),
      renders_(renders) {
  add_routes();
}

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
    const auto route = routes_.match(request.method, path);
    if (route.outcome == RouteOutcome::kNoMethod)
      return error(405, fmt::format("method {} is not allowed", request.method));
    if (route.outcome == RouteOutcome::kNoPath) return error(404, "no such API path");
    if (route.handler->needs_control && !lease_.claim(request.client))
      return error(409, "another client controls the rig: this one can watch only");
    return route.handler->serve(Call{request, path, query, route.params});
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

// The API, in the order the routes are tried. A GET under /api that no route takes is 404 "no
// such API path"; any other GET is a page file. A POST that needs the control claims it (409
// if another client holds it) before its handler runs, so a POST to an unknown path under
// /api/SECTION claims it too, as it always has; the emergency stop and the plan are anyone's.
void Api::add_routes() {
  const auto anyone = [](std::function<ApiResponse(const Call&)> serve) {
    return Route{false, std::move(serve)};
  };
  const auto controlling = [](std::function<ApiResponse(const Call&)> serve) {
    return Route{true, std::move(serve)};
  };
  const auto no_api_path = [](const Call&) { return error(404, "no such API path"); };
  // An action on /api/scans/{id}: the id checked first, then `act(id)`.
  const auto on_scan = [](std::function<ApiResponse(std::int64_t)> act) {
    return [act = std::move(act)](const Call& c) {
      const auto id = parse_id(c.params["id"]);
      if (!id) return error(404, fmt::format("no scan '{}'", c.params["id"]));
      return act(*id);
    };
  };
  // GET /api/scans/{id}/...: the scan looked up first (404 unless it is there), then `serve`.
  const auto scan_view =
      [this](
          std::function<ApiResponse(storage::Repository&, const storage::ScanRecord&, const Call&)> serve) {
        return Route{false, [this, serve = std::move(serve)](const Call& c) {
                       return with_scan(db_path_, c.params["id"],
                                        [&](storage::Repository& repo, const storage::ScanRecord& scan) {
                                          return serve(repo, scan, c);
                                        });
                     }};
      };

  routes_
      .add("GET", "/api/rig",
           anyone([this](const Call&) { return json_response(200, controller_.rig_status()); }))
      .add("GET", "/api/configs", anyone([this](const Call&) {
             return json_response(
                 200, {{"folder", configs_.configured() ? json(configs_.dir().string()) : json(nullptr)},
                       {"configs", configs_.list()}});
           }))
      .add("GET", "/api/configs/{name}", anyone([this](const Call& c) {
             const std::string name = percent_decode(c.params["name"]);
             auto text = configs_.read(name);
             if (!text) return error(404, fmt::format("no configuration '{}' in the console's folder", name));
             return json_response(200, {{"name", name}, {"text", std::move(*text)}});
           }))
      .add("GET", "/api/compare", anyone([this](const Call& c) {
             std::optional<storage::Database> db = open_scans(db_path_);
             return compare_maps(db, c.query, renders_);
           }))
      .add("GET", "/api/scans",
           anyone([this](const Call& c) { return scan_list(db_path_, controller_, c.query); }))
      .add("GET", "/api/scans/{id}",
           scan_view([](storage::Repository& repo, const storage::ScanRecord& scan, const Call&) {
             return scan_details(repo, scan);
           }))
      .add("GET", "/api/scans/{id}/samples",
           scan_view([](storage::Repository& repo, const storage::ScanRecord& scan, const Call& c) {
             return scan_samples(repo, scan, c.query);
           }))
      .add("GET", "/api/scans/{id}/std.png",
           scan_view([this](storage::Repository& repo, const storage::ScanRecord& scan, const Call&) {
             return scan_posterior(renders_, repo, scan, true);
           }))
      .add("GET", "/api/scans/{id}/posterior",
           scan_view([this](storage::Repository& repo, const storage::ScanRecord& scan, const Call&) {
             return scan_posterior(renders_, repo, scan, false);
           }))
      .add("GET", "/api/scans/{id}/map.png",
           scan_view([this](storage::Repository& repo, const storage::ScanRecord& scan, const Call& c) {
             return scan_map(renders_, repo, scan, c.query, scan::MapQuantity::kStiffness);
           }))
      .add("GET", "/api/scans/{id}/modulus.png",
           scan_view([this](storage::Repository& repo, const storage::ScanRecord& scan, const Call& c) {
             return scan_map(renders_, repo, scan, c.query, scan::MapQuantity::kModulus);
           }))
      .add("GET", "/api/scans/{id}/curve",
           scan_view([](storage::Repository& repo, const storage::ScanRecord& scan, const Call& c) {
             return scan_curve(repo, scan, c.query);
           }))
      .add("GET", "/api/scans/{id}/{rest...}",
           scan_view([](storage::Repository&, const storage::ScanRecord&, const Call&) {
             return error(404, "no such API path");
           }))
      .add("GET", "/api/{rest...}", anyone(no_api_path))
      .add("GET", "/{path...}", anyone([](const Call& c) { return asset(c.path); }));

  routes_
      .add("POST", "/api/plan", anyone([](const Call& c) {
             const scan::ScanConfig config = scan::parse_scan_config(c.request.body, "POST /api/plan");
             return json_response(200, scan::plan_json(config, scan::plan_scan(config)));
           }))
      .add("POST", "/api/rig/estop", anyone([this](const Call&) {
             controller_.emergency_stop();
             return json_response(200, {{"stopped", true}});
           }))
      .add("POST", "/api/control", controlling([](const Call&) {
             return json_response(200, {{"controller", true}});
           }))
      .add("POST", "/api/scans", controlling([this](const Call& c) {
             const std::int64_t id = controller_.start(c.request.body);
             return json_response(201, {{"id", id}});
           }))
      .add("POST", "/api/scans/{id}/pause", controlling(on_scan([this](std::int64_t id) {
             controller_.pause(id);
             return json_response(200, {{"id", id}, {"state", "pausing"}});
           })))
      .add("POST", "/api/scans/{id}/resume", controlling(on_scan([this](std::int64_t id) {
             return json_response(200, {{"id", controller_.resume(id)}, {"state", "running"}});
           })))
      .add("POST", "/api/scans/{id}/stop", controlling(on_scan([this](std::int64_t id) {
             controller_.stop(id);
             return json_response(200, {{"id", id}, {"state", "stopping"}});
           })))
      .add("POST", "/api/scans/{id}/{action}",
           controlling(on_scan([](std::int64_t) { return error(404, "no such API path"); })))
      .add("POST", "/api/rig/jog",
           controlling([this](const Call& c) { return jog(controller_, c.request.body); }))
      .add("POST", "/api/rig/home", controlling([this](const Call&) {
             controller_.home();
             return json_response(200, controller_.rig_status());
           }))
      .add("POST", "/api/rig/unlock", controlling([this](const Call&) {
             controller_.unlock();
             return json_response(200, controller_.rig_status());
           }))
      .add("POST", "/api/{section}/{rest...}", controlling(no_api_path));
}

}  // namespace palp::console
