#include "pg_connection.hpp"

#include <cmath>
#include <cstdlib>
#include <memory>
#include <string_view>
#include <unordered_map>
#include <vector>

#include <fmt/format.h>

#include "palp/storage/sql/error.hpp"

namespace palp::storage::postgres::detail {

namespace {

using Kind = StorageError::Kind;

Kind kind_from_sqlstate(std::string_view state) {
  if (state == "23505") return Kind::kDuplicate;
  if (state.substr(0, 2) == "23") return Kind::kConstraint;
  if (state == "40001" || state == "40P01" || state == "55P03") return Kind::kLocked;
  // A read-only transaction, or a role that may not write here.
  if (state == "25006" || state == "42501") return Kind::kReadOnly;
  return Kind::kOther;
}

std::string trimmed(const char* text) {
  std::string s = text ? text : "";
  while (!s.empty() && (s.back() == '\n' || s.back() == ' ')) s.pop_back();
  return s;
}

// The placeholders of the shared SQL as $n: `?` counts on from the largest index so far, `?NNN`
// is NNN, and every `:name` gets one index wherever it appears. Quoted text, identifiers and
// `::` casts are left alone.
struct Rewritten {
  std::string sql;
  std::unordered_map<std::string, int> names;
  int parameters = 0;
};

bool is_name_char(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_';
}

Rewritten rewrite_placeholders(const std::string& in) {
  Rewritten out;
  out.sql.reserve(in.size() + 16);
  char quote = 0;
  for (std::size_t i = 0; i < in.size(); ++i) {
    const char c = in[i];
    if (quote != 0) {
      out.sql += c;
      if (c == quote) quote = 0;
      continue;
    }
    if (c == '\'' || c == '"') {
      quote = c;
      out.sql += c;
      continue;
    }
    if (c == '?') {
      std::size_t j = i + 1;
      while (j < in.size() && in[j] >= '0' && in[j] <= '9') ++j;
      const int index = j > i + 1 ? std::atoi(in.substr(i + 1, j - i - 1).c_str()) : out.parameters + 1;
      out.parameters = std::max(out.parameters, index);
      out.sql += fmt::format("${}", index);
      i = j - 1;
      continue;
    }
    if (c == ':' && i + 1 < in.size() && in[i + 1] == ':') {
      out.sql += "::";
      ++i;
      continue;
    }
    if (c == ':' && i + 1 < in.size() && is_name_char(in[i + 1]) && !(in[i + 1] >= '0' && in[i + 1] <= '9')) {
      std::size_t j = i + 1;
      while (j < in.size() && is_name_char(in[j])) ++j;
      const std::string name = in.substr(i, j - i);
      auto it = out.names.find(name);
      if (it == out.names.end()) it = out.names.emplace(name, ++out.parameters).first;
      out.sql += fmt::format("${}", it->second);
      i = j - 1;
      continue;
    }
    out.sql += c;
  }
  return out;
}

std::string real_text(double value) {
  if (std::isnan(value)) return "NaN";
  if (std::isinf(value)) return value > 0 ? "Infinity" : "-Infinity";
  return fmt::format("{}", value);  // the shortest text that reads back as the same double
}

class PgStatement final : public sql::StatementBackend {
 public:
  PgStatement(PGconn* conn, const std::string& sql, int serial)
      : conn_(conn), rewritten_(rewrite_placeholders(sql)), serial_(serial) {
    const auto n = static_cast<std::size_t>(rewritten_.parameters);
    values_.resize(n);
    null_.assign(n, true);
    binary_.assign(n, 0);
  }
  ~PgStatement() override {
    clear_result();
    if (!prepared_name_.empty() && PQstatus(conn_) == CONNECTION_OK) {
      PQclear(PQexec(conn_, fmt::format("DEALLOCATE {}", prepared_name_).c_str()));
    }
  }
  PgStatement(const PgStatement&) = delete;
  PgStatement& operator=(const PgStatement&) = delete;

