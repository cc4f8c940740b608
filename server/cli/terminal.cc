#include "server/cli/terminal.h"

#include <unistd.h>

#include <cerrno>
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

void ProgressBar::Update(double fraction, const std::string& label) {
  if (!enabled_) return;
  const auto now = Clock::now();
  if (!at_once_ && now - start_ < std::chrono::milliseconds(500)) return;
  if (drawn_ && now - last_draw_ < std::chrono::milliseconds(100) && fraction < 1.0) return;
  constexpr int kWidth = 30;
  const int filled = static_cast<int>(fraction * kWidth + 0.5);
  std::fprintf(stderr, "\r\033[K[%-*s] %3d%%  %s", kWidth, std::string(filled, '#').c_str(),
               static_cast<int>(fraction * 100.0), (label.empty() ? label_ : label).c_str());
  std::fflush(stderr);
  drawn_ = true;
  last_draw_ = now;
}

}  // namespace nonholo
