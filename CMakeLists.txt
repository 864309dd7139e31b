# The compiled core of flyswatter: a nanobind extension on Pinocchio's and coal's C++ APIs,
# built by scikit-build-core (pyproject.toml). Pinocchio's algorithms are used header-only:
# the extension links no Pinocchio, Boost or urdfdom library, so it loads with any `pin`
# wheel installed beside it, and the numbers of the model come from the Python model at run
# time. Its one shared library is coal's (GJK/EPA distances), from the `libcoal` wheel that
# `pin` depends on; the hulls come from the Python side's shapes at run time.
cmake_minimum_required(VERSION 3.18...3.31)
project(${SKBUILD_PROJECT_NAME} LANGUAGES CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.11 REQUIRED COMPONENTS Interpreter Development.Module)

# The `pin` wheel (with its `build` extra: Eigen and urdfdom's headers) installs
# Pinocchio's headers and CMake configuration under the cmeel prefix of site-packages.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -m cmeel cmake
  OUTPUT_VARIABLE CMEEL_PREFIX_PATH OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
list(APPEND CMAKE_PREFIX_PATH ${CMEEL_PREFIX_PATH})
find_package(pinocchio REQUIRED)
find_package(coal REQUIRED)

execute_process(
  COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
  OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# Ruckig's C++ sources (MIT licence), from its release on PyPI (the tests compare the core
# with that release's Python wheel, which ships headers but no library to link).
# pip fetches the archive (the package index is where this project's dependencies come
# from), its SHA-256 is checked, and its library sources are compiled into the core,
# without the cloud client.
set(RUCKIG_VERSION 0.19.4)
set(RUCKIG_SHA256 71d003bf0ff9aa0031d4520b0290a5ffa6458149f5afce8be3ed6d6fba49ea64)
set(RUCKIG_ARCHIVE "${CMAKE_BINARY_DIR}/ruckig-${RUCKIG_VERSION}.tar.gz")
if(NOT EXISTS "${RUCKIG_ARCHIVE}")
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -m pip download --quiet --no-deps --no-build-isolation
            --no-binary ruckig "ruckig==${RUCKIG_VERSION}" --dest "${CMAKE_BINARY_DIR}"
    COMMAND_ERROR_IS_FATAL ANY)
endif()
file(SHA256 "${RUCKIG_ARCHIVE}" RUCKIG_ARCHIVE_SHA256)
if(NOT RUCKIG_ARCHIVE_SHA256 STREQUAL RUCKIG_SHA256)
  file(REMOVE "${RUCKIG_ARCHIVE}")
  message(FATAL_ERROR "ruckig-${RUCKIG_VERSION}.tar.gz: SHA-256 ${RUCKIG_ARCHIVE_SHA256}, "
                      "expected ${RUCKIG_SHA256}")
endif()
set(RUCKIG_SOURCE_DIR "${CMAKE_BINARY_DIR}/ruckig-${RUCKIG_VERSION}")
if(NOT EXISTS "${RUCKIG_SOURCE_DIR}/include/ruckig/ruckig.hpp")
  file(ARCHIVE_EXTRACT INPUT "${RUCKIG_ARCHIVE}" DESTINATION "${CMAKE_BINARY_DIR}")
endif()
# Ruckig is C++20; the calls into it (cpp/ruckig_motion.cpp) are compiled with it, apart
# from the rest of the core, and reached through a header that includes none of Ruckig's
add_library(flyswatter_ruckig OBJECT
            cpp/ruckig_motion.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/brake.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/position_first_step1.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/position_first_step2.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/position_second_step1.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/position_second_step2.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/position_third_step1.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/position_third_step2.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/velocity_second_step1.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/velocity_second_step2.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/velocity_third_step1.cpp
            ${RUCKIG_SOURCE_DIR}/src/ruckig/velocity_third_step2.cpp)
