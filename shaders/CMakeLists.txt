amrvr_add_shaders(amrvr_shaders
  fill_ramp.comp
  sample_volume.comp
  opacity_check.comp
  slice_geometry.comp
  slice.vert
  slice.frag
  slice.frag@AMRVR_NONUNIFORM
)
add_library(amrvr::shaders ALIAS amrvr_shaders)
