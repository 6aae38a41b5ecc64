#include <libpq-fe.h>

#include <algorithm>
#include <memory>
#include <string>

#include <fmt/format.h>

#include "palp/storage/postgres/pg_database.hpp"
#include "palp/storage/sql/error.hpp"
#include "palp/storage/storage_error.hpp"
#include "pg_connection.hpp"
#include "pg_schema.hpp"

namespace palp::storage::postgres {

namespace {

using Kind = StorageError::Kind;
using detail::PgConnection;

// Where the authority of a URI ends ("scheme://authority/path?query").
struct UriParts {
  std::string userinfo;  // before the last '@' of the authority, if any
  std::string query;     // after '?', if any
  std::size_t userinfo_begin = 0;
};

UriParts split_uri(const std::string& uri) {
  UriParts parts;
  const std::size_t scheme_end = uri.find("://");
  const std::size_t begin = scheme_end == std::string::npos ? 0 : scheme_end + 3;
  const std::size_t end = std::min(uri.find_first_of("/?#", begin), uri.size());
  const std::size_t at = uri.rfind('@', end == 0 ? 0 : end - 1);
  if (at != std::string::npos && at >= begin && at < end) {
    parts.userinfo = uri.substr(begin, at - begin);
    parts.userinfo_begin = begin;
  }
  const std::size_t q = uri.find('?');
  if (q != std::string::npos) parts.query = uri.substr(q + 1);
  return parts;
}

bool query_has_password(const std::string& query) {
  std::size_t start = 0;
  while (start <= query.size()) {
    const std::size_t amp = std::min(query.find('&', start), query.size());
    if (query.compare(start, 9, "password=") == 0) return true;
    start = amp + 1;
  }
  return false;
}

// A password in the URI would end up in shell history, process lists and messages: refused.
void refuse_password_in_uri(const std::string& uri) {
  const UriParts parts = split_uri(uri);
  if (parts.userinfo.find(':') != std::string::npos || query_has_password(parts.query)) {
    throw StorageError(Kind::kOther, display_name(uri), 0, 0,
                       fmt::format("{}: a password in the URI is refused; give it in PGPASSWORD or ~/.pgpass",
                                   display_name(uri)));
  }
}

std::string one_line(const char* text) {
  std::string s = text ? text : "";
  std::replace(s.begin(), s.end(), '\n', ' ');
  std::replace(s.begin(), s.end(), '\t', ' ');
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

std::unique_ptr<PgConnection> connect_checked(const std::string& uri, const std::string& application_name,
                                              std::chrono::milliseconds timeout) {
  refuse_password_in_uri(uri);
  const std::string name = display_name(uri);
  char* parse_error = nullptr;
  PQconninfoOption* parsed = PQconninfoParse(uri.c_str(), &parse_error);
  if (parsed == nullptr) {
    const std::string why = one_line(parse_error);
    PQfreemem(parse_error);
    throw StorageError(
        Kind::kOther, name, 0, 0,
        fmt::format("{}: not a valid PostgreSQL URI: {}", name, why.empty() ? "out of memory" : why));
  }
  PQconninfoFree(parsed);
  // Whole seconds, at least 2 (libpq's own floor); the URI's connect_timeout, later in the list,
  // wins over it.
  const long long seconds = std::max<long long>(2, (timeout.count() + 999) / 1000);
  const std::string timeout_text = std::to_string(seconds);
  const char* keys[] = {"connect_timeout", "dbname", "fallback_application_name", nullptr, nullptr};
  const char* values[] = {timeout_text.c_str(), uri.c_str(), "palpate", nullptr, nullptr};
  if (!application_name.empty()) {
    keys[3] = "application_name";
    values[3] = application_name.c_str();
  }
  PGconn* conn = PQconnectdbParams(keys, values, 1);
  if (conn == nullptr) {
    throw StorageError(Kind::kOther, name, 0, 0, fmt::format("{}: cannot connect: out of memory", name));
  }
  if (PQstatus(conn) != CONNECTION_OK) {
    const std::string host = PQhost(conn) ? PQhost(conn) : "";
    const std::string port = PQport(conn) ? PQport(conn) : "";
    const std::string why = one_line(PQerrorMessage(conn));
    PQfinish(conn);
    // libpq checks the values of the URI's options (a port, an sslmode) only as it connects,
    // before it sends anything: those are a malformed URI, not a server's answer.
    if (why.rfind("invalid ", 0) == 0) {
      throw StorageError(Kind::kOther, name, 0, 0,
                         fmt::format("{}: not a valid PostgreSQL URI: {}", name, why));
    }
    throw StorageError(Kind::kOther, name, 0, 0,
                       fmt::format("{}: cannot connect to the PostgreSQL server {}:{}: {}", name,
                                   host.empty() ? "localhost" : host, port.empty() ? "5432" : port, why));
  }
  // The server's notices (e.g. of an idle statement's deallocation) are not the operator's.
  PQsetNoticeProcessor(
      conn, [](void*, const char*) {}, nullptr);
  return std::make_unique<PgConnection>(conn, name);
}

struct Inspection {
  std::string schema;  // empty: the search_path names no schema that exists
  std::int64_t tables = 0;
  bool marker = false;
  int version = 0;
};

Inspection inspect(PgConnection& c) {
  Inspection info;
  {
    sql::Statement st = c.prepare(
        "SELECT coalesce(current_schema(), ''), (SELECT count(*) FROM pg_tables WHERE schemaname = "
        "current_schema()), (SELECT count(*) FROM pg_tables WHERE schemaname = current_schema() AND "
        "tablename = 'palpate_schema')");
    st.step();
    info.schema = st.column(0).text();
    info.tables = st.column(1).int64();
    info.marker = st.column(2).int64() > 0;
  }
  if (info.marker) {
    sql::Statement st = c.prepare("SELECT application, version FROM palpate_schema");
    int rows = 0;
    while (st.step()) {
      ++rows;
      if (st.column(0).text() != "palpate") info.marker = false;
      info.version = st.column(1).int32();
    }
    if (rows != 1) info.marker = false;
  }
  return info;
}

// The refusals every opening makes before it writes anything.
void refuse_foreign_or_newer(const Inspection& info, const std::string& name) {
  if (info.schema.empty()) {
    throw StorageError(Kind::kNotADatabase, name, 0, 0,
                       fmt::format("{}: the connection's search_path names no schema that exists, so there "
                                   "is nowhere to keep the tables; nothing written",
                                   name));
  }
  if (!info.marker && info.tables > 0) {
    throw StorageError(
        Kind::kNotADatabase, name, 0, 0,
        fmt::format("{}: schema {} holds {} tables but no palpate marker (table palpate_schema): "
                    "a database of another application, not a palpate one; left untouched",
                    name, info.schema, info.tables));
  }
  if (info.version > latest_schema_version()) {
    throw StorageError(Kind::kNewerVersion, name, 0, 0,
                       fmt::format("{}: schema version {} is newer than this palpate knows ({}); use a newer "
                                   "palpate (database left untouched)",
                                   name, info.version, latest_schema_version()));
  }
}

void create_or_migrate(PgConnection& c, const Inspection& info) {
  const auto& steps = detail::migrations();
  std::size_t next = 0;
  if (info.marker) {
    const int done = info.version - detail::kFirstVersion + 1;  // steps already applied
    next = static_cast<std::size_t>(done);
  }
  if (next == 0) {
    c.exec(std::string(steps[0]));
    sql::Statement mark = c.prepare(
        "INSERT INTO palpate_schema (application, version, created_at) VALUES ('palpate', ?, "
        "to_char(now() AT TIME ZONE 'UTC', 'YYYY-MM-DD\"T\"HH24:MI:SS.MS\"Z\"'))");
    mark.bind(1, detail::kFirstVersion);
    mark.exec();
    next = 1;
  }
  for (; next < steps.size(); ++next) {
    c.exec(std::string(steps[next]));
    sql::Statement bump = c.prepare("UPDATE palpate_schema SET version = ?");
    bump.bind(1, static_cast<int>(detail::kFirstVersion + next));
    bump.exec();
  }
}

}  // namespace

int latest_schema_version() {
  return detail::kFirstVersion + static_cast<int>(detail::migrations().size()) - 1;
}

std::string display_name(const std::string& uri) {
  const UriParts parts = split_uri(uri);
  std::string out = uri;
  if (const std::size_t colon = parts.userinfo.find(':'); colon != std::string::npos) {
    out.replace(parts.userinfo_begin + colon + 1, parts.userinfo.size() - colon - 1, "***");
  }
  const std::size_t q = out.find('?');
  if (q != std::string::npos) {
    std::string query = out.substr(q + 1);
    std::size_t start = 0;
    while (start < query.size()) {
      const std::size_t amp = std::min(query.find('&', start), query.size());
      if (query.compare(start, 9, "password=") == 0) {
        query.replace(start + 9, amp - start - 9, "***");
        start += 13;
      } else {
        start = amp + 1;
      }
    }
    out = out.substr(0, q + 1) + query;
  }
  return out;
}

std::unique_ptr<sql::Connection> connect(const std::string& uri, const std::string& application_name) {
  return connect_checked(uri, application_name, OpenOptions{}.busy_timeout);
}

Opened open(const std::string& uri, const OpenOptions& options) {
  std::unique_ptr<PgConnection> c = connect_checked(uri, "", options.busy_timeout);
  const std::string name = display_name(uri);
  const bool read_only =
      options.mode == OpenOptions::Mode::kReadOnly || options.mode == OpenOptions::Mode::kRead;
  try {
    // One transaction for the look and every step, under a lock of the schema: a crash leaves the
    // old schema or the new one, and two processes opening one database cannot both create it.
    sql::Transaction txn(*c);
    Inspection info = inspect(*c);
    refuse_foreign_or_newer(info, name);
    sql::Statement lock = c->prepare("SELECT pg_advisory_xact_lock(hashtext(?))");
    lock.bind(1, "palpate schema " + info.schema);
    lock.exec();
    info = inspect(*c);  // again under the lock: another process may have created it meanwhile
    refuse_foreign_or_newer(info, name);
    if (!info.marker && options.mode != OpenOptions::Mode::kCreateOrMigrate) {
      throw StorageError(Kind::kNotADatabase, name, 0, 0,
                         fmt::format("{}: schema {} holds no palpate database yet (a scan creates one); "
                                     "nothing written",
                                     name, info.schema));
    }
    if (info.marker && info.version < latest_schema_version() && read_only) {
      throw StorageError(Kind::kReadOnly, name, 0, 0,
                         fmt::format("{}: schema version {} needs migrating to {}; open it for writing once",
                                     name, info.version, latest_schema_version()));
    }
    if (!info.marker || info.version < latest_schema_version()) create_or_migrate(*c, info);
    txn.commit();
    if (read_only) c->exec("SET SESSION CHARACTERISTICS AS TRANSACTION READ ONLY");
  } catch (const sql::Error& e) {
    sql::rethrow(e, name, "opening the database");
  }
  Opened out;
  out.connection = std::move(c);
  out.read_only = read_only;
  return out;
}

void check_writable(const std::string& uri) {
  std::unique_ptr<PgConnection> c = connect_checked(uri, "", OpenOptions{}.busy_timeout);
  const std::string name = display_name(uri);
  try {
    const Inspection info = inspect(*c);
    refuse_foreign_or_newer(info, name);
    // What the role may do there, asked of the server rather than found out by a write after
    // the devices moved: create the tables in an empty schema, else add a scan and its samples.
    sql::Statement may = c->prepare(
        info.marker
            ? "SELECT has_table_privilege(quote_ident(current_schema()) || '.scans', 'INSERT, UPDATE') "
              "AND has_table_privilege(quote_ident(current_schema()) || '.samples', 'INSERT')"
            : "SELECT has_schema_privilege(current_schema(), 'CREATE')");
    if (!may.step() || may.column(0).int64() != 1) {
      throw StorageError(
          Kind::kReadOnly, name, 0, 0,
          fmt::format("{}: cannot write the database: the role may not {} in schema {} (read-only "
                      "for it); nothing written",
                      name, info.marker ? "store scans" : "create tables", info.schema));
    }
  } catch (const sql::Error& e) {
    sql::rethrow(e, name, "checking the database");
  }
}

}  // namespace palp::storage::postgres
