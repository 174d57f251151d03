#pragma once
// The page's files (web/page/), embedded into the binary at build time by web/embed_page.cmake:
// the server serves these and nothing else, never a file from disk.
#include <cstddef>
#include <string_view>

namespace amrvr::web {

struct PageAsset {
  std::string_view path; // "/index.html"
  std::string_view content_type;
  std::string_view body;
};
extern const PageAsset kPageAssets[];
extern const std::size_t kPageAssetCount;

// The asset a request path names ("/" is "/index.html"); nullptr for any other path.
[[nodiscard]] const PageAsset* find_page_asset(std::string_view path);

} // namespace amrvr::web
