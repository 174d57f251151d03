// amrvr keygen --out PREFIX: a CURVE key pair for the cluster's encrypted transport, written as
// PREFIX.pub (public, hand out) and PREFIX.key (public + secret, mode 0600). See cluster/keys.hpp.
#include "commands.hpp"

#include "cluster/keys.hpp"

#include <cstdio>

namespace amrvr::app {

void add_keygen_command(CLI::App& app) {
  auto prefix = std::make_shared<std::string>();
  auto* cmd = app.add_subcommand("keygen",
                                 "Write a CURVE key pair PREFIX.pub / PREFIX.key for cluster mode");
  cmd->add_option("--out", *prefix, "file name prefix")->required();
  cmd->callback([prefix] {
    cluster::write_keypair(*prefix, cluster::generate_keypair());
    std::printf("wrote %s.pub and %s.key\n", prefix->c_str(), prefix->c_str());
  });
}

} // namespace amrvr::app
