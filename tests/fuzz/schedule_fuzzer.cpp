// libFuzzer target: the schedule reader must turn any input into a FieldSchedule or a
// ScheduleError; a parsed schedule must evaluate to finite fields. Build and run: make fuzz.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "galvaplan/model/field_schedule.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto s = galvaplan::model::FieldSchedule::ParseCsv(text, "fuzz.csv");
    std::size_t hint = 0;
    for (double t : {0.0, 0.5 * s.Duration(), s.Duration(), s.Duration() + 1.0}) {
      if (!s.FieldAt(t, &hint).allFinite() || !s.LeftLimitAt(t).allFinite()) std::abort();
    }
  } catch (const galvaplan::model::ScheduleError&) {
  }
  return 0;
}
