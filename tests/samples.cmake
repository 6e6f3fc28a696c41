# wc_samples: small valid files of every format written from code (tests/samples.h), for the fuzz
# seeds (tests/fuzz) and the damaged inputs of tests/bad. Included by tests/ and tests/fuzz/.
if(NOT TARGET wc_samples)
  add_library(wc_samples STATIC ${CMAKE_CURRENT_LIST_DIR}/samples.c)
  target_compile_options(wc_samples PRIVATE ${WC_WARN})
  target_include_directories(wc_samples PUBLIC ${CMAKE_CURRENT_LIST_DIR})
  target_link_libraries(wc_samples PUBLIC wormcrawl_static PkgConfig::MATIO PkgConfig::HDF5 PkgConfig::LIBZIP PkgConfig::ZLIB m)
endif()
