#include "models/check.h"

#include <fmt/format.h>

#include <utility>

namespace climb::models {

FieldError::FieldError(std::string scope, std::string field, std::string value,
                       std::string rule)
    : std::invalid_argument(fmt::format(
          "{}.{} = {} is not allowed; expected {}", scope, field, value, rule)),
      scope_(std::move(scope)),
      field_(std::move(field)),
      value_(std::move(value)),
      rule_(std::move(rule)) {}

void RequireField(bool ok, std::string_view scope, std::string_view field,
                  double value, std::string_view rule) {
  if (ok) return;
  throw FieldError(std::string(scope), std::string(field),
                   fmt::format("{}", value), std::string(rule));
}

void RequireField(bool ok, std::string_view scope, std::string_view field,
                  std::string_view value, std::string_view rule) {
  if (ok) return;
  throw FieldError(std::string(scope), std::string(field),
                   fmt::format("'{}'", value), std::string(rule));
}

}  // namespace climb::models
