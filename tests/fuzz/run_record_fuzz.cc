// libFuzzer target: the run-record reader (scenarios::ParseRunRecord, what
// eval --resume and report read from DIR/runs/*.json and report.json). A
// RunRecordError is a correct rejection. An accepted record must be a fixed
// point of the JSON definition: written and read again it gives the same
// bytes (equal records give equal bytes, run_record.h); a difference aborts.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "fuzz_files.h"
#include "scenarios/run_record.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data,
                                      std::size_t size) {
  using namespace climb::scenarios;
  const std::string text(climb::fuzz::AsText(data, size));
  RunRecord record;
  try {
    record = ParseRunRecord(text, "fuzz.json");
  } catch (const RunRecordError&) {
    return 0;
  }
  const std::string once = RunRecordToJson(record);
  const std::string twice = RunRecordToJson(ParseRunRecord(once, "again"));
  if (once != twice) std::abort();
  return 0;
}
