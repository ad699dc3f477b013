// Downstream consumer of an installed skyreach (see CMakeLists.txt).
#include <skyreach/version.hpp>

#include <cstdio>
#include <cstring>

int main() {
  std::printf("skyreach %s\n", skyreach::version);
#ifdef SKYREACH_CONSUMER_PACKAGE_VERSION
  if (std::strcmp(skyreach::version, SKYREACH_CONSUMER_PACKAGE_VERSION) != 0) {
    std::fprintf(stderr, "version mismatch: header %s, CMake package %s\n", skyreach::version,
                 SKYREACH_CONSUMER_PACKAGE_VERSION);
    return 1;
  }
#endif
  return 0;
}
