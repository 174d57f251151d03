#include "web/access.hpp"

#include "core/error.hpp"

#include <arpa/inet.h>

#include <charconv>
#include <fstream>

namespace amrvr::web {

HttpAddress parse_http_address(const std::string& text, const std::string& option) {
  const auto bad = [&](const std::string& what) {
    return DataError(option + " " + text + ": expected HOST:PORT (e.g. 127.0.0.1:8080), " + what);
  };
  const std::size_t colon = text.rfind(':');
  if (colon == std::string::npos || colon == 0) throw bad("got no port");
  HttpAddress a;
  a.host = text.substr(0, colon);
  if (a.host.front() == '[') {
    if (a.host.size() < 3 || a.host.back() != ']') throw bad("got an unclosed [");
    a.host = a.host.substr(1, a.host.size() - 2);
  }
  const std::string port = text.substr(colon + 1);
  unsigned value = 0;
  const auto [end, ec] = std::from_chars(port.data(), port.data() + port.size(), value);
  if (ec != std::errc{} || end != port.data() + port.size() || value > 65535 || port.empty())
    throw bad("got port '" + port + "'");
  a.port = static_cast<unsigned short>(value);
  unsigned char buf[16];
  if (a.host != "localhost" && inet_pton(AF_INET, a.host.c_str(), buf) != 1 &&
      inet_pton(AF_INET6, a.host.c_str(), buf) != 1)
    throw bad("got host '" + a.host + "', not an IP address");
  return a;
}

bool is_loopback_host(const std::string& host) {
  if (host == "localhost" || host == "::1") return true;
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  return false;
}

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path + ": cannot read the token file");
  std::string line;
  std::getline(in, line);
  const auto first = line.find_first_not_of(" \t\r\n");
  const auto last = line.find_last_not_of(" \t\r\n");
  const std::string token =
      first == std::string::npos ? std::string() : line.substr(first, last - first + 1);
  if (token.size() < 16)
    throw DataError(path + ": token: expected at least 16 characters on the first line, got " +
                    std::to_string(token.size()) + " (e.g. `openssl rand -hex 32 > " + path + "`)");
  for (const char c : token)
    if (c < 0x21 || c > 0x7e || c == '&' || c == '#' || c == '%' || c == '+')
      throw DataError(path + ": token: expected printable ASCII without & # % + or spaces");
  return token;
}

bool same_token(std::string_view given, std::string_view expected) {
  // Every byte of the longer string is visited whatever differs, so the time depends on the
  // lengths only.
  const std::size_t n = std::max(given.size(), expected.size());
  unsigned diff = given.size() == expected.size() ? 0U : 1U;
  for (std::size_t i = 0; i < n; ++i) {
    const auto a = static_cast<unsigned char>(i < given.size() ? given[i] : 0);
    const auto b = static_cast<unsigned char>(i < expected.size() ? expected[i] : 0);
    diff |= static_cast<unsigned>(a ^ b);
  }
  return diff == 0;
}

std::string_view target_path(std::string_view target) {
  return target.substr(0, target.find('?'));
}

std::string query_value(std::string_view target, std::string_view name) {
  const std::size_t q = target.find('?');
  if (q == std::string_view::npos) return {};
  std::string_view rest = target.substr(q + 1);
  while (!rest.empty()) {
    const std::size_t amp = rest.find('&');
    const std::string_view pair = rest.substr(0, amp);
    const std::size_t eq = pair.find('=');
    if (pair.substr(0, eq) == name && eq != std::string_view::npos)
      return std::string(pair.substr(eq + 1));
    if (amp == std::string_view::npos) break;
    rest = rest.substr(amp + 1);
  }
  return {};
}

void check_exposure(const std::string& option, const HttpAddress& address, bool has_token,
                    const std::string& tls_cert, const std::string& tls_key) {
  if (tls_cert.empty() != tls_key.empty())
    throw DataError("TLS needs both --tls-cert and --tls-key");
  if (!is_loopback_host(address.host) && !has_token)
    throw DataError(option + " " + address.host + ":" + std::to_string(address.port) +
                    ": not a loopback address; other interfaces need --token-file FILE (a "
                    "random token the page must present; add --tls-cert/--tls-key to encrypt)");
}

} // namespace amrvr::web
