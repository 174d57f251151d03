amrvr_add_shaders(amrvr_shaders
  fill_ramp.comp
  sample_volume.comp
)
add_library(amrvr::shaders ALIAS amrvr_shaders)
