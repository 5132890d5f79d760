# examples/CMakeLists.txt: the embedding examples and a C++ consumer, built against the installed
# library through its CMake package (make install writes PREFIX/lib/cmake/DrmKernels/).
#
#   make install PREFIX=/tmp/drm                               (from the top of the repository)
#   cmake -S examples -B build/examples -DCMAKE_PREFIX_PATH=/tmp/drm
#   cmake --build build/examples
#   build/examples/nullspace_drmm; build/examples/visual_lifting; build/examples/cxx_consumer
#
# DrmKernels::drmkernels is the shared library (CMake gives the programs an rpath to it);
# -DDrmKernels_USE_STATIC_LIBS=ON links the static one instead. The humanoid for visual_lifting
# is, as in the Makefile here, the installed model with a point named "head" and 18 coordinates,
# else any with a "head"; -DHUMANOID=<model> chooses another.
cmake_minimum_required(VERSION 3.13)
project(drmkernels_examples LANGUAGES C CXX)

find_package(DrmKernels 0.1 CONFIG REQUIRED)

set(CMAKE_C_STANDARD 99)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_CXX_STANDARD 11)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(CMAKE_C_COMPILER_ID MATCHES "GNU|Clang")
  add_compile_options(-Wall -Wextra -pedantic)
endif()

add_executable(nullspace_drmm nullspace_drmm.c)
target_link_libraries(nullspace_drmm PRIVATE DrmKernels::drmkernels)
add_executable(nullspace_drmm_exact nullspace_drmm_exact.c)
target_link_libraries(nullspace_drmm_exact PRIVATE DrmKernels::drmkernels)

add_executable(cxx_consumer cxx_consumer.cpp)
target_link_libraries(cxx_consumer PRIVATE DrmKernels::drmkernels)

if(NOT HUMANOID)
  set(_with_head "")
  foreach(_m IN LISTS DrmKernels_MODELS)
    file(READ "${DrmKernels_MANIFEST_DIR}/${_m}/manifest.json" _manifest)
    if(_manifest MATCHES "\"name\": \"head\"")
      if(_manifest MATCHES "\"nv\": 18,")
        set(HUMANOID ${_m})
        break()
      endif()
      list(APPEND _with_head ${_m})
    endif()
  endforeach()
  if(NOT HUMANOID AND _with_head)
    list(GET _with_head 0 HUMANOID)
  endif()
endif()
if(HUMANOID)
  add_executable(visual_lifting visual_lifting.c)
  target_compile_definitions(visual_lifting PRIVATE DRM_EXAMPLE_MODEL=${HUMANOID})
  target_link_libraries(visual_lifting PRIVATE DrmKernels::drmkernels)
  message(STATUS "visual_lifting: model ${HUMANOID}")
else()
  message(WARNING "no installed model has a point named head: visual_lifting not built")
endif()
