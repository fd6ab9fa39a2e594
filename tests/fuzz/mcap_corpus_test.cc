// Replays a kept fuzz corpus (tests/fuzz/corpus/mcap, or another target's when linked with
// that fuzz target) through the fuzz target's checks: every input the fuzzer found must still
// be handled without a crash or an inconsistency.
#include <dirent.h>

#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);

int main(int argc, char** argv) {
  if (argc != 2) return 2;
  const char* slash = std::strrchr(argv[0], '/');
  const char* name = slash != nullptr ? slash + 1 : argv[0];
  DIR* dir = opendir(argv[1]);
  if (dir == nullptr) {
    std::fprintf(stderr, "%s: cannot open %s\n", name, argv[1]);
    return 1;
  }
  int n = 0;
  while (dirent* e = readdir(dir)) {
    if (e->d_name[0] == '.') continue;
    std::ifstream in(std::string(argv[1]) + "/" + e->d_name, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    const std::string bytes = ss.str();
    LLVMFuzzerTestOneInput(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
    ++n;
  }
  closedir(dir);
  std::printf("%s: %d inputs replayed\n", name, n);
  return n > 0 ? 0 : 1;
}
