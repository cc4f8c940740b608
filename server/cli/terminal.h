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

/// The line a usage error ends with, as git prints it: "see 'nonholo COMMAND --help'" (no
/// COMMAND: "see 'nonholo --help'"), with its newline.
std::string SeeHelp(const std::string& command);

/// The time left of work `fraction` done (in [0, 1]) after `elapsed` seconds, at the rate since
/// it was `from` done: elapsed (1 - fraction) / (fraction - from), as "ETA 42 s", "ETA 3 min 05
/// s" or "ETA 2 h 07 min"; empty before any progress since `from`.
std::string FormatEta(double from, double fraction, double elapsed);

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
/// from the first update when `at_once`, else once 0.5 s have passed (short work shows none);
/// with the time left (FormatEta, from the fraction at the first update: a resumed study's
/// stored samples do not count as speed).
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
  std::optional<double> first_fraction_;  ///< the fraction done at the first update
};

}  // namespace nonholo
