#include "server/cli/terminal.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>

#include "server/json/scenario_json.h"

namespace nonholo {

std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free);

namespace {

void OnInterrupt(int) { g_interrupted.store(true); }

}  // namespace

std::optional<std::string> ReadInput(const std::string& file) {
  if (file == "-") {
    return std::string(std::istreambuf_iterator<char>(std::cin), {});
  }
  std::ifstream in(file, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::optional<nlohmann::json> LoadJsonFile(const std::string& file, const std::string& command) {
  const std::optional<std::string> text = ReadInput(file);
  if (!text) {
    std::fprintf(stderr, "%s: cannot read '%s': %s\n", command.c_str(), file.c_str(),
                 std::strerror(errno));
    return std::nullopt;
  }
  ParseResult parsed = ParseJsonLimited(*text);
  if (!parsed.value) {
    if (!parsed.pointer.empty()) {
      std::fprintf(stderr, "%s: %s\n", parsed.pointer.c_str(), parsed.error.c_str());
    } else {
      std::fprintf(stderr, "%s: invalid JSON: %s\n", file.c_str(), parsed.error.c_str());
    }
    return std::nullopt;
  }
  return std::move(parsed.value);
}

InterruptScope::InterruptScope() {
  g_interrupted.store(false);
  previous_ = std::signal(SIGINT, OnInterrupt);
}

InterruptScope::~InterruptScope() { std::signal(SIGINT, previous_); }

ProgressBar::ProgressBar(std::string label, bool at_once)
    : label_(std::move(label)),
      enabled_(isatty(STDERR_FILENO) == 1),
      at_once_(at_once),
      start_(Clock::now()),
      last_draw_(start_) {}

ProgressBar::~ProgressBar() {
  if (drawn_) std::fputs("\r\033[K", stderr);
}

std::string SeeHelp(const std::string& command) {
  return "see 'nonholo " + (command.empty() ? std::string() : command + " ") + "--help'\n";
}

std::string FormatEta(double from, double fraction, double elapsed) {
  if (!(fraction > from) || !(elapsed > 0)) return {};
  const double left = elapsed * (1.0 - fraction) / (fraction - from);
  const auto s = static_cast<long long>(std::llround(left));
  char text[48];
  if (s < 60) {
    std::snprintf(text, sizeof text, "ETA %lld s", s);
  } else if (s < 3600) {
    std::snprintf(text, sizeof text, "ETA %lld min %02lld s", s / 60, s % 60);
  } else {
    std::snprintf(text, sizeof text, "ETA %lld h %02lld min", s / 3600, s / 60 % 60);
  }
  return text;
}

void ProgressBar::Update(double fraction, const std::string& label) {
  if (!enabled_) return;
  const auto now = Clock::now();
  if (!first_fraction_) first_fraction_ = fraction;
  if (!at_once_ && now - start_ < std::chrono::milliseconds(500)) return;
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100) && fraction < 1.0) return;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  const std::string eta =
      FormatEta(*first_fraction_, fraction, std::chrono::duration<double>(now - start_).count());
  std::fprintf(stderr, "\r\033[K[%-*s] %3d%%  %s%s%s", kWidth, std::string(filled, '#').c_str(),
               static_cast<int>(fraction * 100.0), (label.empty() ? label_ : label).c_str(),
               eta.empty() ? "" : "  ", eta.c_str());
  std::fflush(stderr);
  drawn_ = true;
  last_draw_ = now;
}

}  // namespace nonholo
