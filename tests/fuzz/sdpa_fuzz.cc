// Fuzzes the SDPA reader (rampart::sdp::ParseSdpa, include/rampart/sdp/sdpa_io.h).
// Accepted: a problem that FormatSdpa writes and ParseSdpa reads back unchanged, or
// rampart::sdp::SdpaFormatError.
#include <stdexcept>

#include "fuzz_support.h"
#include "rampart/sdp/sdpa_io.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  rampart::sdp::Problem p;
  try {
    p = rampart::sdp::ParseSdpa(rampart::fuzz::Text(data, size), "fuzz.dat-s");
  } catch (const rampart::sdp::SdpaFormatError&) {
    return 0;
  }
  const std::string text = rampart::sdp::FormatSdpa(p);
  if (rampart::sdp::FormatSdpa(rampart::sdp::ParseSdpa(text, "round trip")) != text)
    throw std::logic_error("ParseSdpa(FormatSdpa(p)) differs from p");
  return 0;
}
