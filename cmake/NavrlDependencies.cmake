# Finds every Debian package of DESIGN.md §3. A missing one stops configure with the name
# of the Debian package to install (all of them: deploy/install-deps.sh).

include(FindPackageMessage)

# navrl_require(<find_package name> <debian package> [find_package args...])
macro(navrl_require name debian_package)
  find_package(${name} ${ARGN} QUIET)
  if(NOT ${name}_FOUND)
    message(FATAL_ERROR
      "navrl: dependency '${name}' not found. Install the Debian package '${debian_package}' "
      "(or run deploy/install-deps.sh, which installs everything navrl needs).")
  endif()
endmacro()

# navrl_require_pkgconfig(<prefix> <pkg-config module> <debian package>)
macro(navrl_require_pkgconfig prefix module debian_package)
  pkg_check_modules(${prefix} QUIET IMPORTED_TARGET ${module})
  if(NOT ${prefix}_FOUND)
    message(FATAL_ERROR
      "navrl: pkg-config module '${module}' not found. Install the Debian package "
      "'${debian_package}' (or run deploy/install-deps.sh).")
  endif()
endmacro()

find_package(PkgConfig QUIET)
if(NOT PkgConfig_FOUND)
  message(FATAL_ERROR "navrl: pkg-config not found. Install the Debian package 'pkg-config'.")
endif()

find_program(NAVRL_FASTDDSGEN fastddsgen)
if(NOT NAVRL_FASTDDSGEN)
  message(FATAL_ERROR "navrl: 'fastddsgen' not found. Install the Debian package 'fastddsgen'.")
endif()

navrl_require(fastcdr libfastcdr-dev)
navrl_require(fastrtps libfastrtps-dev)
navrl_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
navrl_require_pkgconfig(ODE ode libode-dev)
navrl_require(OpenCV libopencv-dev 4 COMPONENTS core imgproc imgcodecs dnn)
navrl_require(Ceres libceres-dev)
# Debian's Ceres target links ATLAS (libf77blas) directly into every executable. ATLAS's
# sgemm_ then comes first in the symbol search and libtorch's convolutions and linear layers
# run on it: measured, the VAE trainer test went from ~6 min to over 10 (gdb: ATL_sgemm under
# at::native::convolution_backward). The system's libblas.so.3 (the Debian alternative,
# OpenBLAS here) as the first direct dependency keeps libtorch on it.
find_file(NAVRL_SYSTEM_BLAS libblas.so.3 PATHS /usr/lib/${CMAKE_LIBRARY_ARCHITECTURE}
          /usr/lib NO_DEFAULT_PATH)
if(NAVRL_SYSTEM_BLAS)
  add_library(navrl_system_blas INTERFACE)
  target_link_libraries(navrl_system_blas INTERFACE
      "-Wl,--push-state,--no-as-needed" ${NAVRL_SYSTEM_BLAS} "-Wl,--pop-state")
else()
  add_library(navrl_system_blas INTERFACE)
endif()
navrl_require(Torch libtorch-dev)
navrl_require(embree libembree-dev 3)
navrl_require(yaml-cpp libyaml-cpp-dev)
navrl_require(SQLite3 libsqlite3-dev)
navrl_require(HDF5 libhdf5-dev COMPONENTS C CXX)
navrl_require(CLI11 libcli11-dev)
navrl_require(OpenSSL libssl-dev)
navrl_require(ZLIB zlib1g-dev)
navrl_require(Threads libc6-dev)
if(NAVRL_BUILD_TESTS)
  navrl_require(GTest libgtest-dev)
  navrl_require(benchmark libbenchmark-dev)
endif()

find_package_message(navrl_deps
  "navrl: Fast DDS ${fastrtps_VERSION}, Eigen ${Eigen3_VERSION}, ODE ${ODE_VERSION}, OpenCV ${OpenCV_VERSION}, Ceres ${Ceres_VERSION}, Torch ${Torch_VERSION}, Embree ${embree_VERSION}"
  "${fastrtps_VERSION}${Torch_VERSION}")
