#pragma once
/// @file test_server.h
/// Test helpers: a temporary directory, the paper preset, an in-process `nonholo serve` (store,
/// run service and HTTP server on a free loopback port) and raw HTTP requests.

// clang-format off
// The project's headers (Eigen) come before httplib.h, whose <resolv.h> _res macro breaks Eigen.
#include "server/http/http_server.h"
#include "server/jobs/run_service.h"
#include "server/jobs/study_service.h"
#include "server/store/store.h"
#include <httplib.h>
// clang-format on

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <stdlib.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <thread>

namespace nonholo::testing {

/// A directory removed with everything in it when the object goes.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "nonholo-test-XXXXXX").string();
    path_ = mkdtemp(pattern.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string ReadText(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

/// The paper preset as text.
inline std::string PaperPreset() {
  return ReadText(std::filesystem::path(NONHOLO_SOURCE_DIR) / "data/presets/paper-cdc2022.json");
}

/// The store, run service, study service and HTTP server of `nonholo serve`, in this process.
class TestServer {
 public:
  explicit TestServer(const std::filesystem::path& db, HttpOptions http = {},
                      ServiceOptions service = {}, StudyServiceOptions studies = {}) {
    http.host = "127.0.0.1";
    http.port = 0;
    http.log_requests = false;
    if (http.web_dir == "web") http.web_dir = std::string(NONHOLO_SOURCE_DIR) + "/web";
    if (http.presets_dir == "data/presets") {
      http.presets_dir = std::string(NONHOLO_SOURCE_DIR) + "/data/presets";
    }
    if (http.study_presets_dir == "data/studies") {
      http.study_presets_dir = std::string(NONHOLO_SOURCE_DIR) + "/data/studies";
    }
    if (http.plants_dir == "data/plants") {
      http.plants_dir = std::string(NONHOLO_SOURCE_DIR) + "/data/plants";
    }
    store_ = std::make_unique<Store>(db.string());
    service_ = std::make_unique<RunService>(*store_, service);
    studies_ = std::make_unique<StudyService>(*store_, *service_, studies);
    http_ = std::make_unique<HttpServer>(*service_, *studies_, *store_, http);
    port_ = http_->Bind();
    service_->Start();
    studies_->Start();
    thread_ = std::thread([this] { http_->Listen(); });
    while (!http_->IsRunning()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  ~TestServer() {
    service_->Shutdown();
    http_->Stop();
    thread_.join();
  }

  int port() const { return port_; }
  Store& store() { return *store_; }
  RunService& service() { return *service_; }
  StudyService& studies() { return *studies_; }
  httplib::Client Client() const {
    httplib::Client c("127.0.0.1", port_);
    c.set_read_timeout(30);
    return c;
  }

 private:
  std::unique_ptr<Store> store_;
  std::unique_ptr<RunService> service_;
  std::unique_ptr<StudyService> studies_;
  std::unique_ptr<HttpServer> http_;
  std::thread thread_;
  int port_ = 0;
};

/// Sends raw bytes to 127.0.0.1:port and returns everything the server answers until it closes
/// the connection or 2 s pass.
inline std::string RawRequest(int port, const std::string& bytes) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(static_cast<uint16_t>(port));
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  if (connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    close(fd);
    return {};
  }
  timeval tv{2, 0};
  setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
  send(fd, bytes.data(), bytes.size(), MSG_NOSIGNAL);
  std::string out;
  char buffer[4096];
  while (true) {
    const ssize_t n = recv(fd, buffer, sizeof buffer, 0);
    if (n <= 0) break;
    out.append(buffer, static_cast<std::size_t>(n));
  }
  close(fd);
  return out;
}

/// The status code of a raw HTTP answer ("HTTP/1.1 413 ..." -> 413), 0 if none.
inline int RawStatus(const std::string& answer) {
  if (answer.size() < 12 || !answer.starts_with("HTTP/1.")) return 0;
  return std::stoi(answer.substr(9, 3));
}

}  // namespace nonholo::testing
