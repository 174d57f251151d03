#include "web_cli.hpp"

#include "core/error.hpp"

#include <cstdio>

namespace amrvr::app {

void add_web_options(CLI::App& cmd, WebCli& o, const std::string& address_option,
                     bool jpeg_quality) {
  cmd.add_option("--token-file", o.token_file,
                 "file whose first line is the token a page must present (open the page as "
                 "URL#token=TOKEN); required for an " +
                     address_option + " address that is not loopback");
  cmd.add_option("--tls-cert", o.tls_cert, "PEM certificate chain: serve HTTPS and WSS");
  cmd.add_option("--tls-key", o.tls_key, "PEM private key of --tls-cert");
  if (jpeg_quality)
    cmd.add_option("--jpeg-quality", o.jpeg_quality, "JPEG quality (1..100) of moving frames")
        ->capture_default_str();
  cmd.add_option("--moving-scale", o.moving_scale,
                 "size of moving frames relative to the page's canvas, (0, 1]")
      ->capture_default_str();
}

web::WebServerOptions web_server_options(const WebCli& o, const std::string& address_option) {
  web::WebServerOptions w;
  w.address = web::parse_http_address(o.http, address_option);
  if (!o.token_file.empty()) w.token = web::read_token_file(o.token_file);
  w.tls_cert = o.tls_cert;
  w.tls_key = o.tls_key;
  web::check_exposure(address_option, w.address, !w.token.empty(), w.tls_cert, w.tls_key);
  if (!(o.jpeg_quality >= 1 && o.jpeg_quality <= 100))
    throw DataError("--jpeg-quality " + std::to_string(o.jpeg_quality) + ": expected 1..100");
  if (!(o.moving_scale > 0.0 && o.moving_scale <= 1.0))
    throw DataError("--moving-scale " + std::to_string(o.moving_scale) + ": expected (0, 1]");
  w.jpeg_quality = o.jpeg_quality;
  w.moving_scale = o.moving_scale;
  return w;
}

void announce_web_server(const char* command, const web::WebServer& server,
                         const web::WebServerOptions& o, const std::string& dataset) {
  const bool v6 = o.address.host.find(':') != std::string::npos;
  std::fprintf(stderr, "amrvr %s: serving %s on %s://%s%s%s:%u/%s\n", command, dataset.c_str(),
               o.tls_cert.empty() ? "http" : "https", v6 ? "[" : "", o.address.host.c_str(),
               v6 ? "]" : "", static_cast<unsigned>(server.port()),
               o.token.empty() ? "" : "#token=(the token file's)");
}

} // namespace amrvr::app
