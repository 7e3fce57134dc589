# Builds mbp_bridge, the executable that instantiates Pinocchio's algorithms on
# casadi::SX. It compiles against the headers and shared libraries shipped by the
# PyPI wheels `pin` and `casadi` (pinned in pyproject.toml: the ABI must match) and
# finds them at run time relative to its own install location.
cmake_minimum_required(VERSION 3.18)
project(monkeybar_pin_bridge LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  # The generator runs once per robot and builds a small expression graph:
  # optimisation would only slow down the (long) template-heavy compile.
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_CXX_FLAGS_RELEASE "-O1")

find_package(Python COMPONENTS Interpreter REQUIRED)

# Locate the wheels from their import locations, without importing them.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import importlib.util as u, pathlib as p; print(p.Path(u.find_spec('pinocchio').origin).parents[4])"
  OUTPUT_VARIABLE CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
    "import importlib.util as u, pathlib as p; print(p.Path(u.find_spec('casadi').origin).parent)"
  OUTPUT_VARIABLE CASADI_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
message(STATUS "cmeel prefix (pin wheel): ${CMEEL_PREFIX}")
message(STATUS "casadi wheel: ${CASADI_DIR}")

foreach(lib pinocchio_default pinocchio_parsers urdfdom_model)
  find_library(MBP_${lib} NAMES ${lib} PATHS "${CMEEL_PREFIX}/lib" NO_DEFAULT_PATH REQUIRED)
endforeach()
find_library(MBP_casadi NAMES casadi PATHS "${CASADI_DIR}" NO_DEFAULT_PATH REQUIRED)

add_executable(mbp_bridge
  bridge/main.cpp bridge/common.cpp bridge/mass.cpp bridge/bias.cpp
  bridge/aba.cpp bridge/frames.cpp)
target_include_directories(mbp_bridge SYSTEM PRIVATE
  "${CASADI_DIR}/include"
  "${CMEEL_PREFIX}/include"
  "${CMEEL_PREFIX}/include/eigen3"
  "${CMEEL_PREFIX}/include/urdfdom_headers")
# The definitions Pinocchio's CMake package exports; without them boost::variant
# over Pinocchio's joint collection does not compile.
target_compile_definitions(mbp_bridge PRIVATE
  BOOST_MPL_LIMIT_LIST_SIZE=30
  BOOST_MPL_LIMIT_VECTOR_SIZE=30
  BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  PINOCCHIO_WITH_URDFDOM
  PINOCCHIO_URDFDOM_HEADERS_MAJOR_VERSION=3
  PINOCCHIO_URDFDOM_HEADERS_MINOR_VERSION=0
  PINOCCHIO_URDFDOM_HEADERS_PATCH_VERSION=0)
target_link_libraries(mbp_bridge PRIVATE
  ${MBP_pinocchio_parsers} ${MBP_pinocchio_default} ${MBP_urdfdom_model} ${MBP_casadi})

# Installed as <site-packages>/monkeybar_pin/_bin/mbp_bridge, beside the wheels'
# <site-packages>/casadi and <site-packages>/cmeel.prefix/lib.
set(MBP_BIN_DIR "monkeybar_pin/_bin")
set_target_properties(mbp_bridge PROPERTIES
  SKIP_BUILD_RPATH OFF
  BUILD_WITH_INSTALL_RPATH OFF
  INSTALL_RPATH "$ORIGIN/../../casadi:$ORIGIN/../../cmeel.prefix/lib"
  INSTALL_RPATH_USE_LINK_PATH OFF)
target_link_options(mbp_bridge PRIVATE "-Wl,--enable-new-dtags")
install(TARGETS mbp_bridge RUNTIME DESTINATION "${MBP_BIN_DIR}")

# The robot descriptions ship inside the package so that an installed (non-editable)
# monkeybar_pin finds them too.
install(DIRECTORY robots/ DESTINATION "monkeybar_pin/robots" FILES_MATCHING PATTERN "*.urdf"
        PATTERN "LICENSE.*")