target_compile_features(flyswatter_ruckig PRIVATE cxx_std_20)
target_include_directories(flyswatter_ruckig SYSTEM PRIVATE "${RUCKIG_SOURCE_DIR}/include")
set_target_properties(flyswatter_ruckig PROPERTIES POSITION_INDEPENDENT_CODE ON
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(flyswatter_ruckig PRIVATE -ffp-contract=off)
endif()
target_compile_options(flyswatter_ruckig PRIVATE $<$<CONFIG:Release>:-O3>)

nanobind_add_module(_flyswatter_core NB_STATIC cpp/module.cpp cpp/dynamics.cpp
                    cpp/kinematics.cpp cpp/kinematics_module.cpp cpp/hit_velocities.cpp
                    cpp/tip_acceleration.cpp
                    cpp/distances.cpp cpp/distances_module.cpp
                    cpp/trajectories.cpp cpp/trajectory_bindings.cpp
                    cpp/clearance.cpp cpp/clearance_bindings.cpp
                    cpp/proof.cpp cpp/proof_bindings.cpp
                    cpp/time_scaling.cpp cpp/time_scaling_bindings.cpp
                    cpp/tracking.cpp cpp/tracking_bindings.cpp
                    cpp/separation.cpp cpp/separation_bindings.cpp
                    cpp/command_torques.cpp cpp/command_torques_bindings.cpp
                    cpp/motion_check.cpp cpp/motion_check_bindings.cpp
                    cpp/cubic_spline.cpp cpp/time_bounds.cpp
                    cpp/stretch.cpp cpp/stretch_bindings.cpp
                    cpp/filter_check.cpp cpp/filter_check_bindings.cpp
                    cpp/servo.cpp cpp/mujoco_periods.cpp cpp/mujoco_stretch.cpp
                    cpp/mujoco_bindings.cpp cpp/ruckig_bindings.cpp
                    cpp/ur_inverse.cpp cpp/ur_inverse_bindings.cpp
                    $<TARGET_OBJECTS:flyswatter_ruckig>)
target_compile_features(_flyswatter_core PRIVATE cxx_std_17)
# the core computes with NumPy's roundings, operation by operation: no fused multiply-add
# (which x86-64's baseline lacks, but other targets contract into)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  target_compile_options(_flyswatter_core PRIVATE -ffp-contract=off)
endif()
# Pinocchio's include directories and definitions, not its libraries (its header target
# also names Boost's serialization library, which nothing here uses): its algorithms are
# templates, compiled here
get_target_property(PINOCCHIO_INCLUDE_DIRS pinocchio::pinocchio_headers INTERFACE_INCLUDE_DIRECTORIES)
get_target_property(PINOCCHIO_DEFINITIONS pinocchio::pinocchio_headers INTERFACE_COMPILE_DEFINITIONS)
target_include_directories(_flyswatter_core SYSTEM PRIVATE ${PINOCCHIO_INCLUDE_DIRS})
target_compile_definitions(_flyswatter_core PRIVATE ${PINOCCHIO_DEFINITIONS})
target_link_libraries(_flyswatter_core PRIVATE Eigen3::Eigen Boost::headers coal::coal)
# MuJoCo's headers, from the `mujoco` wheel (a build requirement, pinned to the release the
# `mujoco` extra installs): the quiet periods read its mjModel and mjData. The core links no
# MuJoCo library: it looks its functions up at run time in the one the mujoco module has
# loaded (and checks its version against the headers'), so it loads without MuJoCo installed.
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c
          "import mujoco, os; print(os.path.join(os.path.dirname(mujoco.__file__), 'include'))"
  OUTPUT_VARIABLE MUJOCO_INCLUDE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
set_source_files_properties(cpp/mujoco_periods.cpp cpp/mujoco_stretch.cpp cpp/mujoco_bindings.cpp
                            PROPERTIES
                            INCLUDE_DIRECTORIES "${MUJOCO_INCLUDE_DIR}")
target_link_libraries(_flyswatter_core PRIVATE ${CMAKE_DL_LIBS})
# coal's target also names the Boost and octomap libraries it links itself: the module needs
# libcoal (and Boost's serialization, which coal's headers refer to), both in the cmeel prefix
target_link_options(_flyswatter_core PRIVATE "LINKER:--as-needed")
# Where libcoal.so is found at run time: the `libcoal` wheel installs it in the cmeel prefix
# of site-packages, at the top level of which a wheel installs the module (hence $ORIGIN's
# cmeel.prefix/lib). A module built in place (src/) finds it in the site-packages of the
# interpreter it is built for, and only there (not where it was linked: an isolated build's
# environment is gone once the build ends).
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_path('purelib'))"
  OUTPUT_VARIABLE PYTHON_PURELIB OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
# built in place: an editable install, or a developer's own CMake build with
# -DFLYSWATTER_INPLACE=ON (a wheel's build ignores the option)
option(FLYSWATTER_INPLACE "Copy the compiled module into src/ after each build" OFF)
if(SKBUILD_STATE STREQUAL "editable" OR (FLYSWATTER_INPLACE AND NOT DEFINED SKBUILD_STATE))
  set(FLYSWATTER_IN_PLACE ON)
else()
  set(FLYSWATTER_IN_PLACE OFF)
endif()
if(FLYSWATTER_IN_PLACE)
  set_target_properties(_flyswatter_core PROPERTIES
    BUILD_WITH_INSTALL_RPATH ON
    INSTALL_RPATH "${PYTHON_PURELIB}/cmeel.prefix/lib")
else()
  set_target_properties(_flyswatter_core PROPERTIES INSTALL_RPATH "$ORIGIN/cmeel.prefix/lib")
endif()
# portable release code: the wheel runs on any x86-64 (no -march=native)
target_compile_options(_flyswatter_core PRIVATE $<$<CONFIG:Release>:-O3>)

# A wheel installs the module at the top level of site-packages. An editable install (or a
# developer's own CMake build with -DFLYSWATTER_INPLACE=ON) puts it beside the sources, in
# src/, as setuptools' in-place builds do, and adds src/ to sys.path by a .pth file: no
# import hook is involved, so PYTHONPATH decides which sources and which compiled module
# are imported (a developer's worktree, mutation testing's copy of src/).
if(FLYSWATTER_IN_PLACE)
  add_custom_command(
    TARGET _flyswatter_core POST_BUILD
    COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:_flyswatter_core> "${CMAKE_CURRENT_SOURCE_DIR}/src/")
endif()
if(SKBUILD_STATE STREQUAL "editable")
  file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/_flyswatter_sources.pth" "${CMAKE_CURRENT_SOURCE_DIR}/src\n")
  install(FILES "${CMAKE_CURRENT_BINARY_DIR}/_flyswatter_sources.pth" DESTINATION .)
else()
  install(TARGETS _flyswatter_core LIBRARY DESTINATION .)
endif()
