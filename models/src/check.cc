#include "models/check.h"

#include <fmt/format.h>

#include <stdexcept>

namespace climb::models {

void RequireField(bool ok, const std::string& scope, const char* field,
                  double value, const char* rule) {
  if (ok) return;
  throw std::invalid_argument(fmt::format(
      "{}.{} = {} is not allowed; expected {}", scope, field, value, rule));
}

}  // namespace climb::models
