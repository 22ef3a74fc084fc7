// The recording reader: any bytes are read as whole blocks, a cut, or
// refused (std::runtime_error, DamageError); with salvage (the first
// byte's low bit) damaged stretches are skipped.
#include <strainflow/recording.hpp>
#include <unistd.h>

#include <cstdio>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string path = "/tmp/sf_fuzz_recording_" + std::to_string(::getpid()) + ".sfrec";
  if (size == 0) return 0;
  const bool salvage = data[0] & 1;
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return 0;
  std::fwrite(data + 1, 1, size - 1, f);
  std::fclose(f);
  try {
    sf::rec::Reader r(path, salvage);
    sf::rec::BlockData b;
    for (int k = 0; k < 100000 && r.next(b) == sf::rec::Reader::Status::kBlock; ++k) {
    }
  } catch (const std::runtime_error&) {
  }
  return 0;
}
