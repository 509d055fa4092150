// libFuzzer target: truss / members JSON (models::TrussFromJson, what
// ReadTrussFile does with truss.json, members.json, model_truss.json). A
// TrussError is a correct rejection. A truss that is accepted must come back
// the same through TrussToJson and TrussFromJson (the schema's round trip,
// which `plan --members` relies on); a difference aborts.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_files.h"
#include "models/truss.h"

namespace {

using climb::models::Truss;

// the same truss to the bit (TrussToJson writes doubles that read back
// exactly)
bool Same(const Truss& x, const Truss& y) {
  if (x.members.size() != y.members.size() ||
      x.linkers.size() != y.linkers.size() ||
      x.ground_height != y.ground_height)
    return false;
  for (size_t i = 0; i < x.members.size(); ++i) {
    const auto &m = x.members[i], &n = y.members[i];
    if (m.id != n.id || m.a != n.a || m.b != n.b || m.radius != n.radius)
      return false;
  }
  for (size_t i = 0; i < x.linkers.size(); ++i) {
    const auto &l = x.linkers[i], &k = y.linkers[i];
    if (l.id != k.id || l.position != k.position || l.shape != k.shape ||
        l.size != k.size)
      return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  const std::string text(climb::fuzz::AsText(data, size));
  Truss truss;
  try {
    truss = climb::models::TrussFromJson(text, "fuzz.json");
  } catch (const climb::models::TrussError&) {
    return 0;
  }
  // an accepted truss is valid, so its own JSON must be accepted too
  const Truss again =
      climb::models::TrussFromJson(climb::models::TrussToJson(truss), "again");
  if (!Same(truss, again)) std::abort();
  return 0;
}
