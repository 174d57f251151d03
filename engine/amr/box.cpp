#include "amr/box.hpp"

#include <sstream>

namespace amrvr::amr {

std::string Box::str() const {
  std::ostringstream s;
  s << "((" << lo[0] << ',' << lo[1] << ',' << lo[2] << ") (" << hi[0] << ',' << hi[1] << ','
    << hi[2] << "))";
  return s.str();
}

} // namespace amrvr::amr
