#pragma once

#include <string>

namespace climb::models {

/// Checks one rule of an options struct: when `ok` is false, throws
/// std::invalid_argument("<scope>.<field> = <value> is not allowed; expected
/// <rule>"), e.g. "sensor.noise.dropout = 1.5 is not allowed; expected
/// 0 <= dropout < 1".
void RequireField(bool ok, const std::string& scope, const char* field,
                  double value, const char* rule);

}  // namespace climb::models
