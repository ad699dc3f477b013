# Helper that makes Eigen from the PyPI package `cmeel-eigen` findable.
#
# cmeel wheels install a CMake prefix at <site-packages>/cmeel.prefix
# (Eigen3Config.cmake lives in <site-packages>/cmeel.prefix/share/eigen3/cmake).
# scikit-build-core puts the site-packages directories of the (isolated) build
# environment on CMAKE_PREFIX_PATH, but CMake does not look into
# <prefix>/cmeel.prefix by itself. This macro looks at every entry of the
# CMAKE_PREFIX_PATH variable and of the CMAKE_PREFIX_PATH environment variable
# and, where <entry>/cmeel.prefix exists, prepends that directory to the
# CMAKE_PREFIX_PATH variable (in the calling scope).
#
# This file is also installed next to skyreachConfig.cmake so that consumers of
# an installed skyreach get the same behaviour for find_dependency(Eigen3).
include_guard(GLOBAL)

macro(skyreach_add_cmeel_prefixes)
  set(_skyreach_cmeel_candidates ${CMAKE_PREFIX_PATH})
  if(DEFINED ENV{CMAKE_PREFIX_PATH})
    # The environment variable uses the platform path separator (':' on Unix).
    file(TO_CMAKE_PATH "$ENV{CMAKE_PREFIX_PATH}" _skyreach_cmeel_env)
    list(APPEND _skyreach_cmeel_candidates ${_skyreach_cmeel_env})
    unset(_skyreach_cmeel_env)
  endif()
  set(_skyreach_cmeel_found "")
  foreach(_skyreach_cmeel_entry IN LISTS _skyreach_cmeel_candidates)
    if(_skyreach_cmeel_entry STREQUAL "")
      continue()
    endif()
    set(_skyreach_cmeel_dir "${_skyreach_cmeel_entry}/cmeel.prefix")
    if(IS_DIRECTORY "${_skyreach_cmeel_dir}")
      list(FIND CMAKE_PREFIX_PATH "${_skyreach_cmeel_dir}" _skyreach_cmeel_index)
      list(FIND _skyreach_cmeel_found "${_skyreach_cmeel_dir}" _skyreach_cmeel_index2)
      if(_skyreach_cmeel_index EQUAL -1 AND _skyreach_cmeel_index2 EQUAL -1)
        list(APPEND _skyreach_cmeel_found "${_skyreach_cmeel_dir}")
      endif()
    endif()
  endforeach()
  if(_skyreach_cmeel_found)
    # Keep the relative order of the original entries.
    list(PREPEND CMAKE_PREFIX_PATH ${_skyreach_cmeel_found})
    if(NOT skyreach_FIND_QUIETLY)
      message(STATUS "skyreach: added cmeel prefix(es) to CMAKE_PREFIX_PATH: ${_skyreach_cmeel_found}")
    endif()
  endif()
  unset(_skyreach_cmeel_candidates)
  unset(_skyreach_cmeel_found)
  unset(_skyreach_cmeel_entry)
  unset(_skyreach_cmeel_dir)
  unset(_skyreach_cmeel_index)
  unset(_skyreach_cmeel_index2)
endmacro()
