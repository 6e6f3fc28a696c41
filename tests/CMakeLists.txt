pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
# Shared data (../shared/data beside the checkout); tests that need it skip visibly when absent.
get_filename_component(WC_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
file(GLOB WC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
add_library(wc_testutil STATIC testutil.c synth.c robust_matrix.c)
target_link_libraries(wc_testutil PUBLIC wormcrawl_static PkgConfig::CMOCKA)
target_compile_options(wc_testutil PRIVATE ${WC_WARN})
foreach(src ${WC_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${WC_WARN})
  target_link_libraries(${name} PRIVATE wc_testutil wormcrawl_static PkgConfig::CMOCKA
    PkgConfig::MATIO PkgConfig::HDF5 PkgConfig::LIBZIP PkgConfig::YAJL m)
  if(name STREQUAL "test_cli_table")
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/app/cli_table.c)  # the CLI's table parser
  endif()
  if(name STREQUAL "test_cli")
    target_link_libraries(${name} PRIVATE PkgConfig::CAIRO)  # reads back the PNG plots
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "WC_SHARED_DATA=${WC_SHARED_DIR};WC_FIXTURES=${CMAKE_CURRENT_SOURCE_DIR}/fixtures;WC_CLI=$<TARGET_FILE:wormcrawl_cli>;WC_TMP=${CMAKE_CURRENT_BINARY_DIR}"
    SKIP_RETURN_CODE 77)
endforeach()

# cmake --install gives a usable library, headers, CLI and pkg-config file
add_test(NAME install_pkgconfig COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
if(WORMCRAWL_SANITIZE)
  set_tests_properties(install_pkgconfig PROPERTIES ENVIRONMENT "WC_EXTRA_CFLAGS=-fsanitize=address,undefined")
endif()

# Slurm cluster test: a private single-node Slurm (Debian slurm-wlm, munge) runs the drag
# sweep and a batch fit as sbatch --array jobs with --shard; merged parts must equal the
# single-machine tables. Needs root; exits 77 (skipped) without the packages.
add_test(NAME test_cluster
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cluster/run_cluster_test.sh $<TARGET_FILE:wormcrawl_cli> ${CMAKE_CURRENT_BINARY_DIR}/cluster_scratch)
set_tests_properties(test_cluster PROPERTIES LABELS cluster SKIP_RETURN_CODE 77 TIMEOUT 300)

# Every installed header compiles on its own (C11 and C++17) and includes no private header.
find_program(WC_CXX_FOR_HEADERS NAMES c++ g++)
add_test(NAME test_headers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/headers/check.sh ${PROJECT_SOURCE_DIR}
  ${CMAKE_C_COMPILER} ${WC_CXX_FOR_HEADERS} -- ${WC_PUBLIC_HEADERS})
