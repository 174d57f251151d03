amrvr_add_shaders(amrvr_shaders
  fill_ramp.comp
)
add_library(amrvr::shaders ALIAS amrvr_shaders)
