add_subdirectory(amrvr)
