// libFuzzer entry point for amrcast::fuzz::f32Reader (built by scripts/fuzz.sh with clang).
#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const unsigned char* data, unsigned long size) {
  (void)amrcast::fuzz::f32Reader(data, size);
  return 0;
}
