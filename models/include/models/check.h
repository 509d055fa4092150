#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace climb::models {

/// A field of an options struct whose value breaks its rule. what() reads
/// "<scope>.<field> = <value> is not allowed; expected <rule>", e.g.
/// "sensor.noise.dropout = 1.5 is not allowed; expected 0 <= dropout < 1".
/// The parts are kept apart so that a reader of a file (the scenario loader)
/// can point at the key the field came from: `field` is the field's path
/// inside the struct ("drift.rotation_per_metre"), `rule` says what is
/// allowed. A std::invalid_argument, so callers that only know that still
/// catch it.
class FieldError : public std::invalid_argument {
 public:
  FieldError(std::string scope, std::string field, std::string value,
             std::string rule);
  const std::string& scope() const { return scope_; }
  const std::string& field() const { return field_; }
  /// The value as the message shows it (text values in quotes).
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string scope_;
  std::string field_;
  std::string value_;
  std::string rule_;
};

/// Checks one rule of an options struct: when `ok` is false, throws the
/// FieldError of `field` = `value` in `scope`. The one way every stage's
/// Validate() reports a bad field.
void RequireField(bool ok, std::string_view scope, std::string_view field,
                  double value, std::string_view rule);
/// The same for a text value (a name from a fixed set), shown in quotes.
void RequireField(bool ok, std::string_view scope, std::string_view field,
                  std::string_view value, std::string_view rule);

}  // namespace climb::models
