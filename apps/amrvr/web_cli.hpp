#pragma once
// The web server's command-line options, shared by `serve` (one process) and `coordinator --web`
// (the cluster): the address, the token, TLS and the frames' quality, parsed here once.
#include "web/web_server.hpp"

#include <CLI/CLI.hpp>

#include <string>

namespace amrvr::app {

struct WebCli {
  std::string http; // HOST:PORT
  std::string token_file, tls_cert, tls_key;
  int jpeg_quality = 80;
  double moving_scale = 0.5;
};

// Adds --token-file, --tls-cert, --tls-key, --moving-scale and, with `jpeg_quality`,
// --jpeg-quality (the coordinator has its own, for --serve and --web); the address option is the
// command's own (`serve --http`, `coordinator --web`), named `address_option`.
void add_web_options(CLI::App& cmd, WebCli& o, const std::string& address_option,
                     bool jpeg_quality = true);
// The server's options: the address parsed, the token read, the exposure rule checked (a
// non-loopback address needs a token), values checked; DataError naming the option otherwise.
[[nodiscard]] web::WebServerOptions web_server_options(const WebCli& o,
                                                       const std::string& address_option);
// Prints the page's URL on stderr (tests and scripts read the port from it).
void announce_web_server(const char* command, const web::WebServer& server,
                         const web::WebServerOptions& o, const std::string& dataset);

} // namespace amrvr::app
