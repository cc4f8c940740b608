#pragma once
/// @file sqlite.h
/// Internal to store/: SQLite connections with cached prepared statements, statements with
/// typed binds and reads, transactions, and the reader connections the Store lends.

#include <sqlite3.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <utility>

#include "server/store/store.h"

namespace nonholo {

// ---------------------------------------------------------------------------------------------
// Connections and statements

/// A prepared statement borrowed from a connection's cache; reset when it goes out of scope.
class Statement {
 public:
  Statement(sqlite3* db, sqlite3_stmt* stmt) : db_(db), stmt_(stmt) {}
  ~Statement() {
    sqlite3_reset(stmt_);
    sqlite3_clear_bindings(stmt_);
  }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& Bind(int i, std::int64_t v) { return Check(sqlite3_bind_int64(stmt_, i, v)); }
  Statement& Bind(int i, int v) { return Bind(i, static_cast<std::int64_t>(v)); }
  Statement& Bind(int i, double v) { return Check(sqlite3_bind_double(stmt_, i, v)); }
  Statement& Bind(int i, std::string_view v) {
    return Check(
        sqlite3_bind_text(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_TRANSIENT));
  }
  Statement& Bind(int i, const std::string& v) { return Bind(i, std::string_view(v)); }
  Statement& Bind(int i, const char* v) { return Bind(i, std::string_view(v)); }
  /// Binds text, or NULL when empty.
  Statement& BindTextOrNull(int i, const std::string& v) {
    return v.empty() ? Check(sqlite3_bind_null(stmt_, i)) : Bind(i, v);
  }
  Statement& BindNull(int i) { return Check(sqlite3_bind_null(stmt_, i)); }
  Statement& BindBlob(int i, std::string_view v) {
    return Check(sqlite3_bind_blob(stmt_, i, v.data(), static_cast<int>(v.size()), SQLITE_STATIC));
  }

  /// Advances; true while there is a row.
  bool Step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    throw StoreError(std::string("database error: ") + sqlite3_errmsg(db_));
  }
  /// Runs a statement that returns no rows.
  void Run() {
    while (Step()) {
    }
  }

  bool IsNull(int c) const { return sqlite3_column_type(stmt_, c) == SQLITE_NULL; }
  std::int64_t Int(int c) const { return sqlite3_column_int64(stmt_, c); }
  double Double(int c) const { return sqlite3_column_double(stmt_, c); }
  std::string Text(int c) const {
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, c));
    return p ? std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string();
  }
  std::string_view Blob(int c) const {
    const auto* p = static_cast<const char*>(sqlite3_column_blob(stmt_, c));
    return p ? std::string_view(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, c)))
             : std::string_view();
  }
  std::optional<std::int64_t> OptInt(int c) const {
    return IsNull(c) ? std::nullopt : std::optional<std::int64_t>(Int(c));
  }

 private:
  Statement& Check(int rc) {
    if (rc != SQLITE_OK) throw StoreError(std::string("database error: ") + sqlite3_errmsg(db_));
    return *this;
  }
  sqlite3* db_;
  sqlite3_stmt* stmt_;
};

/// Simple case folding of UTF-8 text, one code point at a time: lower(upper(c)) in the C.UTF-8
/// locale ("Ä" -> "ä", "ς" and "Σ" -> "σ", "ſ" -> "s"), so that names compare case-insensitively
/// in any script; no folding to several characters ("ß" stays "ß"). Bytes that are not UTF-8 are
/// kept as they are.
std::string FoldCase(std::string_view text);

/// The SQL function nonholo_fold(text): FoldCase.
void FoldFunction(sqlite3_context* context, int, sqlite3_value** args);

/// The LIKE pattern (with ESCAPE '\\') of the names that contain `text`, ignoring case as
/// nonholo_fold does: "%" + FoldCase(text) with %, _ and \\ escaped + "%".
std::string ContainsPattern(std::string_view text);

/// "(?, ?, ..., ?)" with `n` >= 1 placeholders, for `column IN (...)`.
std::string Placeholders(std::size_t n);

/// What a connection is for.
enum class Role {
  kWriter,        ///< the one writer
  kReader,        ///< a reader of rows, one per concurrent request
  kSeriesReader,  ///< the one reader of series chunks
};

