// libFuzzer entry point for amrcast::fuzz::flashReader (built by scripts/fuzz.sh with clang).
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, unsigned long size) {
  (void)amrcast::fuzz::flashReader(data, size);
  return 0;
}
