#include "cluster/keys.hpp"

#include "core/error.hpp"

#include <zmq.h>

#include <array>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <sys/stat.h>

namespace amrvr::cluster {
namespace {

bool valid_z85_key(const std::string& k) {
  if (k.size() != 40) return false;
  std::array<std::uint8_t, 32> bin{};
  return zmq_z85_decode(bin.data(), k.c_str()) != nullptr;
}

std::vector<std::string> read_lines(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw DataError(path.string() + ": cannot open key file");
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
      line.pop_back();
    lines.push_back(line);
  }
  return lines;
}

std::string checked(const std::string& key, const std::filesystem::path& path, std::size_t line) {
  if (!valid_z85_key(key))
    throw DataError(path.string() + " line " + std::to_string(line) +
                    ": expected a 40-character Z85 CURVE key, got '" + key + "'");
  return key;
}

} // namespace

KeyPair generate_keypair() {
  std::array<char, 41> pub{}, sec{};
  if (zmq_curve_keypair(pub.data(), sec.data()) != 0)
    throw std::runtime_error(std::string("zmq_curve_keypair failed (libzmq without CURVE?): ") +
                             zmq_strerror(zmq_errno()));
  return {std::string(pub.data(), 40), std::string(sec.data(), 40)};
}

void write_keypair(const std::filesystem::path& prefix, const KeyPair& keys) {
  const std::filesystem::path pub = prefix.string() + ".pub";
  const std::filesystem::path key = prefix.string() + ".key";
  for (const auto& p : {pub, key})
    if (std::filesystem::exists(p))
      throw DataError(p.string() + ": exists; refusing to overwrite a key file");
  {
    std::ofstream out(key);
    if (!out) throw DataError(key.string() + ": cannot write");
    ::chmod(key.c_str(), 0600);
    out << "public " << keys.public_key << "\nsecret " << keys.secret_key << '\n';
    if (!out) throw DataError(key.string() + ": write failed");
  }
  std::ofstream out(pub);
  if (!out) throw DataError(pub.string() + ": cannot write");
  out << keys.public_key << '\n';
  if (!out) throw DataError(pub.string() + ": write failed");
}

KeyPair read_secret_key_file(const std::filesystem::path& path) {
  KeyPair kp;
  const auto lines = read_lines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::istringstream ls(lines[i]);
    std::string tag, key;
    ls >> tag >> key;
    if (tag == "public")
      kp.public_key = checked(key, path, i + 1);
    else if (tag == "secret")
      kp.secret_key = checked(key, path, i + 1);
    else if (!tag.empty() && tag[0] != '#')
      throw DataError(path.string() + " line " + std::to_string(i + 1) +
                      ": expected 'public KEY' or 'secret KEY' (a .key file from amrvr keygen)");
  }
  if (kp.public_key.empty() || kp.secret_key.empty())
    throw DataError(path.string() + ": a .key file needs both a 'public' and a 'secret' line");
  return kp;
}

std::string read_public_key_file(const std::filesystem::path& path) {
  const auto lines = read_lines(path);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string& l = lines[i];
    if (l.empty() || l[0] == '#') continue;
    if (l.rfind("public ", 0) == 0) return checked(l.substr(7), path, i + 1);
    if (l.rfind("secret ", 0) == 0) continue;
    return checked(l, path, i + 1);
  }
  throw DataError(path.string() + ": no public key in the file");
}

std::vector<std::string> read_allowed_keys(const std::filesystem::path& path) {
  std::vector<std::string> keys;
  const auto lines = read_lines(path);
  for (std::size_t i = 0; i < lines.size(); ++i)
    if (!lines[i].empty() && lines[i][0] != '#') keys.push_back(checked(lines[i], path, i + 1));
  if (keys.empty())
    throw DataError(path.string() + ": no keys (an allow-list must name at least one)");
  return keys;
}

} // namespace amrvr::cluster
