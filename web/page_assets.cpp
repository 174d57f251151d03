#include "web/page_assets.hpp"

namespace amrvr::web {

const PageAsset* find_page_asset(std::string_view path) {
  if (path == "/") path = "/index.html";
  for (std::size_t i = 0; i < kPageAssetCount; ++i)
    if (kPageAssets[i].path == path) return &kPageAssets[i];
  return nullptr;
}

} // namespace amrvr::web
