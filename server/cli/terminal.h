#pragma once
/// @file terminal.h
/// What the headless commands share: reading a document file, Ctrl-C, and a progress bar.

#include <atomic>
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace nonholo {

/// The bytes of `file` ("-": standard input); nothing when it cannot be read.
std::optional<std::string> ReadInput(const std::string& file);

/// `file` read and parsed as one JSON document (ParseJsonLimited). When it cannot be read or is
/// not JSON, prints why to stderr (prefixed by `command`, or by the pointer of a bad number) and
/// returns nothing.
std::optional<nlohmann::json> LoadJsonFile(const std::string& file, const std::string& command);

/// Set by SIGINT while an InterruptScope lives.
extern std::atomic<bool> g_interrupted;

/// Installs the SIGINT handler that sets g_interrupted (cleared first) for its lifetime.
class InterruptScope {
 public:
  InterruptScope();
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

 private:
  void (*previous_)(int);
};

/// A progress bar on stderr, drawn only when stderr is a terminal, at most every 100 ms:
/// from the first update when `at_once`, else once 0.5 s have passed (short work shows none).
class ProgressBar {
 public:
  ProgressBar(std::string label, bool at_once);
  /// Clears the bar's line, for what is printed next.
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  /// Draws `fraction` (in [0, 1]) done, with `label` when given (else the constructor's).
  void Update(double fraction, const std::string& label = {});

 private:
  using Clock = std::chrono::steady_clock;
  std::string label_;
  bool enabled_;
  bool at_once_;
  Clock::time_point start_;
  Clock::time_point last_draw_;
  bool drawn_ = false;
};

}  // namespace nonholo
