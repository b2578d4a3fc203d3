find_package(GTest REQUIRED)
file(GLOB SDF_TEST_SOURCES CONFIGURE_DEPENDS cpp/*.cpp)
add_executable(sdf_tests ${SDF_TEST_SOURCES})
target_link_libraries(sdf_tests PRIVATE sdf_kernel GTest::gtest GTest::gtest_main)
target_compile_definitions(sdf_tests PRIVATE
  SDF_MODELS_DIR="${CMAKE_SOURCE_DIR}/../shared/data/models"
  SDF_TEST_TMP="${CMAKE_BINARY_DIR}/test_tmp")
include(GoogleTest)
gtest_discover_tests(sdf_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS cpp)
add_subdirectory(blender)
