# Reads the project version from cpp/include/skyreach/version.hpp (the single
# source of truth) so that project(skyreach VERSION ...) never drifts from the
# header or from the Python package metadata.
#
#   skyreach_read_version(<header> <out-var>)
#
# Sets <out-var> to "MAJOR.MINOR.PATCH" in the caller's scope and fails if the
# MAJOR/MINOR/PATCH macros disagree with SKYREACH_VERSION_STRING.
function(skyreach_read_version header out_var)
  if(NOT EXISTS "${header}")
    message(FATAL_ERROR "skyreach: version header not found: ${header}")
  endif()
  foreach(part MAJOR MINOR PATCH)
    file(STRINGS "${header}" _line
         REGEX "^#define[ \t]+SKYREACH_VERSION_${part}[ \t]+[0-9]+[ \t]*$")
    if(NOT _line MATCHES "SKYREACH_VERSION_${part}[ \t]+([0-9]+)")
      message(FATAL_ERROR "skyreach: cannot parse SKYREACH_VERSION_${part} from ${header}")
    endif()
    set(_${part} "${CMAKE_MATCH_1}")
  endforeach()
  file(STRINGS "${header}" _line
       REGEX "^#define[ \t]+SKYREACH_VERSION_STRING[ \t]+\"[^\"]*\"")
  if(NOT _line MATCHES "SKYREACH_VERSION_STRING[ \t]+\"([^\"]*)\"")
    message(FATAL_ERROR "skyreach: cannot parse SKYREACH_VERSION_STRING from ${header}")
  endif()
  set(_string "${CMAKE_MATCH_1}")
  set(_numeric "${_MAJOR}.${_MINOR}.${_PATCH}")
  if(NOT _string STREQUAL _numeric)
    message(FATAL_ERROR
      "skyreach: ${header}: SKYREACH_VERSION_STRING \"${_string}\" does not match "
      "MAJOR.MINOR.PATCH (${_numeric})")
  endif()
  set(${out_var} "${_numeric}" PARENT_SCOPE)
endfunction()