/// One SQLite connection with its cache of prepared statements. Used by one thread at a time.
class Connection {
 public:
  Connection(const std::string& path, Role role) {
    const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX;
    if (sqlite3_open_v2(path.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
      const std::string message = db_ ? sqlite3_errmsg(db_) : "out of memory";
      sqlite3_close(db_);
      throw StoreError("cannot open database " + path + ": " + message);
    }
    sqlite3_extended_result_codes(db_, 1);
    sqlite3_create_function_v2(db_, "nonholo_fold", 1,
                               SQLITE_UTF8 | SQLITE_DETERMINISTIC | SQLITE_INNOCUOUS, nullptr,
                               &FoldFunction, nullptr, nullptr, nullptr);
    Exec("PRAGMA busy_timeout = 10000");
    Exec("PRAGMA foreign_keys = ON");
    Exec("PRAGMA synchronous = FULL");
    if (role == Role::kWriter) return;
    Exec("PRAGMA query_only = ON");
    if (role == Role::kSeriesReader) {
      // Chunks are read page by page: a map of the file saves a system call per page (tens of
      // microseconds each on a virtual machine). One connection maps it, so that the mapped
      // pages count once in the resident set (they are the kernel's page cache, reclaimable).
      Exec("PRAGMA mmap_size = 1073741824");
    } else {
      Exec("PRAGMA mmap_size = 0");
    }
    // Decoded chunks are cached above SQLite: its page cache only needs the b-tree's inner pages.
    Exec("PRAGMA cache_size = -2048");
  }
  ~Connection() {
    for (auto& [sql, stmt] : cache_) sqlite3_finalize(stmt);
    sqlite3_close(db_);
  }
  Connection(const Connection&) = delete;
  Connection& operator=(const Connection&) = delete;

  /// Runs one or more statements without parameters.
  void Exec(const char* sql) {
    char* error = nullptr;
    if (sqlite3_exec(db_, sql, nullptr, nullptr, &error) != SQLITE_OK) {
      const std::string message = error ? error : sqlite3_errmsg(db_);
      sqlite3_free(error);
      throw StoreError("database error: " + message);
    }
  }

  /// A cached prepared statement for `sql`.
  Statement Prepare(const std::string& sql) {
    auto it = cache_.find(sql);
    if (it == cache_.end()) {
      sqlite3_stmt* stmt = nullptr;
      if (sqlite3_prepare_v3(db_, sql.c_str(), static_cast<int>(sql.size()),
                             SQLITE_PREPARE_PERSISTENT, &stmt, nullptr) != SQLITE_OK) {
        throw StoreError(std::string("database error: ") + sqlite3_errmsg(db_));
      }
      it = cache_.emplace(sql, stmt).first;
    }
    return Statement(db_, it->second);
  }

  /// Rows changed by the last INSERT, UPDATE or DELETE.
  std::int64_t Changes() { return sqlite3_changes(db_); }

  /// Single text value of a pragma or query.
  std::string QueryText(const std::string& sql) {
    Statement s = Prepare(sql);
    return s.Step() ? s.Text(0) : std::string();
  }

 private:
  sqlite3* db_ = nullptr;
  std::unordered_map<std::string, sqlite3_stmt*> cache_;
};

/// A transaction that rolls back unless committed.
class Transaction {
 public:
  Transaction(Connection& c, const char* begin) : c_(c) { c_.Exec(begin); }
  ~Transaction() {
    if (!done_) {
      try {
        c_.Exec("ROLLBACK");
      } catch (const StoreError&) {
        // The transaction is already gone (SQLite rolled it back itself).
      }
    }
  }
  void Commit() {
    c_.Exec("COMMIT");
    done_ = true;
  }

 private:
  Connection& c_;
  bool done_ = false;
};

/// Write transaction: takes the write lock at BEGIN (busy_timeout applies there).
class WriteTransaction : public Transaction {
 public:
  explicit WriteTransaction(Connection& c) : Transaction(c, "BEGIN IMMEDIATE") {}
};

/// Read transaction: one consistent snapshot across several statements.
class ReadTransaction : public Transaction {
 public:
  explicit ReadTransaction(Connection& c) : Transaction(c, "BEGIN") {}
};

/// A reader connection borrowed from the pool; returned on destruction.
class Store::Lease {
 public:
  Lease(Store& store, std::unique_ptr<Connection> c) : store_(store), c_(std::move(c)) {}
  ~Lease() {
    std::lock_guard lock(store_.pool_mutex_);
    store_.readers_.push_back(std::move(c_));
  }
  Lease(const Lease&) = delete;
  Lease& operator=(const Lease&) = delete;
  Connection& operator*() { return *c_; }
  Connection* operator->() { return c_.get(); }

 private:
  Store& store_;
  std::unique_ptr<Connection> c_;
};

}  // namespace nonholo
