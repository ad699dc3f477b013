// skyreach version: the single source of truth.
//
// CMake (cmake/SkyreachVersion.cmake) and pyproject.toml (scikit-build-core's
// regex metadata provider) both read the version from this file, so bump it
// here and nowhere else. Keep SKYREACH_VERSION_STRING a plain string literal on
// one line: both parsers use a regular expression on that line.
#ifndef SKYREACH_VERSION_HPP
#define SKYREACH_VERSION_HPP

#define SKYREACH_VERSION_MAJOR 0
#define SKYREACH_VERSION_MINOR 1
#define SKYREACH_VERSION_PATCH 0
#define SKYREACH_VERSION_STRING "0.1.0"

namespace skyreach {

inline constexpr const char* version = SKYREACH_VERSION_STRING;
inline constexpr int version_major = SKYREACH_VERSION_MAJOR;
inline constexpr int version_minor = SKYREACH_VERSION_MINOR;
inline constexpr int version_patch = SKYREACH_VERSION_PATCH;

namespace detail {
constexpr bool version_streq(const char* a, const char* b) {
  return *a == *b && (*a == '\0' || version_streq(a + 1, b + 1));
}
}  // namespace detail

}  // namespace skyreach

#define SKYREACH_VERSION_STR_IMPL_(x) #x
#define SKYREACH_VERSION_STR_(x) SKYREACH_VERSION_STR_IMPL_(x)
static_assert(
    skyreach::detail::version_streq(SKYREACH_VERSION_STRING,
                                    SKYREACH_VERSION_STR_(SKYREACH_VERSION_MAJOR) "." SKYREACH_VERSION_STR_(
                                        SKYREACH_VERSION_MINOR) "." SKYREACH_VERSION_STR_(SKYREACH_VERSION_PATCH)),
    "SKYREACH_VERSION_STRING must equal MAJOR.MINOR.PATCH");

#endif  // SKYREACH_VERSION_HPP
