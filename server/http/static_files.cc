// The dashboard's files under the web directory, uPlot from its npm package, and index.html for
// the single page's own routes.
#include "server/http/static_files.h"

#include <sys/stat.h>

#include <array>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string_view>

#include "server/http/route_context.h"
#include "server/http/text.h"

namespace nonholo {
namespace {

/// The uPlot files the dashboard loads, served from web/node_modules/uplot/dist/.
constexpr std::array<const char*, 2> kVendorFiles = {"uPlot.iife.min.js", "uPlot.min.css"};

std::string MimeType(const std::string& path) {
  const std::string ext = Lower(std::filesystem::path(path).extension().string());
  if (ext == ".html") return "text/html; charset=utf-8";
  if (ext == ".js" || ext == ".mjs") return "text/javascript; charset=utf-8";
  if (ext == ".css") return "text/css; charset=utf-8";
  if (ext == ".json" || ext == ".map") return "application/json";
  if (ext == ".svg") return "image/svg+xml";
  if (ext == ".png") return "image/png";
  if (ext == ".ico") return "image/x-icon";
  if (ext == ".txt") return "text/plain; charset=utf-8";
  return "application/octet-stream";
}

}  // namespace

std::optional<std::string> SafeFile(const std::string& root, const std::vector<std::string>& rel) {
  std::string path = root;
  struct stat st {};
  for (const std::string& segment : rel) {
    path += "/" + segment;
    if (lstat(path.c_str(), &st) != 0 || S_ISLNK(st.st_mode)) return std::nullopt;
  }
  if (!S_ISREG(st.st_mode)) return std::nullopt;
  return path;
}

std::optional<std::string> MissingUplot(const std::string& web_dir) {
  for (const char* name : kVendorFiles) {
    if (!SafeFile(web_dir, {"node_modules", "uplot", "dist", name})) {
      return "the dashboard's uPlot is missing (node_modules/uplot/dist/" + std::string(name) +
             " under the web directory): its pages show no charts; run server/install_deps.sh";
    }
  }
  return std::nullopt;
}

std::optional<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

void HttpServer::Impl::SendFile(Exchange& ex, const std::string& path) {
  std::optional<std::string> body = ReadFile(path);
  if (!body) throw Problem(ProblemKind::kNotFound, "no such file");
  ex.res.set_header("X-Content-Type-Options", "nosniff");
  WriteValidated(ex, *std::move(body), MimeType(path));
}

void HttpServer::Impl::ServeStatic(Exchange& ex) {
  std::vector<std::string> segments;
  for (std::string_view s : Split(ex.req.path, '/')) {
    if (s.empty()) continue;
    if (s == "." || s == ".." || s.starts_with(".") || s == "node_modules" ||
        s.find('\\') != std::string_view::npos || s.find('\0') != std::string_view::npos) {
      throw Problem(ProblemKind::kNotFound, "no such file");
    }
    segments.emplace_back(s);
  }
  if (segments.size() == 3 && segments[0] == "vendor" && segments[1] == "uplot") {
    for (const char* name : kVendorFiles) {
      if (segments[2] != name) continue;
      if (std::optional<std::string> file =
              SafeFile(options.web_dir, {"node_modules", "uplot", "dist", segments[2]})) {
        return SendFile(ex, *file);
      }
    }
    throw Problem(ProblemKind::kNotFound, "no such file");
  }
  if (segments.empty()) segments.push_back("index.html");
  if (std::optional<std::string> file = SafeFile(options.web_dir, segments)) {
    return SendFile(ex, *file);
  }
  // Dashboard routes (/runs/7, /compare, /new) are the single page's; files have extensions.
  if (segments.back().find('.') == std::string::npos) {
    if (std::optional<std::string> index = SafeFile(options.web_dir, {"index.html"})) {
      return SendFile(ex, *index);
    }
  }
  throw Problem(ProblemKind::kNotFound, "no such file");
}

}  // namespace nonholo
