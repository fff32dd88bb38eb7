cmake_minimum_required(VERSION 3.20)

# The version lives in package.xml only; scikit-build-core passes it in, plain CMake reads it.
if(NOT DEFINED SKBUILD_PROJECT_VERSION)
  file(READ "${CMAKE_CURRENT_SOURCE_DIR}/package.xml" _package_xml)
  string(REGEX MATCH "<version>([^<]+)</version>" _ "${_package_xml}")
  set(SKBUILD_PROJECT_VERSION "${CMAKE_MATCH_1}")
endif()
project(cad_layer VERSION ${SKBUILD_PROJECT_VERSION} LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  message(STATUS "No CMAKE_BUILD_TYPE given: using Release")
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

if(DEFINED SKBUILD)
  set(_build_python_default ON)
else()
  set(_build_python_default OFF)
endif()
option(CAD_BUILD_PYTHON "Build the pybind11 modules cad_layer._native (runtime) and cad_train.sim._raycast (simulator)"
       ${_build_python_default})
option(CAD_WITH_PCL "Build the PCL adapter's C++ tests (cad/pcl_adapters.hpp); nothing else needs PCL" OFF)
option(CAD_BUILD_TESTS "Build the C++ tests (ctest)" OFF)
option(CAD_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(CAD_BUILD_FUZZERS "Build the libFuzzer harnesses with ASan + UBSan (clang only; tools/fuzz.sh)" OFF)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
if(CAD_WITH_PCL)
  find_package(PCL 1.10 REQUIRED COMPONENTS common)
endif()

# Flags for our own targets only; dependencies' headers come in as SYSTEM and stay quiet.
function(cad_target_defaults target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                                            # bit-exact arithmetic against the numpy reference
                                            -ffp-contract=off
                                            # sqrt without an errno branch, so point loops vectorise
                                            -fno-math-errno -fno-trapping-math)
  if(CAD_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined -fno-omit-frame-pointer
                                              -fno-sanitize-recover=undefined)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
endfunction()

# What the runtime runs: the PointCloud2 decoder, the pillarizer and per-pillar statistics.
add_library(cad_core STATIC
  cpp/src/buffer.cpp
  cpp/src/grid_spec.cpp
  cpp/src/pillarizer.cpp
  cpp/src/pointcloud2.cpp)
target_include_directories(cad_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(cad_core PUBLIC Eigen3::Eigen)
cad_target_defaults(cad_core)

# The simulator's ray caster: training side only.
add_library(cad_raycast STATIC cpp/src/raycast.cpp)
target_include_directories(cad_raycast PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
cad_target_defaults(cad_raycast)

if(CAD_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 CONFIG REQUIRED)
  pybind11_add_module(_native cpp/bindings/runtime_module.cpp)
  target_link_libraries(_native PRIVATE cad_core)
  target_compile_definitions(_native PRIVATE CAD_VERSION="${PROJECT_VERSION}")
  cad_target_defaults(_native)
  install(TARGETS _native LIBRARY DESTINATION cad_layer)
  pybind11_add_module(_raycast cpp/bindings/raycast_module.cpp)
  target_link_libraries(_raycast PRIVATE cad_raycast)
  cad_target_defaults(_raycast)
  install(TARGETS _raycast LIBRARY DESTINATION cad_train/sim)
  # Package data: a wheel installed outside the repository finds the shipped model and the presets.
  install(FILES models/cad_cpu_sim.pt DESTINATION cad_layer/models)
  install(DIRECTORY config/ DESTINATION cad_train/config FILES_MATCHING PATTERN "*.yaml" PATTERN "*.rviz")
endif()

if(CAD_BUILD_TESTS)
  enable_testing()
  add_executable(test_core cpp/tests/test_core.cpp)
  target_link_libraries(test_core PRIVATE cad_core)
  if(CAD_WITH_PCL)
    target_include_directories(test_core SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
    target_link_libraries(test_core PRIVATE ${PCL_COMMON_LIBRARIES})
    target_compile_definitions(test_core PRIVATE CAD_WITH_PCL)
  endif()
  cad_target_defaults(test_core)
  add_test(NAME test_core COMMAND test_core)
endif()

if(CAD_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "CAD_BUILD_FUZZERS needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # The core's sources are compiled into each harness with the fuzzer's coverage and the sanitizers.
  set(_fuzz_flags -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
  foreach(harness fuzz_pointcloud2 fuzz_pillarizer)
    add_executable(${harness} cpp/fuzz/${harness}.cpp cpp/src/buffer.cpp cpp/src/grid_spec.cpp
                              cpp/src/pillarizer.cpp cpp/src/pointcloud2.cpp)
    target_include_directories(${harness} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
    target_link_libraries(${harness} PRIVATE Eigen3::Eigen)
    target_compile_options(${harness} PRIVATE ${_fuzz_flags})
    target_link_options(${harness} PRIVATE ${_fuzz_flags})
  endforeach()
endif()
