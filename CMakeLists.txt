cmake_minimum_required(VERSION 3.22)
project(chor VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()

option(CHOR_WERROR "Treat warnings as errors (CI turns this on)" OFF)
option(CHOR_SANITIZE "Build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(CHOR_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(CHOR_TESTS "Build the tests" ON)
option(CHOR_MPI "Data-parallel training under mpirun (OpenMPI); MPI is initialized only when a launcher starts chor" ON)
option(CHOR_PYTHON "The Python module, import chor (pybind11), on the library the CLI runs" ON)

add_compile_options(-Wall -Wextra)
if(CHOR_WERROR)
  add_compile_options(-Werror)
endif()
if(CHOR_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(CHOR_FUZZ)
  # Instrument the library for coverage-guided fuzzing; the targets add the fuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(fmt REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED)
# The BLAS under the numeric core. OpenBLAS's OpenMP build by default: it runs
# on the same OpenMP threads as the LSTM's time loops, where the pthread build
# would keep its own threads spinning beside them (2 cores, 3-4 threads).
# Debian installs each OpenBLAS build in its own folder; any other value is a
# pkg-config name.
set(CHOR_BLAS "openblas-openmp" CACHE STRING "openblas-openmp, openblas-pthread, openblas-serial, or a pkg-config name")
find_package(PkgConfig REQUIRED)
if(CHOR_BLAS MATCHES "^openblas-(openmp|pthread|serial)$")
  set(ENV{PKG_CONFIG_PATH} "/usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}/${CHOR_BLAS}/pkgconfig:$ENV{PKG_CONFIG_PATH}")
  pkg_check_modules(BLAS REQUIRED IMPORTED_TARGET openblas)
else()
  pkg_check_modules(BLAS REQUIRED IMPORTED_TARGET ${CHOR_BLAS})
endif()

# Stick figures and plots are drawn with Cairo (PNG and SVG surfaces).
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
# Cairo's text goes through fontconfig (libcairo2-dev depends on libfontconfig-dev);
# we call it only to release its caches at exit (render/plot.cpp).
pkg_check_modules(FONTCONFIG REQUIRED IMPORTED_TARGET fontconfig)

# chor studio's HTTP server. Debian 12's libcpp-httplib-dev is the compiled
# (split) build, found by pkg-config (it ships no CMake config).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
# Generated frames as OpenSound Control over UDP (chor generate --stream --osc,
# chor session continue --osc, the studio's osc field): Debian's liblo.
pkg_check_modules(LIBLO REQUIRED IMPORTED_TARGET liblo)
# The studio's web front end; chor studio serves it from here unless --assets says otherwise.
set(CHOR_WEB_ASSETS "${CMAKE_SOURCE_DIR}/web" CACHE PATH "Folder of chor studio's web front end")

# Data-parallel training across processes and machines (chor train under
# mpirun). The C API only: the MPI-2 C++ bindings are deprecated.
if(CHOR_MPI)
  set(MPI_CXX_SKIP_MPICXX ON)
  find_package(MPI REQUIRED COMPONENTS CXX)
endif()

# import chor: the Python module (src/python), built with Debian's pybind11
# for Debian's python3 (whose numpy it hands arrays to), on chor_lib itself:
# the library is then position-independent code, without semantic
# interposition so that its calls inline as they did.
if(CHOR_PYTHON)
  set(CHOR_PYTHON_EXECUTABLE "/usr/bin/python3" CACHE FILEPATH "The python3 the module is built for")
  set(Python_EXECUTABLE ${CHOR_PYTHON_EXECUTABLE})
  set(PYBIND11_FINDPYTHON ON)
  find_package(pybind11 CONFIG REQUIRED)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
  add_compile_options(-fno-semantic-interposition)
endif()

# Where the shared recordings live; tests read them by path, never copy them.
set(CHOR_SHARED_DATA "${CMAKE_SOURCE_DIR}/../shared/data" CACHE PATH "Folder of the shared motion-capture data")

add_subdirectory(src)
if(CHOR_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(CHOR_FUZZ)
  add_subdirectory(fuzz)
endif()
