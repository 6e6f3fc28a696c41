pkg_check_modules(CMOCKA REQUIRED IMPORTED_TARGET cmocka)
# Shared data (../shared/data beside the checkout); tests that need it skip visibly when absent.
get_filename_component(WC_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared/data" ABSOLUTE)
file(GLOB WC_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
include(${CMAKE_CURRENT_SOURCE_DIR}/samples.cmake)
add_library(wc_testutil STATIC testutil.c synth.c robust_matrix.c)
target_link_libraries(wc_testutil PUBLIC wormcrawl_static PkgConfig::CMOCKA)
target_compile_options(wc_testutil PRIVATE ${WC_WARN})
foreach(src ${WC_TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_compile_options(${name} PRIVATE ${WC_WARN})
  target_link_libraries(${name} PRIVATE wc_testutil wc_samples wormcrawl_static PkgConfig::CMOCKA
    PkgConfig::MATIO PkgConfig::HDF5 PkgConfig::LIBZIP PkgConfig::YAJL m)
  if(name STREQUAL "test_cli_table")
    target_sources(${name} PRIVATE ${PROJECT_SOURCE_DIR}/app/cli_table.c)  # the CLI's table parser
  endif()
  if(name STREQUAL "test_cli")
    target_link_libraries(${name} PRIVATE PkgConfig::CAIRO)  # reads back the PNG plots
  endif()
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "WC_SHARED_DATA=${WC_SHARED_DIR};WC_FIXTURES=${CMAKE_CURRENT_SOURCE_DIR}/fixtures;WC_BAD=${CMAKE_CURRENT_SOURCE_DIR}/bad;WC_CLI=$<TARGET_FILE:wormcrawl_cli>;WC_TMP=${CMAKE_CURRENT_BINARY_DIR}"
    SKIP_RETURN_CODE 77)
endforeach()
# the tests/bad cases again under a 256 MB address-space limit and 5 s of CPU, and every input
# through every command (skipped under AddressSanitizer)
add_test(NAME test_bad_limits COMMAND test_bad --limits)
set_tests_properties(test_bad_limits PROPERTIES
  ENVIRONMENT "WC_FIXTURES=${CMAKE_CURRENT_SOURCE_DIR}/fixtures;WC_BAD=${CMAKE_CURRENT_SOURCE_DIR}/bad;WC_CLI=$<TARGET_FILE:wormcrawl_cli>;WC_TMP=${CMAKE_CURRENT_BINARY_DIR}"
  SKIP_RETURN_CODE 77 LABELS limits)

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

# valgrind memcheck over the reader, preprocessing and RFT tests and the CLI on tests/bad
# (CTest label memcheck: `ctest -L memcheck`, run by .ci/run; scripts/test.sh leaves it out).
# Errors in the test or the command are exit 99; suppressions (third-party only, each justified)
# in tests/valgrind.supp. Not in the sanitizer build (valgrind and ASan exclude each other).
find_program(WC_VALGRIND valgrind)
if(WC_VALGRIND AND NOT WORMCRAWL_SANITIZE)
  set(WC_MEMCHECK_TESTS test_wcon test_wcon_malformed test_io_mat test_io_tierpsy test_io_npy_csv
      test_io_eigen test_io_limits test_preproc_limits test_rft_physics test_robust test_minimize
      test_sim_kinematics)
  set(WC_VG ${WC_VALGRIND} -q --error-exitcode=99 --leak-check=full --errors-for-leak-kinds=definite
      --suppressions=${CMAKE_CURRENT_SOURCE_DIR}/valgrind.supp)
  foreach(name ${WC_MEMCHECK_TESTS})
    add_test(NAME memcheck_${name} COMMAND ${WC_VG} $<TARGET_FILE:${name}>)
  endforeach()
  add_test(NAME memcheck_test_bad COMMAND test_bad --valgrind)
  foreach(name ${WC_MEMCHECK_TESTS} test_bad)
    set_tests_properties(memcheck_${name} PROPERTIES
      ENVIRONMENT "WC_SHARED_DATA=${WC_SHARED_DIR};WC_FIXTURES=${CMAKE_CURRENT_SOURCE_DIR}/fixtures;WC_BAD=${CMAKE_CURRENT_SOURCE_DIR}/bad;WC_CLI=$<TARGET_FILE:wormcrawl_cli>;WC_TMP=${CMAKE_CURRENT_BINARY_DIR}"
      SKIP_RETURN_CODE 77 LABELS memcheck TIMEOUT 1800)
  endforeach()
endif()

# Every installed header compiles on its own (C11 and C++17) and includes no private header.
find_program(WC_CXX_FOR_HEADERS NAMES c++ g++)
add_test(NAME test_headers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/headers/check.sh ${PROJECT_SOURCE_DIR}
  ${CMAKE_C_COMPILER} ${WC_CXX_FOR_HEADERS} -- ${WC_PUBLIC_HEADERS})
