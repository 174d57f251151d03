#pragma once
// Who may use the web server (issue 19): the address it listens on, the token a page must present
// and the rule between them. Pure functions, so the rules are unit-tested without sockets.
//
// Loopback addresses need nothing: only programs on this machine reach them. Any other address
// needs a token (--token-file): a page presents it in its WebSocket URL (`/ws?token=…`, which the
// page takes from its own URL's `#token=…`, a part browsers never send), and the server compares
// it in constant time, so the time a refusal takes says nothing about how much of a guess was
// right. TLS (--tls-cert / --tls-key) keeps the token and the frames off the wire in clear.
#include <string>
#include <string_view>

namespace amrvr::web {

struct HttpAddress {
  std::string host; // an IPv4 or IPv6 address (no brackets) or "localhost"
  unsigned short port = 0;
};
// "HOST:PORT" or "[IPV6]:PORT"; DataError naming `option` otherwise (port 0: any free one).
[[nodiscard]] HttpAddress parse_http_address(const std::string& text, const std::string& option);
// 127.0.0.0/8, ::1 and "localhost".
[[nodiscard]] bool is_loopback_host(const std::string& host);

// The token in a file: its first line without surrounding white space; DataError naming the file
// when it is missing or shorter than 16 characters (a guessable token is no protection).
[[nodiscard]] std::string read_token_file(const std::string& path);
// Equal strings, in time that depends only on their lengths.
[[nodiscard]] bool same_token(std::string_view given, std::string_view expected);
// The value of `name` in a request target's query ("/ws?token=abc" → "abc"), "" when absent.
[[nodiscard]] std::string query_value(std::string_view target, std::string_view name);
// The path of a request target, without its query.
[[nodiscard]] std::string_view target_path(std::string_view target);

// DataError unless `host` is loopback or a token is set, and unless TLS is given as both files or
// neither.
void check_exposure(const std::string& option, const HttpAddress& address, bool has_token,
                    const std::string& tls_cert, const std::string& tls_key);

} // namespace amrvr::web
