#pragma once
// CURVE key files for `amrvr keygen`, `amrvr node` and `amrvr coordinator`:
//   PREFIX.pub   one line: the 40-character Z85 public key (hand it out freely)
//   PREFIX.key   two lines, "public <key>" and "secret <key>" (mode 0600; keep it private)
// An allowed-clients file lists public keys, one per line (or .pub files concatenated); blank
// lines and lines starting with '#' are ignored. Malformed files are DataErrors naming the line.
#include <filesystem>
#include <string>
#include <vector>

namespace amrvr::cluster {

struct KeyPair {
  std::string public_key; // Z85, 40 characters
  std::string secret_key;
};

// zmq_curve_keypair (libzmq built with libsodium); std::runtime_error where CURVE is unavailable.
[[nodiscard]] KeyPair generate_keypair();
// Writes PREFIX.pub and PREFIX.key; refuses to overwrite existing files.
void write_keypair(const std::filesystem::path& prefix, const KeyPair& keys);
[[nodiscard]] KeyPair read_secret_key_file(const std::filesystem::path& path);
// A .pub file, or a .key file (its public line).
[[nodiscard]] std::string read_public_key_file(const std::filesystem::path& path);
[[nodiscard]] std::vector<std::string> read_allowed_keys(const std::filesystem::path& path);

} // namespace amrvr::cluster