  void bind_int64(int index, std::int64_t value) override { set(index, std::to_string(value), false); }
  void bind_real(int index, double value) override { set(index, real_text(value), false); }
  void bind_text(int index, const std::string& value) override { set(index, value, false); }
  void bind_blob(int index, const void* data, std::size_t size) override {
    set(index, std::string(static_cast<const char*>(data), size), true);
  }
  void bind_null(int index) override {
    slot(index);
    null_[static_cast<std::size_t>(index - 1)] = true;
  }
  int parameter_index(const char* name) const override {
    const auto it = rewritten_.names.find(name);
    if (it == rewritten_.names.end()) {
      throw sql::Error(Kind::kOther, 0, 0, "", fmt::format("no parameter named {}", name));
    }
    return it->second;
  }
  bool step() override {
    if (result_ == nullptr) run();
    ++row_;
    return row_ < PQntuples(result_);
  }
  std::int64_t exec() override {
    if (result_ != nullptr) clear_result();
    run();
    const char* n = PQcmdTuples(result_);
    return (n != nullptr && *n != '\0') ? std::strtoll(n, nullptr, 10) : 0;
  }
  std::int64_t insert_id() override {
    if (result_ != nullptr) clear_result();
    run();
    if (PQntuples(result_) != 1 || PQnfields(result_) != 1) {
      throw sql::Error(Kind::kOther, 0, 0, "", "an INSERT ... RETURNING id returned no id");
    }
    return std::strtoll(PQgetvalue(result_, 0, 0), nullptr, 10);
  }
  void reset() override { clear_result(); }
  void clear_bindings() override { null_.assign(null_.size(), true); }
  int column_index(const char* name) const override {
    const int index = result_ ? PQfnumber(result_, name) : -1;
    if (index < 0) throw sql::Error(Kind::kOther, 0, 0, "", fmt::format("no column named {}", name));
    return index;
  }
  bool is_null(int column) const override { return PQgetisnull(result_, row_, check(column)) != 0; }
  std::int64_t int64(int column) const override {
    const char* v = PQgetvalue(result_, row_, check(column));
    // A boolean (a comparison) reads as 1 or 0, as SQLite gives it.
    if (v[0] == 't' && v[1] == '\0') return 1;
    if (v[0] == 'f' && v[1] == '\0') return 0;
    return std::strtoll(v, nullptr, 10);
  }
  double real(int column) const override {
    return std::strtod(PQgetvalue(result_, row_, check(column)), nullptr);
  }
  std::string text(int column) const override {
    const int c = check(column);
    return {PQgetvalue(result_, row_, c), static_cast<std::size_t>(PQgetlength(result_, row_, c))};
  }

 private:
  void slot(int index) const {
    if (index < 1 || index > rewritten_.parameters) {
      throw sql::Error(Kind::kOther, 0, 0, "",
                       fmt::format("parameter index {} outside [1, {}]", index, rewritten_.parameters));
    }
  }
  void set(int index, std::string value, bool binary) {
    slot(index);
    const auto i = static_cast<std::size_t>(index - 1);
    values_[i] = std::move(value);
    null_[i] = false;
    binary_[i] = binary ? 1 : 0;
  }
  int check(int column) const {
    if (result_ == nullptr || row_ < 0 || row_ >= PQntuples(result_) || column < 0 ||
        column >= PQnfields(result_)) {
      throw sql::Error(Kind::kOther, 0, 0, "", fmt::format("no column {} in the current row", column));
    }
    return column;
  }
  void clear_result() {
    if (result_ != nullptr) PQclear(result_);
    result_ = nullptr;
    row_ = -1;
  }
  // The first run sends the statement with its values; one run again is prepared on the server
  // once and from then on only executed.
  void run() {
    const auto n = values_.size();
    std::vector<const char*> values(n);
    std::vector<int> lengths(n);
    for (std::size_t i = 0; i < n; ++i) {
      values[i] = null_[i] ? nullptr : values_[i].c_str();
      lengths[i] = static_cast<int>(values_[i].size());
    }
    const int count = static_cast<int>(n);
    ++runs_;
    if (runs_ == 2 && prepared_name_.empty()) {
      const std::string name = fmt::format("palp_{}", serial_);
      PGresult* prepared = PQprepare(conn_, name.c_str(), rewritten_.sql.c_str(), count, nullptr);
      check_result(conn_, prepared);
      PQclear(prepared);
      prepared_name_ = name;
    }
    result_ = prepared_name_.empty() ? PQexecParams(conn_, rewritten_.sql.c_str(), count, nullptr,
                                                    values.data(), lengths.data(), binary_.data(), 0)
                                     : PQexecPrepared(conn_, prepared_name_.c_str(), count, values.data(),
                                                      lengths.data(), binary_.data(), 0);
    try {
      check_result(conn_, result_);
    } catch (...) {
      result_ = nullptr;  // check_result has cleared it
      throw;
    }
    row_ = -1;
  }

