# The stamp of a skyreach_sim build: what its objects depend on, so that another build of this tree
# (the C++ test suite after `pip install .`) can reuse the library instead of compiling it again,
# and only when nothing it depends on differs.
#
# A stamp is a few lines of text: the compiler, flags, build type and Eigen version (the build's
# configuration, skyreach_sim_configuration()), then one hash over every file of cpp/include,
# cpp/src and cmake/ and the top-level CMakeLists.txt, taken when the library is built.
#
#   include(SkyreachSimStamp)
#   skyreach_sim_configuration(<var>)               the configuration line of this build
#   skyreach_sim_stamp(<var> <source-dir> <configuration>)   the whole stamp, hashed now
#   skyreach_sim_write_stamp_after_build(<target>)  writes <target's dir>/skyreach_sim.stamp after
#                                                   each build of it (cmake -P this file)
#   skyreach_sim_prebuilt(<var> <dir>)              the path of <dir>'s skyreach_sim library if its
#                                                   stamp equals this build's, else FALSE (and says
#                                                   why)

set(_skyreach_sim_stamp_file "${CMAKE_CURRENT_LIST_FILE}")

function(skyreach_sim_configuration out)
  string(TOUPPER "${CMAKE_BUILD_TYPE}" _bt)
  # The compiler by its real path: /usr/bin/c++ and /usr/bin/g++ are one compiler on Debian.
  get_filename_component(_cxx "${CMAKE_CXX_COMPILER}" REALPATH)
  set(${out}
    "skyreach_sim stamp 1 | ${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION} ${_cxx} | build type ${CMAKE_BUILD_TYPE} | flags '${CMAKE_CXX_FLAGS} ${CMAKE_CXX_FLAGS_${_bt}}' | Eigen ${Eigen3_VERSION} | ${CMAKE_SYSTEM_NAME} ${CMAKE_SYSTEM_PROCESSOR}"
    PARENT_SCOPE)
endfunction()

function(skyreach_sim_stamp out source_dir configuration)
  file(GLOB_RECURSE _files LIST_DIRECTORIES false
    "${source_dir}/cpp/include/*" "${source_dir}/cpp/src/*" "${source_dir}/cmake/*")
  list(APPEND _files "${source_dir}/CMakeLists.txt")
  list(SORT _files)
  set(_all "")
  foreach(_f IN LISTS _files)
    file(SHA256 "${_f}" _h)
    file(RELATIVE_PATH _rel "${source_dir}" "${_f}")
    string(APPEND _all "${_rel} ${_h}\n")
  endforeach()
  string(SHA256 _sources "${_all}")
  set(${out} "${configuration}\nsources ${_sources}\n" PARENT_SCOPE)
endfunction()

function(skyreach_sim_write_stamp_after_build target)
  skyreach_sim_configuration(_configuration)
  add_custom_command(TARGET ${target} POST_BUILD
    COMMAND "${CMAKE_COMMAND}" "-DSTAMP_SOURCE_DIR=${PROJECT_SOURCE_DIR}" "-DSTAMP_CONFIGURATION=${_configuration}"
            "-DSTAMP_OUT=$<TARGET_FILE_DIR:${target}>/skyreach_sim.stamp" -P "${_skyreach_sim_stamp_file}"
    VERBATIM)
endfunction()

function(skyreach_sim_prebuilt out dir)
  set(${out} FALSE PARENT_SCOPE)
  set(_lib "${dir}/${CMAKE_STATIC_LIBRARY_PREFIX}skyreach_sim${CMAKE_STATIC_LIBRARY_SUFFIX}")
  if(NOT EXISTS "${_lib}" OR NOT EXISTS "${dir}/skyreach_sim.stamp")
    message(STATUS "skyreach_sim: compiled here (${dir} holds no stamped skyreach_sim library)")
    return()
  endif()
  file(READ "${dir}/skyreach_sim.stamp" _have)
  skyreach_sim_configuration(_configuration)
  skyreach_sim_stamp(_want "${PROJECT_SOURCE_DIR}" "${_configuration}")
  if(NOT _have STREQUAL _want)
    string(REPLACE "\n" " / " _have_line "${_have}")
    string(REPLACE "\n" " / " _want_line "${_want}")
    message(STATUS "skyreach_sim: compiled here (the one in ${dir} is of another tree or configuration:\n"
      "    it: ${_have_line}\n    here: ${_want_line})")
    return()
  endif()
  message(STATUS "skyreach_sim: reusing ${_lib} (its stamp matches this tree and configuration)")
  set(${out} "${_lib}" PARENT_SCOPE)
endfunction()

# Script mode (skyreach_sim_write_stamp_after_build): hash the tree now and write the stamp.
if(CMAKE_SCRIPT_MODE_FILE AND DEFINED STAMP_OUT)
  skyreach_sim_stamp(_text "${STAMP_SOURCE_DIR}" "${STAMP_CONFIGURATION}")
  file(WRITE "${STAMP_OUT}" "${_text}")
endif()
