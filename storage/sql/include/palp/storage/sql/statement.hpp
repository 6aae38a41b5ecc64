#pragma once
// A prepared statement of either backend, as the repositories see it. Parameters are bound by
// index (from 1) or by name (":name", which is the same index wherever it appears); columns are
// read by index (from 0) or by name. The shared SQL is SQLite's: `?` and `:name` placeholders, and
// `INSERT ... RETURNING id` for a new row's id, which both backends run.

#include <cstdint>
#include <memory>
#include <string>

namespace palp::storage::sql {

// What a backend implements. Every call throws sql::Error when the database refuses it.
class StatementBackend {
 public:
  virtual ~StatementBackend() = default;
  virtual void bind_int64(int index, std::int64_t value) = 0;
  virtual void bind_real(int index, double value) = 0;
  virtual void bind_text(int index, const std::string& value) = 0;
  virtual void bind_blob(int index, const void* data, std::size_t size) = 0;
  virtual void bind_null(int index) = 0;
  // The index of ":name"; throws sql::Error when the statement has no such parameter.
  virtual int parameter_index(const char* name) const = 0;
  // Runs the statement on the first call, then moves to the next row: false when there is none.
  virtual bool step() = 0;
  // Runs a statement that returns no row; the number of rows it changed.
  virtual std::int64_t exec() = 0;
  // Runs an `INSERT ... RETURNING id` to its end; the new row's id.
  virtual std::int64_t insert_id() = 0;
  virtual void reset() = 0;           // to run again with the same bindings
  virtual void clear_bindings() = 0;  // every parameter NULL
  virtual int column_index(const char* name) const = 0;
  virtual bool is_null(int column) const = 0;
  virtual std::int64_t int64(int column) const = 0;
  virtual double real(int column) const = 0;
  virtual std::string text(int column) const = 0;
};

class Statement;

// One column of the current row.
class Column {
 public:
  Column(const StatementBackend& st, int index) : st_(&st), index_(index) {}
  bool is_null() const { return st_->is_null(index_); }
  std::int64_t int64() const { return st_->int64(index_); }
  int int32() const { return static_cast<int>(st_->int64(index_)); }
  double real() const { return st_->real(index_); }
  std::string text() const { return st_->text(index_); }

 private:
  const StatementBackend* st_;
  int index_;
};

class Statement {
 public:
  explicit Statement(std::unique_ptr<StatementBackend> backend) : st_(std::move(backend)) {}

  void bind(int index, std::int64_t value) { st_->bind_int64(index, value); }
  void bind(int index, int value) { st_->bind_int64(index, value); }
  void bind(int index, double value) { st_->bind_real(index, value); }
  void bind(int index, const std::string& value) { st_->bind_text(index, value); }
  void bind(int index, const char* value) { st_->bind_text(index, value); }
  void bind_null(int index) { st_->bind_null(index); }
  void bind_blob(int index, const void* data, std::size_t size) { st_->bind_blob(index, data, size); }

  void bind(const char* name, std::int64_t value) { bind(st_->parameter_index(name), value); }
  void bind(const char* name, int value) { bind(st_->parameter_index(name), value); }
  void bind(const char* name, double value) { bind(st_->parameter_index(name), value); }
  void bind(const char* name, const std::string& value) { bind(st_->parameter_index(name), value); }
  void bind(const char* name, const char* value) { bind(st_->parameter_index(name), value); }
  void bind_null(const char* name) { bind_null(st_->parameter_index(name)); }

  bool step() { return st_->step(); }
  std::int64_t exec() { return st_->exec(); }
  // Runs an `INSERT ... RETURNING id` to its end; the new row's id.
  std::int64_t insert_id() { return st_->insert_id(); }
  void reset() { st_->reset(); }
  void clear_bindings() { st_->clear_bindings(); }

  Column column(int index) const { return Column(*st_, index); }
  Column column(const char* name) const { return Column(*st_, st_->column_index(name)); }

 private:
  std::unique_ptr<StatementBackend> st_;
};

// A statement prepared once on its connection and lent out again and again. Preparing the
// 34-column sample insert took about 220,000 instructions on SQLite, two thirds of what storing a
// sample costs, so the statements of the commit path (a sample, its curve, a line and its readings,
// an event) are kept. The loan resets the statement and clears its bindings when it ends, however
// it ends, so a statement never holds a lock or an old value past its use.
class StatementLoan {
 public:
  explicit StatementLoan(Statement& st) : st_(&st) {}
  StatementLoan(const StatementLoan&) = delete;
  StatementLoan& operator=(const StatementLoan&) = delete;
  ~StatementLoan();
  Statement& operator*() { return *st_; }
  Statement* operator->() { return st_; }

 private:
  Statement* st_;
};

}  // namespace palp::storage::sql