  PGconn* conn_;
  Rewritten rewritten_;
  int serial_;
  std::vector<std::string> values_;
  std::vector<bool> null_;
  std::vector<int> binary_;
  PGresult* result_ = nullptr;
  int row_ = -1;
  int runs_ = 0;
  std::string prepared_name_;
};

}  // namespace

void check_result(PGconn* conn, PGresult* result) {
  const ExecStatusType status = result ? PQresultStatus(result) : PGRES_FATAL_ERROR;
  if (status == PGRES_COMMAND_OK || status == PGRES_TUPLES_OK || status == PGRES_EMPTY_QUERY) return;
  const char* state = result ? PQresultErrorField(result, PG_DIAG_SQLSTATE) : nullptr;
  std::string message = result ? trimmed(PQresultErrorField(result, PG_DIAG_MESSAGE_PRIMARY)) : "";
  if (message.empty()) message = trimmed(PQerrorMessage(conn));
  if (PQstatus(conn) != CONNECTION_OK) {
    message = fmt::format("the connection to the server was lost ({})", message);
  }
  if (result) PQclear(result);
  const std::string sqlstate = state ? state : "";
  throw sql::Error(sqlstate.empty() ? Kind::kOther : kind_from_sqlstate(sqlstate), 0, 0,
                   sqlstate.empty() ? std::string() : fmt::format(" (SQLSTATE {})", sqlstate), message);
}

PgConnection::PgConnection(PGconn* conn, std::string name) : conn_(conn), name_(std::move(name)) {}

PgConnection::~PgConnection() {
  drop_cached_statements();
  PQfinish(conn_);
}

sql::Statement PgConnection::prepare(const std::string& sql) {
  return sql::Statement(std::make_unique<PgStatement>(conn_, sql, ++next_statement_));
}

void PgConnection::exec(const std::string& sql) {
  PGresult* r = PQexec(conn_, sql.c_str());
  check_result(conn_, r);
  PQclear(r);
}

void PgConnection::begin() { exec("BEGIN"); }

void PgConnection::commit() {
  PGresult* r = PQexec(conn_, "COMMIT");
  // A transaction in which a statement failed ends in ROLLBACK, not in an error.
  const bool rolled_back =
      r != nullptr && PQresultStatus(r) == PGRES_COMMAND_OK && std::string_view(PQcmdStatus(r)) == "ROLLBACK";
  if (rolled_back) {
    PQclear(r);
    throw sql::Error(Kind::kOther, 0, 0, "", "the transaction was rolled back");
  }
  check_result(conn_, r);
  PQclear(r);
}

void PgConnection::rollback() noexcept {
  if (PQtransactionStatus(conn_) == PQTRANS_IDLE) return;
  PQclear(PQexec(conn_, "ROLLBACK"));
}

int PgConnection::schema_version() {
  sql::Statement st = prepare("SELECT version FROM palpate_schema");
  return st.step() ? st.column(0).int32() : 0;
}

}  // namespace palp::storage::postgres::detail
